//! Property tests over random coloured regions (fixed seeds): every checker passes on T1 and T2,
//! and T2's smallest angle is at least α/16 (Theorem 2) — and at least α/5, the bound this
//! implementation's local 2c repair really guarantees (see docs/QUALITY.md).
//!
//! Two generators: pixel regions (random cell sets: staircases with long collinear runs, holes,
//! pinches where cells touch diagonally) and star-shaped polygons with star-shaped holes (varied
//! angles, nearly collinear vertices). Both at several scales: unit, tiny (2^-10 ≈ 1e-3), huge
//! offsets (1e6), and non-dyadic coordinates where midpoints round.

mod common;

use std::cell::Cell;
use std::collections::BTreeMap;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestRng, TestRunner};
use strata_core::{Colour, ColouredPolygon, DVec2};
use strata_stcc::{JunctionRule, StccOptions, check};

/// Where and how large a generated region is.
#[derive(Debug, Clone, Copy)]
struct Placement {
    offset: DVec2,
    scale: f64,
}

fn placements() -> impl Strategy<Value = Placement> {
    prop_oneof![
        Just(Placement {
            offset: DVec2::ZERO,
            scale: 1.0
        }),
        Just(Placement {
            offset: DVec2::ZERO,
            scale: 2f64.powi(-10)
        }),
        Just(Placement {
            offset: DVec2::new(1e6, -1e6),
            scale: 1.0
        }),
        Just(Placement {
            offset: DVec2::new(1e6, 1e6),
            scale: 2f64.powi(-10)
        }),
        // Not on a binary grid: midpoints round and the exact re-check runs.
        Just(Placement {
            offset: DVec2::new(12_345.678, -0.1),
            scale: 0.1
        }),
    ]
}

/// How the rings are coloured: chains of one colour, switching at each edge with probability
/// `switch`; `start` picks each ring's first colour.
#[derive(Debug, Clone)]
struct Colouring {
    switch: f64,
    draws: Vec<u8>,
}

fn colourings() -> impl Strategy<Value = Colouring> {
    (
        prop_oneof![Just(0.0), Just(0.15), Just(0.5), Just(1.0)],
        proptest::collection::vec(any::<u8>(), 64),
    )
        .prop_map(|(switch, draws)| Colouring { switch, draws })
}

impl Colouring {
    fn colour_rings(&self, rings: &[Vec<DVec2>]) -> Vec<Vec<Colour>> {
        let mut k = 0usize;
        let mut draw = || {
            k += 1;
            f64::from(self.draws[k % self.draws.len()]) / 256.0
        };
        rings
            .iter()
            .map(|ring| {
                let mut colour = if draw() < 0.5 {
                    Colour::Blue
                } else {
                    Colour::Red
                };
                ring.iter()
                    .map(|_| {
                        if draw() < self.switch {
                            colour = match colour {
                                Colour::Blue => Colour::Red,
                                Colour::Red => Colour::Blue,
                            };
                        }
                        colour
                    })
                    .collect()
            })
            .collect()
    }
}

fn build(rings: Vec<Vec<DVec2>>, colouring: &Colouring) -> ColouredPolygon {
    let colours = colouring.colour_rings(&rings);
    let mut rings: Vec<_> = rings
        .iter()
        .zip(&colours)
        .enumerate()
        .map(|(k, (p, c))| common::ring(k as u32, p, c))
        .collect();
    let outer = rings.remove(0);
    ColouredPolygon {
        outer,
        holes: rings,
    }
}

// ---------------------------------------------------------------------------------------------
// Pixel regions.

#[derive(Debug, Clone)]
struct PixelSpec {
    width: usize,
    cells: Vec<bool>,
    /// Per grid vertex draws: drop a straight vertex, perturb a vertex.
    vertex_draws: Vec<u8>,
    placement: Placement,
    colouring: Colouring,
}

fn pixel_specs() -> impl Strategy<Value = PixelSpec> {
    (1usize..=8, 1usize..=8)
        .prop_flat_map(|(w, h)| {
            (
                Just(w),
                proptest::collection::vec(proptest::bool::weighted(0.65), w * h),
                proptest::collection::vec(any::<u8>(), (w + 1) * (h + 1)),
                placements(),
                colourings(),
            )
        })
        .prop_map(
            |(width, cells, vertex_draws, placement, colouring)| PixelSpec {
                width,
                cells,
                vertex_draws,
                placement,
                colouring,
            },
        )
}

/// The rings (outer first) of the largest 4-connected component of the set cells; None when
/// the tracing does not give exactly one counter-clockwise ring.
fn pixel_rings(spec: &PixelSpec) -> Option<Vec<Vec<DVec2>>> {
    let w = spec.width as i32;
    let h = (spec.cells.len() / spec.width) as i32;
    let set =
        |i: i32, j: i32| i >= 0 && j >= 0 && i < w && j < h && spec.cells[(j * w + i) as usize];
    // Largest 4-connected component.
    let mut label = vec![usize::MAX; spec.cells.len()];
    let mut best: (usize, usize) = (0, usize::MAX);
    let mut components = 0;
    for start in 0..spec.cells.len() {
        if !spec.cells[start] || label[start] != usize::MAX {
            continue;
        }
        let mut stack = vec![start];
        label[start] = components;
        let mut size = 0;
        while let Some(c) = stack.pop() {
            size += 1;
            let (i, j) = ((c as i32) % w, (c as i32) / w);
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (ni, nj) = (i + di, j + dj);
                if set(ni, nj) && label[(nj * w + ni) as usize] == usize::MAX {
                    label[(nj * w + ni) as usize] = components;
                    stack.push((nj * w + ni) as usize);
                }
            }
        }
        if best.1 == usize::MAX || size > best.0 {
            best = (size, components);
        }
        components += 1;
    }
    if best.1 == usize::MAX {
        return None;
    }
    let inside = |i: i32, j: i32| set(i, j) && label[(j * w + i) as usize] == best.1;

    // Directed boundary edges, region on the left.
    let mut edges: Vec<((i32, i32), (i32, i32))> = Vec::new();
    for j in 0..h {
        for i in 0..w {
            if !inside(i, j) {
                continue;
            }
            if !inside(i, j - 1) {
                edges.push(((i, j), (i + 1, j)));
            }
            if !inside(i + 1, j) {
                edges.push(((i + 1, j), (i + 1, j + 1)));
            }
            if !inside(i, j + 1) {
                edges.push(((i + 1, j + 1), (i, j + 1)));
            }
            if !inside(i - 1, j) {
                edges.push(((i, j + 1), (i, j)));
            }
        }
    }
    let mut out: BTreeMap<(i32, i32), Vec<usize>> = BTreeMap::new();
    for (k, e) in edges.iter().enumerate() {
        out.entry(e.0).or_default().push(k);
    }
    // Trace rings; at a pinch take the left turn, so each visit hugs one cell's corner.
    let mut used = vec![false; edges.len()];
    let mut rings: Vec<Vec<(i32, i32)>> = Vec::new();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let mut ring = Vec::new();
        let mut e = start;
        loop {
            used[e] = true;
            ring.push(edges[e].0);
            let (from, to) = edges[e];
            let dir = (to.0 - from.0, to.1 - from.1);
            let left = (-dir.1, dir.0);
            let candidates: Vec<usize> = out[&to].iter().copied().filter(|&k| !used[k]).collect();
            let next = candidates
                .iter()
                .copied()
                .find(|&k| (edges[k].1.0 - to.0, edges[k].1.1 - to.1) == left)
                .or_else(|| candidates.first().copied());
            match next {
                Some(k) => e = k,
                None => break,
            }
        }
        rings.push(ring);
    }
    // How often each position occurs (pinches occur twice).
    let mut occurrences: BTreeMap<(i32, i32), usize> = BTreeMap::new();
    for p in rings.iter().flatten() {
        *occurrences.entry(*p).or_default() += 1;
    }
    let draw =
        |p: (i32, i32)| spec.vertex_draws[(p.1 * (w + 1) + p.0) as usize % spec.vertex_draws.len()];
    let place = |p: (i32, i32)| {
        let d = draw(p);
        // A quarter of the vertices move by ±2^-16 cell: nearly collinear runs.
        let nudge = match d % 8 {
            0 => 2f64.powi(-16),
            1 => -(2f64.powi(-16)),
            _ => 0.0,
        };
        let (nx, ny) = if d & 8 == 0 {
            (nudge, 0.0)
        } else {
            (0.0, nudge)
        };
        spec.placement.offset + spec.placement.scale * DVec2::new(p.0 as f64 + nx, p.1 as f64 + ny)
    };
    let mut positioned: Vec<Vec<DVec2>> = Vec::new();
    for ring in &rings {
        let n = ring.len();
        let kept: Vec<(i32, i32)> = (0..n)
            .filter(|&k| {
                let (a, p, b) = (ring[(k + n - 1) % n], ring[k], ring[(k + 1) % n]);
                let straight = (p.0 - a.0, p.1 - a.1) == (b.0 - p.0, b.1 - p.1);
                // Drop half of the straight, unshared vertices.
                !(straight && occurrences[&p] == 1 && draw(p) & 16 == 0)
            })
            .map(|k| ring[k])
            .collect();
        positioned.push(kept.into_iter().map(place).collect());
    }
    let area = |r: &Vec<DVec2>| strata_core::signed_area2(r);
    let outer: Vec<usize> = (0..positioned.len())
        .filter(|&k| area(&positioned[k]) > 0.0)
        .collect();
    if outer.len() != 1 {
        return None;
    }
    let first = positioned.remove(outer[0]);
    positioned.insert(0, first);
    Some(positioned)
}

// ---------------------------------------------------------------------------------------------
// Star-shaped polygons with star-shaped holes.

#[derive(Debug, Clone)]
struct StarSpec {
    /// Per outer vertex: angle jitter, radius, nearly-collinear flag.
    outer: Vec<(f64, f64, bool)>,
    /// Holes: vertex radii (each hole's vertex count is its length).
    holes: Vec<Vec<f64>>,
    placement: Placement,
    colouring: Colouring,
}

fn star_specs() -> impl Strategy<Value = StarSpec> {
    (
        proptest::collection::vec(
            (0.0..1.0f64, 0.5..1.0f64, proptest::bool::weighted(0.3)),
            5..40,
        ),
        proptest::collection::vec(proptest::collection::vec(0.3..1.0f64, 3..8), 0..=3),
        placements(),
        colourings(),
    )
        .prop_map(|(outer, holes, placement, colouring)| StarSpec {
            outer,
            holes,
            placement,
            colouring,
        })
}

fn star_rings(spec: &StarSpec) -> Vec<Vec<DVec2>> {
    let n = spec.outer.len();
    let tau = std::f64::consts::TAU;
    // Snap to a binary grid of 2^-24 (relative), as the overlay's grid would.
    let snap = |p: DVec2| {
        let unit = 2f64.powi(-24);
        let q = (p / unit).round() * unit;
        spec.placement.offset + spec.placement.scale * q
    };
    let mut outer: Vec<DVec2> = spec
        .outer
        .iter()
        .enumerate()
        .map(|(k, &(jitter, radius, _))| {
            let angle = tau * (k as f64 + 0.5 * jitter) / n as f64;
            DVec2::from_angle(angle) * radius
        })
        .collect();
    // Nearly collinear: move an odd vertex (neighbours untouched) onto the chord of its
    // neighbours, then 2^-20 outward.
    if n >= 16 {
        for k in (1..n - 1).step_by(2) {
            if spec.outer[k].2 {
                let (a, b) = (outer[k - 1], outer[k + 1]);
                let dir = outer[k].normalize();
                // Intersection of the ray along `dir` with the chord a–b.
                let ab = b - a;
                let t = a.perp_dot(ab) / dir.perp_dot(ab);
                outer[k] = dir * (t + 2f64.powi(-20));
            }
        }
    }
    let mut rings = vec![outer.into_iter().map(snap).collect::<Vec<_>>()];
    if n >= 8 {
        for (j, radii) in spec.holes.iter().enumerate() {
            let centre = DVec2::from_angle(tau * j as f64 / 3.0) * 0.22;
            let m = radii.len();
            // Clockwise: decreasing angle.
            let hole = (0..m)
                .map(|k| {
                    let angle = -tau * k as f64 / m as f64;
                    snap(centre + DVec2::from_angle(angle) * (0.09 * radii[k]))
                })
                .collect();
            rings.push(hole);
        }
    }
    rings
}

// ---------------------------------------------------------------------------------------------

/// Worst `min_angle_t2 / alpha_t1` seen, and how many regions were checked.
struct Tally {
    worst_ratio: Cell<f64>,
    regions: Cell<usize>,
    steiner: Cell<usize>,
    repairs: Cell<usize>,
    repairs_both_colours: Cell<usize>,
    pinched: Cell<usize>,
    with_holes: Cell<usize>,
}

fn check_region(region: &ColouredPolygon, tally: &Tally) -> Result<(), TestCaseError> {
    let t1 = strata_stcc::triangulate_plain(region)
        .map_err(|e| TestCaseError::fail(format!("T1: {e}")))?;
    check::check_plain(region, &t1).map_err(|v| TestCaseError::fail(format!("T1: {v}")))?;
    for rule in [JunctionRule::NeitherColour, JunctionRule::BothColours] {
        let options = StccOptions {
            junction_rule: rule,
            ..StccOptions::default()
        };
        let t2 = strata_stcc::triangulate_region(region, &options)
            .map_err(|e| TestCaseError::fail(format!("T2 ({rule:?}): {e}")))?;
        check::check_all(region, &t2, rule)
            .map_err(|v| TestCaseError::fail(format!("T2 ({rule:?}): {v}")))?;
        let s = t2.stats;
        prop_assert!((s.alpha_t1 - t1.stats.alpha_t1).abs() <= 1e-15 * s.alpha_t1.max(1.0));
        // Theorem 2.
        prop_assert!(
            s.min_angle_t2 >= s.alpha_t1 / 16.0,
            "Theorem 2 fails: min angle {} < α/16 = {}",
            s.min_angle_t2,
            s.alpha_t1 / 16.0
        );
        // What the local 2c repair guarantees (docs/QUALITY.md), with room for the rounding of
        // the angle measurement itself.
        prop_assert!(
            s.min_angle_t2 >= s.alpha_t1 / 5.0 * (1.0 - 1e-9),
            "local bound fails: min angle {} < α/5 = {}",
            s.min_angle_t2,
            s.alpha_t1 / 5.0
        );
        if rule == JunctionRule::BothColours {
            tally
                .repairs_both_colours
                .set(tally.repairs_both_colours.get() + s.steiner_repairs);
        }
        if rule == JunctionRule::NeitherColour {
            tally
                .worst_ratio
                .set(tally.worst_ratio.get().min(s.min_angle_t2 / s.alpha_t1));
            tally.regions.set(tally.regions.get() + 1);
            tally.steiner.set(tally.steiner.get() + s.steiner_total());
            tally.repairs.set(tally.repairs.get() + s.steiner_repairs);
            if t1.vertices.len() < region.vertex_count() {
                tally.pinched.set(tally.pinched.get() + 1);
            }
            if !region.holes.is_empty() {
                tally.with_holes.set(tally.with_holes.get() + 1);
            }
        }
    }
    Ok(())
}

fn runner(cases: u32, seed: u64) -> TestRunner {
    let config = Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(
        config.clone(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes(seed)),
    )
}

fn seed_bytes(seed: u64) -> [u8; 32] {
    let mut bytes = [0u8; 32];
    for (k, chunk) in bytes.chunks_mut(8).enumerate() {
        chunk.copy_from_slice(
            &(seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)).to_le_bytes(),
        );
    }
    bytes
}

fn tally() -> Tally {
    Tally {
        worst_ratio: Cell::new(f64::INFINITY),
        regions: Cell::new(0),
        steiner: Cell::new(0),
        repairs: Cell::new(0),
        repairs_both_colours: Cell::new(0),
        pinched: Cell::new(0),
        with_holes: Cell::new(0),
    }
}

fn report(name: &str, t: &Tally) {
    println!(
        "{name}: {} regions ({} with holes, {} pinched), worst min_angle_t2/alpha = {:.4} (1/{:.2}), {} Steiner points, {} 2c repairs ({} with junctions as both colours)",
        t.regions.get(),
        t.with_holes.get(),
        t.pinched.get(),
        t.worst_ratio.get(),
        1.0 / t.worst_ratio.get(),
        t.steiner.get(),
        t.repairs.get(),
        t.repairs_both_colours.get()
    );
}

#[test]
fn random_pixel_regions() {
    let t = tally();
    let skipped = Cell::new(0usize);
    runner(1200, 0x5eed_0001)
        .run(&pixel_specs(), |spec| {
            let Some(rings) = pixel_rings(&spec) else {
                skipped.set(skipped.get() + 1);
                return Ok(());
            };
            check_region(&build(rings, &spec.colouring), &t)
        })
        .unwrap_or_else(|e| panic!("{e}"));
    report("pixel regions", &t);
    assert!(
        t.regions.get() >= 1100,
        "too many skipped: {}",
        skipped.get()
    );
    assert!(t.repairs.get() > 0, "2c never ran");
    assert!(
        t.pinched.get() > 50 && t.with_holes.get() > 50,
        "too few pinches or holes"
    );
}

#[test]
fn random_star_regions() {
    let t = tally();
    runner(1000, 0x5eed_0002)
        .run(&star_specs(), |spec| {
            check_region(&build(star_rings(&spec), &spec.colouring), &t)
        })
        .unwrap_or_else(|e| panic!("{e}"));
    report("star regions", &t);
    assert_eq!(t.regions.get(), 1000);
    assert!(t.repairs.get() > 0, "2c never ran");
    assert!(t.with_holes.get() > 300, "too few holes");
}
