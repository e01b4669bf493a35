//! Random slice pairs (proptest, fixed seeds): every pair goes through normalisation, the layer
//! overlay, the contract checker, geo's areas and the split fixpoint (`common::try_run`).
//!
//! 5,600 pairs in all, small polygons so the suite stays quick: star polygons in general
//! position, random (often self-intersecting) polygons on a coarse integer lattice so that edges
//! coincide and vertices land on edges, overlapping lattice rectangles (pixel-like contours with
//! collinear runs), and pairs where the upper slice is a slight edit of the lower one.
#![allow(clippy::unwrap_used)] // tests unwrap: a failure is the test failing

mod common;

use common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// `OVERLAY_STRESS=k` multiplies the number of cases (and shifts the seeds) for a long run.
fn config(cases: u32, seed: u64) -> Config {
    let stress: u32 = std::env::var("OVERLAY_STRESS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    Config {
        cases: cases * stress,
        rng_seed: RngSeed::Fixed(seed + u64::from(stress - 1)),
        failure_persistence: None,
        ..Config::default()
    }
}

fn check(lower: &[Vec<[f64; 2]>], upper: &[Vec<[f64; 2]>]) -> Result<(), TestCaseError> {
    try_run(lower, upper)
        .map(|_| ())
        .map_err(|e| TestCaseError::fail(format!("{e}\nlower {lower:?}\nupper {upper:?}")))
}

/// A star-shaped polygon: sorted angles, random radii.
fn star() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (
        -2.0..2.0f64,
        -2.0..2.0f64,
        prop::collection::vec((0.0..1.0f64, 0.3..3.0f64), 3..12),
    )
        .prop_map(|(cx, cy, mut spokes)| {
            spokes.sort_by(|a, b| a.0.total_cmp(&b.0));
            spokes
                .iter()
                .map(|&(t, r)| {
                    let angle = t * std::f64::consts::TAU;
                    [cx + r * angle.cos(), cy + r * angle.sin()]
                })
                .collect()
        })
}

/// A random polygon on the lattice {0..=6}²: coincident edges, vertices on edges, crossings.
fn lattice_ring() -> impl Strategy<Value = Vec<[f64; 2]>> {
    prop::collection::vec((0..=6i32, 0..=6i32), 3..8).prop_map(|points| {
        points
            .iter()
            .map(|&(x, y)| [f64::from(x), f64::from(y)])
            .collect()
    })
}

fn lattice_rect() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (0..6i32, 0..6i32, 1..4i32, 1..4i32).prop_map(|(x, y, w, h)| {
        rect(
            f64::from(x),
            f64::from(y),
            f64::from(x + w),
            f64::from(y + h),
        )
    })
}

/// The upper slice as a small edit of the lower one: a vertex moved on the lattice, a collinear
/// vertex inserted, or a shift.
fn edited(ring: Vec<[f64; 2]>, edit: (u8, usize, i32, i32)) -> Vec<[f64; 2]> {
    let (kind, at, dx, dy) = edit;
    let mut out = ring.clone();
    let i = at % ring.len();
    match kind % 3 {
        0 => {
            out[i][0] += f64::from(dx);
            out[i][1] += f64::from(dy);
        }
        1 => {
            let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
            out.insert(i + 1, [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]);
        }
        _ => {
            for p in &mut out {
                p[0] += f64::from(dx) * 0.5;
                p[1] += f64::from(dy) * 0.5;
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(config(1500, 0x5eed_0001))]
    #[test]
    fn star_pairs(lower in prop::collection::vec(star(), 1..3),
                  upper in prop::collection::vec(star(), 0..3)) {
        check(&lower, &upper)?;
    }
}

proptest! {
    #![proptest_config(config(2000, 0x5eed_0002))]
    #[test]
    fn lattice_pairs(lower in prop::collection::vec(lattice_ring(), 1..3),
                     upper in prop::collection::vec(lattice_ring(), 1..3)) {
        check(&lower, &upper)?;
    }
}

proptest! {
    #![proptest_config(config(1100, 0x5eed_0003))]
    #[test]
    fn rectangle_pairs(lower in prop::collection::vec(lattice_rect(), 1..4),
                       upper in prop::collection::vec(lattice_rect(), 1..4)) {
        check(&lower, &upper)?;
    }
}

proptest! {
    #![proptest_config(config(1000, 0x5eed_0004))]
    #[test]
    fn edited_pairs(ring in lattice_ring(),
                    edit in (0u8..3, 0usize..8, -1i32..=1, -1i32..=1)) {
        let upper = edited(ring.clone(), edit);
        check(&[ring], &[upper])?;
    }
}
