//! Normalisation: the even-odd region, orientation, kept vertices and the typed repair list.
#![allow(clippy::unwrap_used)] // tests unwrap: a failure is the test failing

mod common;

use common::*;
use strata_core::{DVec2, Grid, NormalisedSlice, Repair, RepairKind, Slice};
use strata_overlay::{
    OverlayError, OverlayOptions, check_normalised_slice, choose_grid, normalise_slice,
};

fn normalise(rings: &[Vec<[f64; 2]>]) -> NormalisedSlice {
    let slice = slice(0.0, rings);
    let object = strata_core::ContourObject {
        name: "n".into(),
        slices: vec![slice.clone()],
    };
    let options = OverlayOptions::default();
    let grid = choose_grid(&object, &options).unwrap();
    let n = normalise_slice(&slice, &grid, &options).unwrap();
    check_normalised_slice(&n).unwrap();
    n
}

fn repair(ring: usize, kind: RepairKind) -> Repair {
    Repair {
        ring: Some(ring),
        kind,
    }
}

fn ring_areas(n: &NormalisedSlice) -> Vec<f64> {
    let mut areas: Vec<f64> = n
        .rings
        .iter()
        .map(|r| strata_core::signed_area2(r) / 2.0)
        .collect();
    areas.sort_by(f64::total_cmp);
    areas
}

#[test]
fn a_clean_ring_is_kept_as_is_but_oriented() {
    // Clockwise in the file, with collinear vertices: comes out counter-clockwise, all kept,
    // starting at its smallest vertex.
    let n = normalise(&[vec![
        [0.0, 2.0],
        [0.0, 4.0],
        [4.0, 4.0],
        [4.0, 0.0],
        [2.0, 0.0],
        [0.0, 0.0],
    ]]);
    assert!(n.repairs.is_empty());
    assert_eq!(n.rings.len(), 1);
    assert_eq!(n.rings[0].len(), 6);
    assert_eq!(n.rings[0][0], DVec2::new(0.0, 0.0));
    assert_eq!(n.rings[0][1], DVec2::new(2.0, 0.0));
    assert_eq!(n.area(), 16.0);
}

#[test]
fn figure_eight_is_resolved_by_even_odd() {
    let n = normalise(&[vec![[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]]);
    assert_eq!(
        n.repairs,
        vec![repair(0, RepairKind::ResolvedSelfIntersection)]
    );
    assert_eq!(ring_areas(&n), vec![4.0, 4.0]);
}

#[test]
fn overlapping_rings_give_their_symmetric_difference() {
    let n = normalise(&[rect(0.0, 0.0, 4.0, 4.0), rect(2.0, 2.0, 6.0, 6.0)]);
    assert_eq!(
        n.repairs,
        vec![repair(0, RepairKind::ResolvedRingOverlap { other: 1 })]
    );
    assert_eq!(n.area(), 24.0);
}

#[test]
fn nesting_decides_holes_and_islands_whatever_the_orientation() {
    // All three given counter-clockwise.
    let n = normalise(&[
        rect(0.0, 0.0, 8.0, 8.0),
        rect(2.0, 2.0, 6.0, 6.0),
        rect(3.0, 3.0, 5.0, 5.0),
    ]);
    assert!(n.repairs.is_empty());
    assert_eq!(ring_areas(&n), vec![-16.0, 4.0, 64.0]);
}

#[test]
fn identical_rings_cancel_and_are_reported() {
    let n = normalise(&[rect(0.0, 0.0, 2.0, 2.0), rect(0.0, 0.0, 2.0, 2.0)]);
    assert!(n.rings.is_empty());
    assert_eq!(
        n.repairs,
        vec![
            repair(0, RepairKind::ResolvedRingOverlap { other: 1 }),
            repair(0, RepairKind::Vanished),
            repair(1, RepairKind::Vanished),
        ]
    );
}

#[test]
fn repeated_points_and_spikes_are_removed() {
    let n = normalise(&[vec![
        [0.0, 0.0],
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 4.0],
        [2.0, 4.0],
        [2.0, 6.0],
        [2.0, 4.0],
        [0.0, 4.0],
        [0.0, 0.0],
    ]]);
    assert_eq!(
        n.repairs,
        vec![
            repair(0, RepairKind::MergedRepeatedPoints { removed: 2 }),
            repair(0, RepairKind::RemovedSpikes { removed: 2 }),
        ]
    );
    assert_eq!(
        n.rings,
        vec![vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(4.0, 0.0),
            DVec2::new(4.0, 4.0),
            DVec2::new(2.0, 4.0),
            DVec2::new(0.0, 4.0),
        ]]
    );
}

#[test]
fn points_merge_when_they_land_on_one_grid_point() {
    // A coarse grid of step 1: (0.2, 0.1) lands on (0, 0).
    let grid = Grid {
        origin: DVec2::ZERO,
        step: 1.0,
    };
    let s = slice(0.0, &[vec![[0.0, 0.0], [0.2, 0.1], [3.0, 0.0], [3.0, 3.0]]]);
    let n = normalise_slice(&s, &grid, &OverlayOptions::default()).unwrap();
    assert_eq!(
        n.repairs,
        vec![repair(0, RepairKind::MergedRepeatedPoints { removed: 1 })]
    );
    assert_eq!(n.vertex_count(), 3);
}

#[test]
fn degenerate_rings_vanish() {
    let n = normalise(&[
        rect(0.0, 0.0, 2.0, 2.0),
        vec![[5.0, 5.0], [6.0, 6.0], [5.0, 5.0]],
        vec![[7.0, 7.0], [8.0, 8.0], [9.0, 9.0]],
    ]);
    assert_eq!(n.rings.len(), 1);
    assert_eq!(
        n.repairs,
        vec![
            repair(1, RepairKind::MergedRepeatedPoints { removed: 1 }),
            repair(1, RepairKind::RemovedSpikes { removed: 2 }),
            repair(1, RepairKind::Vanished),
            repair(2, RepairKind::RemovedSpikes { removed: 3 }),
            repair(2, RepairKind::Vanished),
        ]
    );
}

#[test]
fn touching_rings_are_reported_and_kept_simple() {
    // Two squares sharing a corner, and a hole touching the outer ring of a third square.
    let n = normalise(&[
        rect(0.0, 0.0, 2.0, 2.0),
        rect(2.0, 2.0, 4.0, 4.0),
        rect(10.0, 0.0, 14.0, 4.0),
        vec![[10.0, 2.0], [12.0, 1.0], [12.0, 3.0]],
    ]);
    assert_eq!(
        n.repairs,
        vec![
            repair(0, RepairKind::ResolvedRingOverlap { other: 1 }),
            repair(2, RepairKind::ResolvedRingOverlap { other: 3 }),
        ]
    );
    assert_eq!(ring_areas(&n), vec![-2.0, 4.0, 4.0, 16.0]);
}

#[test]
fn bad_points_are_named() {
    let s = Slice {
        z: 2.5,
        rings: vec![strata_core::Ring::new(vec![
            DVec2::ZERO,
            DVec2::new(1.0, f64::INFINITY),
            DVec2::new(1.0, 1.0),
        ])],
    };
    let grid = Grid {
        origin: DVec2::ZERO,
        step: 1.0,
    };
    let err = normalise_slice(&s, &grid, &OverlayOptions::default()).unwrap_err();
    assert_eq!(
        err,
        OverlayError::NonFinite {
            slice: None,
            z: 2.5,
            ring: 0,
            point: 1
        }
    );
    let far = slice(0.0, &[vec![[0.0, 0.0], [1e10, 0.0], [0.0, 1.0]]]);
    assert!(matches!(
        normalise_slice(&far, &grid, &OverlayOptions::default()),
        Err(OverlayError::OutsideGrid {
            ring: 0,
            point: 1,
            ..
        })
    ));
    assert!(matches!(
        normalise_slice(&far, &grid, &OverlayOptions { grid_bits: 31 }),
        Err(OverlayError::GridBitsOutOfRange { grid_bits: 31 })
    ));
}
