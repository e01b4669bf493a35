//! Hand-made layers: identical, touching, crossing, nested, collinear-overlapping,
//! vertex-on-edge and empty slices, each run through every check.

mod common;

use common::*;
use strata_core::{Colour, ContourPoint, SegmentRef};

#[test]
fn smoke_crossing_squares() {
    let layer = run(&[rect(0.0, 0.0, 4.0, 4.0)], &[rect(2.0, 2.0, 6.0, 6.0)]);
    assert_eq!(layer.overlay.falling.len(), 1);
    assert_eq!(layer.overlay.rising.len(), 1);
    assert_eq!(layer.overlay.junctions.len(), 2);
    assert!(layer.overlay.walls.is_empty());
}
