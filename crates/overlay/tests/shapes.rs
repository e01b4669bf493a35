//! Hand-made layers: identical, touching, crossing, nested, collinear-overlapping,
//! vertex-on-edge and empty slices, each run through every check of `common::run` (slice
//! validity, the layer contract, areas against geo, the split fixpoint) plus its own assertions.
#![allow(clippy::unwrap_used)] // tests unwrap: a failure is the test failing

mod common;

use common::*;
use strata_core::{Colour, ContourPoint, DVec2, SegmentRef, SplitPoint};

fn colours(polygon: &strata_core::ColouredPolygon) -> (usize, usize) {
    let blue = polygon
        .rings()
        .flat_map(|r| &r.edges)
        .filter(|e| e.colour == Colour::Blue)
        .count();
    (
        blue,
        polygon.rings().map(|r| r.edges.len()).sum::<usize>() - blue,
    )
}

fn area(polygons: &[strata_core::ColouredPolygon]) -> f64 {
    polygons.iter().map(|p| p.area()).sum()
}

#[test]
fn crossing_squares() {
    let layer = run(&[rect(0.0, 0.0, 4.0, 4.0)], &[rect(2.0, 2.0, 6.0, 6.0)]);
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 1));
    assert_eq!(area(&o.falling), 12.0);
    assert_eq!(area(&o.rising), 12.0);
    assert_eq!(colours(&o.falling[0]), (4, 2));
    assert_eq!(colours(&o.rising[0]), (2, 4));
    // Two crossings, each splitting one lower and one upper segment.
    assert_eq!(o.junctions.len(), 2);
    assert!(o.junctions.iter().all(|j| matches!(
        (j.lower, j.upper),
        (
            Some(ContourPoint::OnSegment(_)),
            Some(ContourPoint::OnSegment(_))
        )
    )));
    assert_eq!(o.lower_splits.len(), 2);
    assert_eq!(o.upper_splits.len(), 2);
    assert!(o.walls.is_empty());
}

#[test]
fn identical_contours_are_all_walls() {
    let ring = vec![[0.0, 0.0], [3.0, 0.0], [5.0, 1.0], [5.0, 5.0], [1.0, 4.0]];
    let rings = [ring.clone()];
    let layer = run(&rings, &rings);
    let o = &layer.overlay;
    assert!(o.falling.is_empty() && o.rising.is_empty());
    assert_eq!(o.walls.len(), ring.len());
    let mut covered: Vec<u32> = o.walls.iter().map(|w| w.lower.segment).collect();
    covered.sort_unstable();
    assert_eq!(covered, (0..ring.len() as u32).collect::<Vec<_>>());
    assert_eq!(o.junctions.len(), ring.len());
    assert!(o.lower_splits.is_empty() && o.upper_splits.is_empty());
    // Solid to the left of every wall: the walls run counter-clockwise.
    for w in &o.walls {
        let (a, b) = layer.lower.segment(w.lower);
        assert_eq!((w.start.position, w.end.position), (a, b));
    }
}

#[test]
fn identical_but_for_a_collinear_vertex() {
    // The upper square has an extra vertex in the middle of its bottom edge: the wall is cut
    // there, the lower segment is not split (the point is refined on the upper contour only).
    let layer = run(
        &[rect(0.0, 0.0, 4.0, 4.0)],
        &[vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [4.0, 0.0],
            [4.0, 4.0],
            [0.0, 4.0],
        ]],
    );
    let o = &layer.overlay;
    assert!(o.falling.is_empty() && o.rising.is_empty());
    assert_eq!(o.walls.len(), 5);
    assert!(o.lower_splits.is_empty() && o.upper_splits.is_empty());
    let mid = o
        .junctions
        .iter()
        .find(|j| j.position == DVec2::new(2.0, 0.0))
        .expect("the collinear vertex is a junction");
    assert!(matches!(mid.lower, Some(ContourPoint::OnSegment(_))));
    assert!(matches!(mid.upper, Some(ContourPoint::Vertex { .. })));
}

#[test]
fn touching_at_a_vertex_from_outside() {
    let layer = run(&[rect(0.0, 0.0, 2.0, 2.0)], &[rect(2.0, 2.0, 4.0, 4.0)]);
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 1));
    assert_eq!(colours(&o.falling[0]), (4, 0));
    assert_eq!(colours(&o.rising[0]), (0, 4));
    assert_eq!(o.junctions.len(), 1);
    assert!(matches!(
        (o.junctions[0].lower, o.junctions[0].upper),
        (
            Some(ContourPoint::Vertex { .. }),
            Some(ContourPoint::Vertex { .. })
        )
    ));
    // The falling square's corner at the junction knows its upper place too.
    let corner = o.falling[0]
        .outer
        .vertices
        .iter()
        .find(|v| v.position == DVec2::new(2.0, 2.0))
        .unwrap();
    assert!(corner.upper.is_some());
}

#[test]
fn touching_along_an_edge_from_outside() {
    // Side by side: the shared edge has the solid on opposite sides, so it bounds the falling
    // region (Blue) and the rising region (Red), and is no wall.
    let layer = run(&[rect(0.0, 0.0, 2.0, 2.0)], &[rect(2.0, 0.0, 4.0, 2.0)]);
    let o = &layer.overlay;
    assert!(o.walls.is_empty());
    assert_eq!((o.falling.len(), o.rising.len()), (1, 1));
    assert_eq!(colours(&o.falling[0]), (4, 0));
    assert_eq!(colours(&o.rising[0]), (0, 4));
    assert_eq!(area(&o.falling), 4.0);
    assert_eq!(o.junctions.len(), 2);
}

#[test]
fn touching_along_an_edge_from_inside() {
    // The upper square sits inside the lower one on part of its bottom edge: that part is a wall.
    let layer = run(&[rect(0.0, 0.0, 4.0, 4.0)], &[rect(1.0, 0.0, 3.0, 2.0)]);
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 0));
    assert_eq!(area(&o.falling), 12.0);
    assert_eq!(o.walls.len(), 1);
    let w = &o.walls[0];
    assert_eq!(
        (w.start.position, w.end.position),
        (DVec2::new(1.0, 0.0), DVec2::new(3.0, 0.0))
    );
    // The lower bottom edge is split where the upper square leaves it.
    assert_eq!(o.lower_splits.len(), 2);
    assert!(o.upper_splits.is_empty());
    assert_eq!(colours(&o.falling[0]), (5, 3));
}

#[test]
fn touching_at_a_vertex_from_inside() {
    // An upper triangle inside the lower square whose apex touches the bottom edge: the falling
    // region is the square with a hole that touches its outer ring at one vertex.
    let layer = run(
        &[rect(0.0, 0.0, 4.0, 4.0)],
        &[vec![[2.0, 0.0], [3.0, 2.0], [1.0, 2.0]]],
    );
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 0));
    assert_eq!(o.falling[0].holes.len(), 1);
    assert_eq!(o.falling[0].outer.vertices.len(), 5);
    assert_eq!(area(&o.falling), 14.0);
    assert_eq!(
        o.lower_splits,
        vec![SplitPoint {
            segment: SegmentRef {
                ring: 0,
                segment: 0
            },
            position: DVec2::new(2.0, 0.0)
        }]
    );
}

#[test]
fn vertex_on_edge_from_outside() {
    let layer = run(
        &[rect(0.0, 0.0, 4.0, 4.0)],
        &[vec![[2.0, 4.0], [3.0, 6.0], [1.0, 6.0]]],
    );
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 1));
    assert_eq!(o.falling[0].outer.vertices.len(), 5);
    assert_eq!(o.junctions.len(), 1);
    assert_eq!(o.lower_splits.len(), 1);
    assert!(o.upper_splits.is_empty());
}

#[test]
fn nested_island_in_a_hole() {
    // Lower: a square with a hole; upper: an island inside that hole.
    let layer = run(
        &[rect(0.0, 0.0, 8.0, 8.0), rect(2.0, 2.0, 6.0, 6.0)],
        &[rect(3.0, 3.0, 5.0, 5.0)],
    );
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 1));
    assert_eq!(o.falling[0].holes.len(), 1);
    assert_eq!(area(&o.falling), 48.0);
    assert_eq!(area(&o.rising), 4.0);
    assert!(o.junctions.is_empty());

    // Lower: square, hole, island in the hole; upper: the big square. The island's ring is
    // inside the upper region, so it bounds the rising region (the hole minus the island).
    let layer = run(
        &[
            rect(0.0, 0.0, 8.0, 8.0),
            rect(2.0, 2.0, 6.0, 6.0),
            rect(3.0, 3.0, 5.0, 5.0),
        ],
        &[rect(0.0, 0.0, 8.0, 8.0)],
    );
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (0, 1));
    assert_eq!(o.rising[0].holes.len(), 1);
    assert_eq!(area(&o.rising), 12.0);
    assert_eq!(o.walls.len(), 4);
}

#[test]
fn collinear_overlapping_edges() {
    let layer = run(&[rect(0.0, 0.0, 4.0, 4.0)], &[rect(2.0, 0.0, 6.0, 4.0)]);
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 1));
    assert_eq!(area(&o.falling), 8.0);
    assert_eq!(area(&o.rising), 8.0);
    // [2, 4] × {0, 4} are shared with the solid above / below on both: walls.
    assert_eq!(o.walls.len(), 2);
    assert_eq!(o.junctions.len(), 4);
}

#[test]
fn a_slice_against_an_empty_slice() {
    let lower = [rect(0.0, 0.0, 4.0, 4.0), rect(1.0, 1.0, 2.0, 2.0)];
    let layer = run(&lower, &[]);
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (1, 0));
    assert_eq!(area(&o.falling), 15.0);
    assert!(o.junctions.is_empty() && o.walls.is_empty());
    assert!(o.falling.iter().all(|p| p.is_single_coloured()));

    let layer = run(&[], &lower);
    assert_eq!(
        (layer.overlay.falling.len(), layer.overlay.rising.len()),
        (0, 1)
    );
    assert_eq!(colours(&layer.overlay.rising[0]), (0, 8));

    let layer = run(&[], &[]);
    assert_eq!(layer.overlay, strata_core::LayerOverlay::default());
}

#[test]
fn pinched_lower_slice() {
    // Two lower squares touching at (2, 2): one position, one identity (the first occurrence).
    let layer = run(
        &[rect(0.0, 0.0, 2.0, 2.0), rect(2.0, 2.0, 4.0, 4.0)],
        &[rect(1.0, 1.0, 3.0, 3.0)],
    );
    let o = &layer.overlay;
    assert_eq!((o.falling.len(), o.rising.len()), (2, 2));
    let pinch = DVec2::new(2.0, 2.0);
    let places: Vec<_> = o
        .falling
        .iter()
        .chain(&o.rising)
        .flat_map(|p| p.rings())
        .flat_map(|r| &r.vertices)
        .filter(|v| v.position == pinch)
        .map(|v| v.lower)
        .collect();
    assert!(places.len() >= 2);
    assert!(places.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn pixel_staircases_share_collinear_runs() {
    let (lower, upper) = (staircase_lower(), staircase_upper());
    let layer = run(&[lower], &[upper]);
    let o = &layer.overlay;
    // The bottom run is shared with the solid on the same side: walls, cut at the upper's
    // collinear vertices.
    assert!(o.walls.len() >= 3);
    // Collinear input vertices stay vertices of the normalised slices.
    assert_eq!(layer.upper.vertex_count(), 10);
}

#[test]
fn extra_splits_are_inserted_and_returned() {
    let layer = run(&[rect(0.0, 0.0, 4.0, 4.0)], &[rect(2.0, 2.0, 6.0, 6.0)]);
    let bottom = SegmentRef {
        ring: 0,
        segment: 0,
    };
    let (a, b) = layer.lower.segment(bottom);
    assert_eq!((a, b), (DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0)));
    let quarter = a + (b - a) * 0.25;
    // One exactly on the segment, one a grid step off it (as a neighbour's junction may be).
    let off = a + (b - a) * 0.5 + DVec2::new(0.0, layer.grid.step);
    let extras = [
        SplitPoint {
            segment: bottom,
            position: off,
        },
        SplitPoint {
            segment: bottom,
            position: quarter,
        },
    ];
    let o = overlay_with(&layer, &extras, &[]);
    let on_bottom: Vec<DVec2> = o
        .lower_splits
        .iter()
        .filter(|s| s.segment == bottom)
        .map(|s| s.position)
        .collect();
    assert_eq!(on_bottom, vec![quarter, off], "in order along the segment");
    // Returned again, the same layer comes back.
    let again = overlay_with(&layer, &o.lower_splits, &o.upper_splits);
    assert_eq!(again, o);
    // The falling region's bottom edge is cut at both.
    let bottom_vertices = o.falling[0]
        .outer
        .vertices
        .iter()
        .filter(|v| v.lower == Some(ContourPoint::OnSegment(bottom)))
        .count();
    assert_eq!(bottom_vertices, 2);
}

#[test]
fn holes_touching_each_other_and_the_outer_ring() {
    let layer = run(
        &[
            rect(0.0, 0.0, 8.0, 8.0),
            rect(1.0, 1.0, 4.0, 4.0),
            rect(4.0, 4.0, 7.0, 7.0),
            vec![[0.0, 6.0], [2.0, 5.0], [2.0, 7.0]],
        ],
        &[rect(-1.0, -1.0, 3.0, 3.0)],
    );
    assert!(!layer.overlay.falling.is_empty());
}

#[test]
fn unusable_inputs_are_named() {
    use strata_core::Side;
    use strata_overlay::{OverlayError, OverlayOptions, SliceProblem, SplitProblem, overlay_layer};
    let layer = run(&[rect(0.0, 0.0, 4.0, 4.0)], &[rect(2.0, 2.0, 6.0, 6.0)]);
    let options = OverlayOptions::default();
    let unknown = SplitPoint {
        segment: SegmentRef {
            ring: 0,
            segment: 9,
        },
        position: DVec2::new(1.0, 0.0),
    };
    assert_eq!(
        overlay_layer(
            &layer.lower,
            &layer.upper,
            &layer.grid,
            &[],
            &[unknown],
            &options
        ),
        Err(OverlayError::InvalidSplit {
            side: Side::Upper,
            index: 0,
            problem: SplitProblem::UnknownSegment
        })
    );
    let off_grid = SplitPoint {
        segment: SegmentRef {
            ring: 0,
            segment: 0,
        },
        position: DVec2::new(1.0 + layer.grid.step / 3.0, 0.0),
    };
    assert!(matches!(
        overlay_layer(
            &layer.lower,
            &layer.upper,
            &layer.grid,
            &[off_grid],
            &[],
            &options
        ),
        Err(OverlayError::InvalidSplit {
            side: Side::Lower,
            problem: SplitProblem::NotOnGrid,
            ..
        })
    ));
    let mut moved = layer.lower.clone();
    moved.rings[0][2].x += layer.grid.step / 4.0;
    assert!(matches!(
        overlay_layer(&moved, &layer.upper, &layer.grid, &[], &[], &options),
        Err(OverlayError::InvalidSlice {
            side: Side::Lower,
            ring: 0,
            vertex: 2,
            problem: SliceProblem::NotOnGrid,
            ..
        })
    ));
    let mut repeated = layer.upper.clone();
    let first = repeated.rings[0][0];
    repeated.rings[0].insert(1, first);
    assert!(matches!(
        overlay_layer(&layer.lower, &repeated, &layer.grid, &[], &[], &options),
        Err(OverlayError::InvalidSlice {
            side: Side::Upper,
            problem: SliceProblem::RepeatedVertex,
            ..
        })
    ));
}
