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

#[test]
fn a_vertex_a_grid_step_from_another_rings_edge_becomes_a_touch_at_that_vertex() {
    // The triangle's apex lies one grid step above the square's top edge. Left alone, the layer
    // overlay could snap the edge onto the apex where the square has no vertex; normalisation
    // routes the edge through the apex instead, so the rings touch at a vertex of both.
    let square = vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
    let rings = |apex: [f64; 2]| vec![square.clone(), vec![apex, [1.0, 6.0], [3.0, 6.0]]];
    // The grid depends only on the bounding box, which the apex does not change.
    let object = strata_core::ContourObject {
        name: "n".into(),
        slices: vec![slice(0.0, &rings([2.0, 4.0]))],
    };
    let step = choose_grid(&object, &OverlayOptions::default())
        .unwrap()
        .step;
    let apex = [2.0, 4.0 + step];
    let n = normalise(&rings(apex));
    let apex = DVec2::from(apex);
    let uses = n.rings.iter().flatten().filter(|&&p| p == apex).count();
    assert_eq!(uses, 2, "{:?}", n.rings);
    assert!(
        n.repairs
            .contains(&repair(0, RepairKind::ResolvedRingOverlap { other: 1 })),
        "{:?}",
        n.repairs
    );
    assert!((n.area() - 18.0).abs() < 1e-6, "{}", n.area());
}

#[test]
fn a_sliver_a_grid_step_wide_vanishes() {
    // The third point is the midpoint of the other two, up to rounding: a triangle about one
    // grid step wide on the grid of its object (whose other slice sets the bounding box),
    // which the layer overlay's snapping would fold onto itself.
    // (fixtures/regressions/sliver-triangle-snaps-into-a-self-touching-contour.json)
    let sliver = slice(
        1.0,
        &[vec![
            [202.92803382873535, 66.5972957611084],
            [164.4357566833496, 56.389265060424805],
            [183.68189430236816, 61.4932804107666],
        ]],
    );
    let other = slice(
        0.0,
        &[vec![
            [93.59966659545898, 293.5477924346924],
            [178.8073329925537, 154.64213943481445],
            [178.3466510772705, 53.021934509277344],
        ]],
    );
    let object = strata_core::ContourObject {
        name: "n".into(),
        slices: vec![other, sliver.clone()],
    };
    let options = OverlayOptions::default();
    let grid = choose_grid(&object, &options).unwrap();
    let n = normalise_slice(&sliver, &grid, &options).unwrap();
    check_normalised_slice(&n).unwrap();
    assert!(n.rings.is_empty(), "{:?}", n.rings);
    assert_eq!(
        n.repairs,
        vec![
            repair(0, RepairKind::ResolvedSelfIntersection),
            repair(0, RepairKind::Vanished)
        ]
    );
}
