//! Shrinks a failing contour stack to a small one that still fails the same way.
//!
//! Greedy delta debugging over the stack's structure, then its numbers: drop objects, slices
//! (in halves, quarters, … then one by one), rings and points (in chunks); then simplify
//! coordinates: move the stack to the origin, renumber z as 0, 1, 2, …, and round every
//! coordinate to the coarsest power-of-two grid that keeps the failure. Every candidate is
//! valid input ([`ContourStack::validate`]); a candidate is kept when the caller's predicate
//! says it still fails the same way, and the passes repeat until none makes progress or the
//! budget is spent.

use std::time::{Duration, Instant};

use strata::core::{ContourStack, DVec2, Ring, ValidationLimits};

/// Limits of one shrink.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShrinkBudget {
    /// Most predicate calls.
    pub max_tests: usize,
    /// Most wall-clock time.
    pub max_time: Duration,
}

impl Default for ShrinkBudget {
    fn default() -> Self {
        ShrinkBudget {
            max_tests: 4000,
            max_time: Duration::from_secs(120),
        }
    }
}

/// The result of [`shrink`].
#[derive(Debug, Clone, PartialEq)]
pub struct Shrunk {
    /// The smallest failing stack found.
    pub stack: ContourStack,
    /// Predicate calls made.
    pub tests: usize,
    /// Candidates accepted.
    pub accepted: usize,
    /// True when the budget ran out before a fixpoint.
    pub budget_spent: bool,
}

struct Shrinker<'a> {
    best: ContourStack,
    fails: &'a mut dyn FnMut(&ContourStack) -> bool,
    budget: ShrinkBudget,
    started: Instant,
    tests: usize,
    accepted: usize,
}

impl Shrinker<'_> {
    fn spent(&self) -> bool {
        self.tests >= self.budget.max_tests || self.started.elapsed() >= self.budget.max_time
    }

    /// Tests a candidate; keeps it when it is valid, different and still fails.
    fn try_candidate(&mut self, candidate: ContourStack) -> bool {
        if candidate == self.best
            || self.spent()
            || candidate.validate(&ValidationLimits::default()).is_err()
        {
            return false;
        }
        self.tests += 1;
        if (self.fails)(&candidate) {
            self.best = candidate;
            self.accepted += 1;
            true
        } else {
            false
        }
    }

    /// Removes chunks of a list (of length `len(stack)`), halving the chunk size down to one.
    fn remove_chunks(
        &mut self,
        len: impl Fn(&ContourStack) -> usize,
        keep: usize,
        remove: impl Fn(&mut ContourStack, std::ops::Range<usize>),
    ) -> bool {
        let mut progress = false;
        let mut chunk = len(&self.best).div_ceil(2).max(1);
        loop {
            let mut start = 0;
            while start < len(&self.best) && len(&self.best) > keep {
                let end = (start + chunk).min(len(&self.best));
                if len(&self.best) - (end - start) < keep {
                    break;
                }
                let mut candidate = self.best.clone();
                remove(&mut candidate, start..end);
                if self.try_candidate(candidate) {
                    progress = true;
                } else {
                    start = end;
                }
                if self.spent() {
                    return progress;
                }
            }
            if chunk == 1 {
                return progress;
            }
            chunk = chunk.div_ceil(2);
        }
    }

    fn drop_objects(&mut self) -> bool {
        self.remove_chunks(
            |s| s.objects.len(),
            1,
            |s, r| {
                s.objects.drain(r);
            },
        )
    }

    fn drop_slices(&mut self) -> bool {
        let mut progress = false;
        for o in 0..self.best.objects.len() {
            progress |= self.remove_chunks(
                |s| s.objects.get(o).map_or(0, |x| x.slices.len()),
                1,
                |s, r| {
                    s.objects[o].slices.drain(r);
                },
            );
        }
        progress
    }

    fn drop_rings(&mut self) -> bool {
        let mut progress = false;
        for o in 0..self.best.objects.len() {
            for k in 0..self.best.objects[o].slices.len() {
                progress |= self.remove_chunks(
                    |s| s.objects[o].slices.get(k).map_or(0, |x| x.rings.len()),
                    0,
                    |s, r| {
                        s.objects[o].slices[k].rings.drain(r);
                    },
                );
            }
        }
        progress
    }

    fn drop_points(&mut self) -> bool {
        let mut progress = false;
        for o in 0..self.best.objects.len() {
            for k in 0..self.best.objects[o].slices.len() {
                for r in 0..self.best.objects[o].slices[k].rings.len() {
                    progress |= self.remove_chunks(
                        |s| {
                            s.objects[o].slices[k]
                                .rings
                                .get(r)
                                .map_or(0, |x| x.points.len())
                        },
                        3,
                        |s, range| {
                            s.objects[o].slices[k].rings[r].points.drain(range);
                        },
                    );
                }
            }
        }
        progress
    }

    fn map_points(&self, f: impl Fn(DVec2) -> DVec2) -> ContourStack {
        let mut s = self.best.clone();
        for ring in s
            .objects
            .iter_mut()
            .flat_map(|o| &mut o.slices)
            .flat_map(|sl| &mut sl.rings)
        {
            *ring = Ring::new(ring.points.iter().map(|&p| f(p)).collect());
        }
        s
    }

    fn simplify_numbers(&mut self) -> bool {
        let mut progress = false;
        // z as 0, 1, 2, … per object.
        let mut renumbered = self.best.clone();
        for object in &mut renumbered.objects {
            for (k, slice) in object.slices.iter_mut().enumerate() {
                slice.z = k as f64;
            }
        }
        progress |= self.try_candidate(renumbered);
        // Names.
        let mut named = self.best.clone();
        for (i, object) in named.objects.iter_mut().enumerate() {
            object.name = format!("o{i}");
        }
        named.units = None;
        progress |= self.try_candidate(named);
        // To the origin: subtract the lowest corner, rounded to a power of two so that the
        // subtraction is exact where it can be.
        let points: Vec<DVec2> = self
            .best
            .objects
            .iter()
            .flat_map(|o| &o.slices)
            .flat_map(|s| &s.rings)
            .flat_map(|r| r.points.iter().copied())
            .collect();
        let Some(lo) = points.iter().copied().reduce(DVec2::min) else {
            return progress;
        };
        let hi = points.iter().copied().fold(lo, DVec2::max);
        if lo != DVec2::ZERO {
            let step = power_of_two_below((hi - lo).max_element());
            let shift = (lo / step).floor() * step;
            progress |= self.try_candidate(self.map_points(|p| p - shift));
        }
        // Round to the coarsest grid that keeps the failure: the extent / 2^4, 2^5, … 2^40.
        let extent = (hi - lo).max_element();
        if extent > 0.0 {
            let top = power_of_two_below(extent);
            for bits in 2..40 {
                let step = top / 2f64.powi(bits);
                let rounded = self.map_points(|p| (p / step).round() * step);
                if rounded == self.best {
                    break;
                }
                if self.try_candidate(rounded) {
                    progress = true;
                    break;
                }
                if self.spent() {
                    break;
                }
            }
        }
        progress
    }
}

fn power_of_two_below(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        2f64.powi(x.log2().floor() as i32)
    } else {
        1.0
    }
}

/// Shrinks `stack`, which must fail (`fails(stack)` true), to a smaller stack that still does.
pub fn shrink(
    stack: &ContourStack,
    fails: &mut dyn FnMut(&ContourStack) -> bool,
    budget: ShrinkBudget,
) -> Shrunk {
    let mut s = Shrinker {
        best: stack.clone(),
        fails,
        budget,
        started: Instant::now(),
        tests: 0,
        accepted: 0,
    };
    loop {
        let mut progress = s.drop_objects();
        progress |= s.drop_slices();
        progress |= s.drop_rings();
        progress |= s.drop_points();
        progress |= s.simplify_numbers();
        if !progress || s.spent() {
            break;
        }
    }
    Shrunk {
        budget_spent: s.spent(),
        stack: s.best,
        tests: s.tests,
        accepted: s.accepted,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate;

    /// A stack "fails" when some slice has a ring with a point at x > 20 (in any object): the
    /// minimal failing stack is one object, one slice, one triangle.
    #[test]
    fn shrinks_to_the_essence_and_keeps_failing() {
        let far = |s: &ContourStack| {
            s.objects
                .iter()
                .flat_map(|o| &o.slices)
                .flat_map(|sl| &sl.rings)
                .any(|r| r.points.iter().any(|p| p.x > 20.0))
        };
        let seed = (0..200)
            .find(|&seed| far(&generate::stack(seed, 3, 2).0))
            .expect("some seed reaches x > 20");
        let (stack, _) = generate::stack(seed, 3, 2);
        let mut calls = 0;
        let shrunk = shrink(
            &stack,
            &mut |s| {
                calls += 1;
                far(s)
            },
            ShrinkBudget::default(),
        );
        assert!(far(&shrunk.stack));
        assert_eq!(shrunk.stack.objects.len(), 1);
        let object = &shrunk.stack.objects[0];
        assert_eq!(object.slices.len(), 1);
        assert_eq!(object.slices[0].rings.len(), 1);
        assert_eq!(object.slices[0].rings[0].points.len(), 3);
        assert_eq!(shrunk.tests, calls);
        assert!(!shrunk.budget_spent);
    }
}
