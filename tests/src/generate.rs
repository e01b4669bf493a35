//! A seeded generator of hard contour stacks for property tests and the torture suite.
//!
//! Every stack comes from a [`Recipe`] drawn from a seed, so a failing case is replayed from its
//! seed alone. The recipe mixes, per object: blobs that move, grow and shrink; holes and islands
//! in holes; branches that split and merge; slices identical to their neighbour; blobs that touch;
//! pixel-staircase outlines (long collinear runs shared between slices); coarse grid snapping
//! (vertices exactly on the neighbour's edges); near-degenerate points (1 ulp apart, nearly
//! collinear, slivers); large offsets and scales; uneven slice spacing.

use std::f64::consts::TAU;

use strata::core::{ContourObject, ContourStack, DVec2, Ring, Slice};

/// SplitMix64: a small, fast, well-mixed generator, so the suite needs no RNG dependency and a
/// seed means the same stack on every platform.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x5EED_5EED_5EED_5EED)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in [lo, hi).
    pub fn below(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo).max(1) as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// What a generated object is made of; drawn from the seed, printed with a failing case.
#[derive(Debug, Clone, PartialEq)]
pub struct Recipe {
    /// Slices in the object.
    pub slices: usize,
    /// Vertices per blob outline (before snapping).
    pub vertices: usize,
    /// Blob tracks (each may branch).
    pub tracks: usize,
    /// Chance that a slice copies its predecessor exactly.
    pub identical: f64,
    /// Chance that a track splits into two (or two merge) at a slice.
    pub branching: f64,
    /// Chance that a blob carries a hole (and the hole an island).
    pub holes: f64,
    /// Outlines traced along pixel edges of this size (0 = off).
    pub pixel: f64,
    /// Coordinates snapped to this grid (0 = off).
    pub snap: f64,
    /// Chance per slice of near-degenerate points.
    pub degenerate: f64,
    /// Chance that a second blob touches the first at a vertex.
    pub touching: f64,
    /// Scale applied to all coordinates.
    pub scale: f64,
    /// Offset added to all coordinates.
    pub offset: DVec2,
    /// Slice spacing varies by up to this factor.
    pub uneven: f64,
}

impl Recipe {
    /// Draws a recipe. `size` (≥ 1) scales slices and vertices.
    pub fn draw(rng: &mut Rng, size: usize) -> Recipe {
        let size = size.max(1);
        let pick = |rng: &mut Rng, p: f64, v: f64| if rng.chance(p) { v } else { 0.0 };
        Recipe {
            slices: rng.below(2, 3 + 4 * size),
            vertices: rng.below(3, 4 + 12 * size),
            tracks: rng.below(1, 4),
            identical: pick(rng, 0.3, 0.5),
            branching: pick(rng, 0.4, 0.3),
            holes: pick(rng, 0.4, 0.6),
            pixel: pick(rng, 0.2, 1.0),
            snap: pick(rng, 0.3, 1.0),
            degenerate: pick(rng, 0.2, 0.5),
            touching: pick(rng, 0.2, 0.5),
            scale: if rng.chance(0.3) {
                10f64.powf(rng.range(-3.0, 4.0))
            } else {
                1.0
            },
            offset: if rng.chance(0.2) {
                DVec2::new(1e6, -1e6)
            } else {
                DVec2::ZERO
            },
            uneven: pick(rng, 0.3, 10.0),
        }
    }
}

/// One blob: a star-shaped outline around a moving centre.
#[derive(Debug, Clone)]
struct Track {
    centre: DVec2,
    radius: f64,
    /// Radius factor per outline vertex (star shape).
    wobble: Vec<f64>,
    /// Hole radius as a fraction of the blob's smallest radius (0 = no hole).
    hole: f64,
    /// Island radius as a fraction of the hole (0 = none).
    island: f64,
}

/// A stack of `objects` objects from `seed`; the recipe of each object is returned with it.
pub fn stack(seed: u64, objects: usize, size: usize) -> (ContourStack, Vec<Recipe>) {
    let mut rng = Rng::new(seed);
    let mut recipes = Vec::new();
    let mut out = ContourStack {
        units: Some("mm".into()),
        objects: Vec::new(),
    };
    for i in 0..objects.max(1) {
        let recipe = Recipe::draw(&mut rng, size);
        out.objects
            .push(object(&mut rng, &recipe, format!("object-{i}")));
        recipes.push(recipe);
    }
    (out, recipes)
}

/// One object from a recipe.
pub fn object(rng: &mut Rng, recipe: &Recipe, name: String) -> ContourObject {
    let mut tracks: Vec<Track> = (0..recipe.tracks)
        .map(|i| new_track(rng, recipe, DVec2::new(30.0 * i as f64, 0.0), 10.0))
        .collect();
    let mut slices: Vec<Slice> = Vec::new();
    let mut z = 0.0;
    for k in 0..recipe.slices {
        if k > 0 {
            let step = if recipe.uneven > 0.0 {
                rng.range(1.0 / recipe.uneven, recipe.uneven)
            } else {
                1.0
            };
            z += step;
        }
        if k > 0 && rng.chance(recipe.identical) {
            let previous = slices[k - 1].clone();
            slices.push(Slice {
                z: z * recipe.scale,
                rings: shuffle_rings(rng, previous.rings),
            });
            continue;
        }
        evolve(rng, recipe, &mut tracks);
        let mut rings = Vec::new();
        for track in &tracks {
            rings.extend(track_rings(rng, recipe, track));
        }
        if rng.chance(recipe.touching)
            && let Some(first) = rings.first().cloned()
        {
            rings.push(touching_blob(rng, &first));
        }
        if rng.chance(recipe.degenerate) {
            for ring in &mut rings {
                degenerate_points(rng, ring);
            }
        }
        let rings = rings
            .into_iter()
            .map(|r| transform(recipe, r))
            .filter(ring_is_usable)
            .collect();
        slices.push(Slice {
            z: z * recipe.scale,
            rings,
        });
    }
    ContourObject { name, slices }
}

fn new_track(rng: &mut Rng, recipe: &Recipe, centre: DVec2, radius: f64) -> Track {
    let n = recipe.vertices.max(3);
    let hole = if rng.chance(recipe.holes) {
        rng.range(0.2, 0.6)
    } else {
        0.0
    };
    Track {
        centre,
        radius,
        wobble: (0..n).map(|_| rng.range(0.7, 1.0)).collect(),
        hole,
        island: if hole > 0.0 && rng.chance(0.5) {
            rng.range(0.2, 0.5)
        } else {
            0.0
        },
    }
}

/// Moves, resizes, splits and merges tracks between slices.
fn evolve(rng: &mut Rng, recipe: &Recipe, tracks: &mut Vec<Track>) {
    for track in tracks.iter_mut() {
        track.centre += DVec2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        track.radius = (track.radius * rng.range(0.8, 1.25)).clamp(2.0, 20.0);
        for w in &mut track.wobble {
            *w = (*w + rng.range(-0.1, 0.1)).clamp(0.6, 1.0);
        }
    }
    if rng.chance(recipe.branching) && !tracks.is_empty() {
        let i = rng.below(0, tracks.len());
        if tracks.len() > 1 && rng.chance(0.5) {
            // Merge: the last track ends; its neighbour grows to cover both.
            let gone = tracks.remove(i);
            if let Some(other) = tracks.get_mut(i.saturating_sub(1)) {
                other.centre = (other.centre + gone.centre) / 2.0;
                other.radius = (other.radius + gone.radius).min(25.0);
            }
        } else {
            // Split: the track ends and two smaller ones start beside its centre.
            let parent = tracks.remove(i);
            let offset = DVec2::new(parent.radius * 0.6, 0.0);
            for sign in [-1.0, 1.0] {
                tracks.push(new_track(
                    rng,
                    recipe,
                    parent.centre + offset * sign,
                    parent.radius * 0.45,
                ));
            }
        }
    }
    if tracks.is_empty() {
        tracks.push(new_track(rng, recipe, DVec2::ZERO, 10.0));
    }
}

fn star(centre: DVec2, radius: f64, wobble: &[f64], reverse: bool) -> Vec<DVec2> {
    let n = wobble.len();
    let mut points: Vec<DVec2> = (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            centre + DVec2::new(a.cos(), a.sin()) * radius * wobble[i]
        })
        .collect();
    if reverse {
        points.reverse();
    }
    points
}

fn track_rings(rng: &mut Rng, recipe: &Recipe, track: &Track) -> Vec<Ring> {
    let min_wobble = track.wobble.iter().copied().fold(1.0, f64::min);
    let mut outlines = vec![star(
        track.centre,
        track.radius,
        &track.wobble,
        rng.chance(0.3),
    )];
    if track.hole > 0.0 {
        let hole_r = track.radius * min_wobble * track.hole;
        let flat = vec![1.0; track.wobble.len().clamp(3, 12)];
        outlines.push(star(track.centre, hole_r, &flat, rng.chance(0.5)));
        if track.island > 0.0 {
            outlines.push(star(
                track.centre,
                hole_r * track.island,
                &flat,
                rng.chance(0.5),
            ));
        }
    }
    outlines
        .into_iter()
        .flat_map(|points| {
            if recipe.pixel > 0.0 {
                pixel_outline(&points, recipe.pixel)
            } else if recipe.snap > 0.0 {
                vec![Ring::new(
                    points
                        .iter()
                        .map(|p| (*p / recipe.snap).round() * recipe.snap)
                        .collect(),
                )]
            } else {
                vec![Ring::new(points)]
            }
        })
        .collect()
}

/// The outline, along pixel edges of size `cell`, of the cells whose centres lie inside the
/// polygon: long axis-aligned collinear runs that neighbouring slices share.
fn pixel_outline(polygon: &[DVec2], cell: f64) -> Vec<Ring> {
    let (lo, hi) = polygon.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let (x0, y0) = (
        (lo.x / cell).floor() as i64 - 1,
        (lo.y / cell).floor() as i64 - 1,
    );
    let (x1, y1) = (
        (hi.x / cell).ceil() as i64 + 1,
        (hi.y / cell).ceil() as i64 + 1,
    );
    let inside = |i: i64, j: i64| {
        let c = DVec2::new((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell);
        crossing_number(polygon, c)
    };
    // Boundary edges of the cell set, directed with the inside on the left.
    let mut edges: Vec<((i64, i64), (i64, i64))> = Vec::new();
    for i in x0..x1 {
        for j in y0..y1 {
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
    edges.sort_unstable();
    let mut used = vec![false; edges.len()];
    let mut rings = Vec::new();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let mut ring = Vec::new();
        let mut e = start;
        loop {
            used[e] = true;
            ring.push(edges[e].0);
            let next_from = edges[e].1;
            let lo = edges.partition_point(|x| x.0 < next_from);
            match (lo..edges.len())
                .take_while(|&k| edges[k].0 == next_from)
                .find(|&k| !used[k])
            {
                Some(k) => e = k,
                None => break,
            }
        }
        let points: Vec<DVec2> = ring
            .into_iter()
            .map(|(i, j)| DVec2::new(i as f64 * cell, j as f64 * cell))
            .collect();
        if points.len() >= 4 {
            rings.push(Ring::new(points));
        }
    }
    rings
}

fn crossing_number(polygon: &[DVec2], p: DVec2) -> bool {
    let n = polygon.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// A small triangle sharing one exact vertex with `ring`, pointing away from it.
fn touching_blob(rng: &mut Rng, ring: &Ring) -> Ring {
    let n = ring.points.len();
    let i = rng.below(0, n);
    let v = ring.points[i];
    let centroid = ring.points.iter().copied().sum::<DVec2>() / n as f64;
    let out = (v - centroid).normalize_or_zero();
    let side = out.perp();
    let size = rng.range(1.0, 4.0);
    Ring::new(vec![
        v,
        v + out * size - side * size * 0.5,
        v + out * size + side * size * 0.5,
    ])
}

/// Inserts points 1 ulp from a vertex, nearly collinear midpoints and a thin sliver spike.
fn degenerate_points(rng: &mut Rng, ring: &mut Ring) {
    let n = ring.points.len();
    if n < 3 {
        return;
    }
    let i = rng.below(0, n);
    let (a, b) = (ring.points[i], ring.points[(i + 1) % n]);
    let mut extra = Vec::new();
    match rng.below(0, 3) {
        0 => extra.push(DVec2::new(f64::from_bits(a.x.to_bits() + 1), a.y)),
        1 => {
            let m = (a + b) / 2.0;
            extra.push(m + (b - a).perp() * 1e-12);
        }
        _ => {
            let m = (a + b) / 2.0;
            extra.push(m + (b - a).perp().normalize_or_zero() * 1e-9);
        }
    }
    for (k, p) in extra.into_iter().enumerate() {
        ring.points.insert(i + 1 + k, p);
    }
}

fn shuffle_rings(rng: &mut Rng, mut rings: Vec<Ring>) -> Vec<Ring> {
    for ring in &mut rings {
        if rng.chance(0.5) {
            let n = ring.points.len();
            ring.points.rotate_left(rng.below(0, n));
        }
        if rng.chance(0.3) {
            ring.points.reverse();
        }
    }
    if rng.chance(0.5) {
        rings.reverse();
    }
    rings
}

fn transform(recipe: &Recipe, ring: Ring) -> Ring {
    Ring::new(
        ring.points
            .into_iter()
            .map(|p| p * recipe.scale + recipe.offset)
            .collect(),
    )
}

/// Rings the contour model would reject (fewer than 3 distinct points, all collinear) are left
/// out: the generator makes hard *valid* inputs.
fn ring_is_usable(ring: &Ring) -> bool {
    let probe = ContourStack {
        units: None,
        objects: vec![ContourObject {
            name: String::new(),
            slices: vec![Slice {
                z: 0.0,
                rings: vec![ring.clone()],
            }],
        }],
    };
    probe.validate(&Default::default()).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_stack() {
        assert_eq!(stack(7, 3, 2).0, stack(7, 3, 2).0);
        assert_ne!(stack(7, 3, 2).0, stack(8, 3, 2).0);
    }

    #[test]
    fn generated_stacks_are_valid_input() {
        for seed in 0..200 {
            let (s, recipes) = stack(seed, 2, 2);
            s.validate(&Default::default())
                .unwrap_or_else(|e| panic!("seed {seed} {recipes:?}: {e}"));
        }
    }

    #[test]
    fn pixel_outlines_are_axis_aligned_closed_rings() {
        let circle = star(DVec2::ZERO, 5.3, &[1.0; 40], false);
        let rings = pixel_outline(&circle, 1.0);
        assert_eq!(rings.len(), 1);
        let ring = &rings[0].points;
        for i in 0..ring.len() {
            let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
            assert!(a.x == b.x || a.y == b.y);
        }
        // Area of the cells equals the number of inside cell centres.
        assert!(strata::core::signed_area2(ring) > 0.0);
    }
}
