//! Deterministic synthetic stacks of a chosen size for the whole-pipeline benchmarks: the
//! criterion bench `cargo bench -p strata-tests --bench reconstruct` and `cargo xtask bench`
//! both build their inputs here, so that they measure the same stacks.
//!
//! Two shapes, both scaled so that the vertices per slice and the number of slices grow
//! together (about `2·√V` vertices per slice on `√V / 2` slices for `V` input vertices):
//! - [`Shape::Blob`]: a smooth wobbly ellipsoid, one ring per slice, the ring rotated a little on
//!   every slice so that neighbouring contours cross (the common case of medical contours);
//! - [`Shape::Branch`]: one ring (the outline of two overlapping discs) that pinches and splits
//!   into two discs moving apart, which then run straight up for the top quarter of the slices:
//!   junctions where the ring splits, and walls where neighbouring contours coincide.
//!
//! No randomness: a size means the same stack on every run and platform.

use std::f64::consts::{PI, TAU};

use strata::core::{ContourObject, ContourStack, DVec2, Ring, Slice};

/// Which synthetic stack.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A smooth wobbly ellipsoid, one ring per slice.
    Blob,
    /// One ring splitting into two, the two then running straight up.
    Branch,
}

impl Shape {
    /// Both shapes.
    pub const ALL: [Shape; 2] = [Shape::Blob, Shape::Branch];

    /// A short lower-case name (`blob`, `branch`).
    pub fn name(self) -> &'static str {
        match self {
            Shape::Blob => "blob",
            Shape::Branch => "branch",
        }
    }
}

/// Slices and vertices per slice for about `vertices` input vertices: both grow as `√vertices`
/// (four times as many vertices per slice as slices), at least 3 slices of 16 vertices.
pub fn dimensions(vertices: usize) -> (usize, usize) {
    let per_slice = ((4.0 * vertices as f64).sqrt().round() as usize).max(16);
    let slices = (vertices / per_slice).max(3);
    (slices, per_slice)
}

/// The stack of `shape` with about `vertices` input vertices.
pub fn stack(shape: Shape, vertices: usize) -> ContourStack {
    match shape {
        Shape::Blob => blob(vertices),
        Shape::Branch => branch(vertices),
    }
}

fn one_object(name: &str, slices: Vec<Slice>) -> ContourStack {
    ContourStack {
        units: Some("mm".to_owned()),
        objects: vec![ContourObject {
            name: name.to_owned(),
            slices,
        }],
    }
}

/// A wobbly ellipsoid of about `vertices` input vertices: semi-axes 60 × 40 × 50 mm, radius
/// `√(1 − z²)` of the equator at normalised height `z`, five lobes of 8 % whose phase drifts
/// with height, vertices rotated by 0.37 of a step per slice.
pub fn blob(vertices: usize) -> ContourStack {
    let (count, n) = dimensions(vertices);
    let slices = (0..count)
        .map(|k| {
            let z = -1.0 + 2.0 * (k as f64 + 0.5) / count as f64;
            let radius = (1.0 - z * z).sqrt();
            let phase = 0.37 * k as f64 * TAU / n as f64;
            let points = (0..n)
                .map(|i| {
                    let theta = TAU * i as f64 / n as f64 + phase;
                    let r = radius * (1.0 + 0.08 * (5.0 * theta + 3.0 * z).sin());
                    DVec2::new(60.0 * r * theta.cos(), 40.0 * r * theta.sin())
                })
                .collect();
            Slice {
                z: 50.0 * z,
                rings: vec![Ring::new(points)],
            }
        })
        .collect();
    one_object("blob", slices)
}

/// A branching stack of about `vertices` input vertices: two discs of radius 20 mm centred at
/// `(±d, 0)`, their union's outline as one ring while they overlap (`d < r`) and two rings once
/// apart. `d` grows from `0.4 r` to `1.45 r` over the lower three quarters of the slices (the
/// split falls about 40 % of the way up); the top quarter repeats the last slice's rings
/// exactly, so its layers are walls only.
pub fn branch(vertices: usize) -> ContourStack {
    let (count, n) = dimensions(vertices);
    let r = 20.0;
    let frozen = (count * 3 / 4).max(1);
    let slices = (0..count)
        .map(|k| {
            let shape_k = k.min(frozen);
            let t = shape_k as f64 / frozen as f64;
            let d = r * (0.4 + 1.05 * t);
            let phase = 0.37 * shape_k as f64 * TAU / n as f64;
            let rings = if d < r {
                vec![union_outline(r, d, n)]
            } else {
                let half = n / 2;
                vec![
                    disc(DVec2::new(-d, 0.0), r, half, phase),
                    disc(DVec2::new(d, 0.0), r, n - half, -phase),
                ]
            };
            Slice {
                z: 2.0 * k as f64,
                rings,
            }
        })
        .collect();
    one_object("branch", slices)
}

/// `n` points on a circle, counter-clockwise, starting at angle `phase`.
fn disc(centre: DVec2, r: f64, n: usize, phase: f64) -> Ring {
    Ring::new(
        (0..n)
            .map(|i| {
                let theta = TAU * i as f64 / n as f64 + phase;
                centre + r * DVec2::new(theta.cos(), theta.sin())
            })
            .collect(),
    )
}

/// The outline of the union of the discs of radius `r` at `(±d, 0)` (`0 < d < r`), `n` points,
/// counter-clockwise: the right disc's outer arc from `(0, −h)` to `(0, h)`, then the left
/// disc's from `(0, h)` to `(0, −h)`, with `h = √(r² − d²)`. The two pinch points are placed
/// exactly on `x = 0`, once each.
fn union_outline(r: f64, d: f64, n: usize) -> Ring {
    let h = (r * r - d * d).sqrt();
    let beta = (d / r).acos();
    let half = n / 2;
    let mut points = Vec::with_capacity(n);
    // Right disc: angles from −(π − β) to π − β, the start being (0, −h).
    let right_span = 2.0 * (PI - beta);
    points.push(DVec2::new(0.0, -h));
    for j in 1..half {
        let theta = -(PI - beta) + right_span * j as f64 / half as f64;
        points.push(DVec2::new(d + r * theta.cos(), r * theta.sin()));
    }
    // Left disc: angles from β to 2π − β, the start being (0, h).
    let left = n - half;
    points.push(DVec2::new(0.0, h));
    for j in 1..left {
        let theta = beta + right_span * j as f64 / left as f64;
        points.push(DVec2::new(-d + r * theta.cos(), r * theta.sin()));
    }
    Ring::new(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata::core::ValidationLimits;

    #[test]
    fn sizes_are_close_to_the_request_and_valid() {
        for shape in Shape::ALL {
            for vertices in [1_000, 10_000, 100_000] {
                let stack = stack(shape, vertices);
                stack
                    .validate(&ValidationLimits::default())
                    .unwrap_or_else(|e| panic!("{} {vertices}: {e}", shape.name()));
                let got = stack.vertex_count() as f64;
                assert!(
                    (got / vertices as f64 - 1.0).abs() < 0.1,
                    "{} {vertices}: {got}",
                    shape.name()
                );
            }
        }
    }

    #[test]
    fn the_branch_splits() {
        let stack = branch(10_000);
        let rings: Vec<usize> = stack.objects[0]
            .slices
            .iter()
            .map(|s| s.rings.len())
            .collect();
        assert_eq!(rings[0], 1);
        assert_eq!(rings[rings.len() - 1], 2);
    }
}
