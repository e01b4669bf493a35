//! Property tests: random closed meshes of the kinds the optimiser meets, checked after every
//! pass (closed, manifold, oriented, same genus and components, no vertex moved, contour edges
//! kept, no new self-intersection, sharpest first, faces used once, touched minimum raised).
//!
//! Fixed seeds, so a run is reproducible; a failing case is printed by proptest and belongs in
//! `optimise.rs` as a named regression test.

mod common;

use std::f64::consts::PI;

use common::optimise_checking_every_pass;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use strata_core::TriMesh;
use strata_core::checks::check_mesh;
use strata_dihedral::samples::{
    noisy_icosphere, noisy_torus, random_convex_polygon, staircase_radii, staircase_stack, tent,
};
use strata_dihedral::{OptimiseOptions, self_intersections};

fn config(seed: u64) -> Config {
    Config {
        cases: 12,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

fn options() -> impl Strategy<Value = OptimiseOptions> {
    (90.0..170.0f64, 1usize..4, any::<bool>()).prop_map(|(gamma, passes, lock)| OptimiseOptions {
        target_angle: gamma.to_radians(),
        max_passes: passes,
        lock_contours: lock,
        ..OptimiseOptions::default()
    })
}

/// Generated meshes are test inputs, not guaranteed solids: skip the rare invalid one.
fn usable(mesh: &TriMesh) -> bool {
    check_mesh(mesh).is_valid_solid() && self_intersections(mesh).is_empty()
}

/// Slice radii that either repeat (a wall) or change by at least 2.5 pixels.
fn radii(len: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Vec<f64>> {
    (
        4.0..9.0f64,
        proptest::collection::vec((any::<bool>(), 2.5..5.0f64, any::<bool>()), len),
    )
        .prop_map(|(first, steps)| {
            let mut r = vec![first];
            for (wall, step, grow) in steps {
                let last = r[r.len() - 1];
                let next = if wall {
                    last
                } else if grow || last - step < 3.5 {
                    last + step
                } else {
                    last - step
                };
                r.push(next);
            }
            r
        })
}

proptest! {
    #![proptest_config(config(0x5EED_0001))]
    #[test]
    fn perturbed_icospheres(noise in 0.1..0.9f64, seed in any::<u64>(), options in options()) {
        let mut mesh = noisy_icosphere(2, 1.0, noise, seed);
        prop_assume!(usable(&mesh));
        optimise_checking_every_pass(&mut mesh, &options);
    }
}

proptest! {
    #![proptest_config(config(0x5EED_0002))]
    #[test]
    fn noisy_tori(n in 12u32..28, m in 6u32..14, noise in 0.1..0.7f64, seed in any::<u64>(), options in options()) {
        let mut mesh = noisy_torus(3.0, 1.0, n, m, noise, seed);
        prop_assume!(usable(&mesh));
        optimise_checking_every_pass(&mut mesh, &options);
    }
}

proptest! {
    #![proptest_config(config(0x5EED_0003))]
    #[test]
    fn random_tents(
        n in 5usize..24,
        long in 1.5..6.0f64,
        wide in 0.4..1.5f64,
        height in 0.3..4.0f64,
        seed in any::<u64>(),
        options in options(),
    ) {
        let mut mesh = tent(&random_convex_polygon(n, [long, wide], seed), 0.0, height, 0.5);
        prop_assume!(usable(&mesh));
        optimise_checking_every_pass(&mut mesh, &options);
    }
}

proptest! {
    #![proptest_config(config(0x5EED_0004))]
    #[test]
    fn random_staircase_lofts(
        outer in radii(1..=4),
        aspect in 0.6..1.0f64,
        spacing in 0.5..3.0f64,
        options in options(),
    ) {
        let stack = staircase_radii(&outer, None, aspect, spacing, 1.0);
        let mut mesh = staircase_stack(&stack);
        prop_assume!(usable(&mesh));
        optimise_checking_every_pass(&mut mesh, &options);
    }
}

proptest! {
    #![proptest_config(config(0x5EED_0005))]
    #[test]
    fn random_staircase_tori(
        half_widths in radii(1..=3),
        spacing in 0.5..3.0f64,
        options in options(),
    ) {
        // Outline R + w and hole R - w: both change by the same steps of 2.5 pixels or more.
        let major = half_widths.iter().copied().fold(0.0, f64::max) + 4.0;
        let outer: Vec<f64> = half_widths.iter().map(|w| major + w).collect();
        let holes: Vec<f64> = half_widths.iter().map(|w| major - w).collect();
        let stack = staircase_radii(&outer, Some(&holes), 1.0, spacing, 1.0);
        let mut mesh = staircase_stack(&stack);
        prop_assume!(usable(&mesh));
        optimise_checking_every_pass(&mut mesh, &options);
    }
}

#[test]
fn generators_are_mostly_usable() {
    // The properties skip invalid inputs; make sure they are not skipping everything.
    let usable_count = (0..8u64)
        .filter(|&s| {
            usable(&tent(
                &random_convex_polygon(12, [4.0, 1.0], s),
                0.0,
                2.0,
                0.5,
            ))
        })
        .count()
        + (0..8u64)
            .filter(|&s| usable(&noisy_icosphere(2, 1.0, 0.5, s)))
            .count();
    assert!(usable_count >= 14, "{usable_count} of 16");
    let _ = PI;
}
