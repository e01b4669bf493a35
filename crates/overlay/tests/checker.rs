//! The contract checker must reject broken overlays: each test corrupts a valid layer in one way.
#![allow(clippy::unwrap_used)] // tests unwrap: a failure is the test failing

mod common;

use common::*;
use strata_core::{Colour, ContourPoint, DVec2, LayerOverlay};
use strata_overlay::check_layer_overlay;

/// A layer with regions of both kinds, walls, splits and junctions of every sort.
fn layer() -> Layer {
    let layer = run(
        &[rect(0.0, 0.0, 4.0, 4.0), rect(1.0, 1.0, 2.0, 2.0)],
        &[vec![
            [2.0, 0.0],
            [6.0, 0.0],
            [6.0, 4.0],
            [2.0, 4.0],
            [2.0, 3.0],
            [3.0, 2.0],
        ]],
    );
    let o = &layer.overlay;
    assert!(!o.falling.is_empty() && !o.rising.is_empty() && !o.walls.is_empty());
    assert!(!o.lower_splits.is_empty() && !o.junctions.is_empty());
    layer
}

/// Corrupts the layer's overlay and returns the checker's complaint.
fn rejects(corrupt: impl FnOnce(&mut LayerOverlay)) -> String {
    let layer = layer();
    let mut overlay = layer.overlay.clone();
    corrupt(&mut overlay);
    assert_ne!(overlay, layer.overlay, "the corruption changed nothing");
    check_layer_overlay(&layer.lower, &layer.upper, &overlay)
        .expect_err("the checker accepted a corrupted overlay")
}

#[test]
fn the_valid_layer_passes() {
    let layer = layer();
    check_layer_overlay(&layer.lower, &layer.upper, &layer.overlay).unwrap();
}

#[test]
fn a_missing_wall_is_caught() {
    rejects(|o| {
        o.walls.pop();
    });
}

#[test]
fn a_duplicated_wall_is_caught() {
    rejects(|o| o.walls.push(o.walls[0]));
}

#[test]
fn a_wrong_colour_is_caught() {
    rejects(|o| {
        let e = &mut o.falling[0].outer.edges[0];
        e.colour = match e.colour {
            Colour::Blue => Colour::Red,
            Colour::Red => Colour::Blue,
        };
    });
}

#[test]
fn a_wrong_segment_is_caught() {
    rejects(|o| {
        let e = &mut o.rising[0].outer.edges[0];
        e.segment.segment = (e.segment.segment + 1) % 4;
    });
}

#[test]
fn a_missing_place_is_caught() {
    rejects(|o| {
        let v = o.falling[0]
            .outer
            .vertices
            .iter_mut()
            .find(|v| v.lower.is_some() && v.upper.is_some())
            .unwrap();
        v.upper = None;
    });
}

#[test]
fn a_wrong_identity_is_caught() {
    rejects(|o| {
        let v = o.falling[0]
            .outer
            .vertices
            .iter_mut()
            .find(|v| matches!(v.lower, Some(ContourPoint::Vertex { .. })))
            .unwrap();
        if let Some(ContourPoint::Vertex { vertex, .. }) = &mut v.lower {
            *vertex = (*vertex + 1) % 4;
        }
    });
}

#[test]
fn a_missing_split_is_caught() {
    rejects(|o| {
        o.lower_splits.pop();
    });
}

#[test]
fn an_extra_split_is_caught() {
    rejects(|o| {
        let mut s = o.lower_splits[0];
        s.segment.ring = 0;
        s.segment.segment = 0;
        s.position = DVec2::new(0.5, 0.0);
        o.lower_splits.insert(0, s);
    });
}

#[test]
fn unsorted_junctions_are_caught() {
    rejects(|o| o.junctions.reverse());
}

#[test]
fn a_reversed_ring_is_caught() {
    rejects(|o| {
        let ring = &mut o.falling[0].outer;
        ring.vertices.reverse();
        ring.edges.reverse();
        ring.edges.rotate_left(1);
    });
}

#[test]
fn a_moved_vertex_is_caught() {
    rejects(|o| {
        o.rising[0].outer.vertices[1].position += DVec2::new(0.25, 0.0);
    });
}

#[test]
fn a_dropped_region_is_caught() {
    rejects(|o| {
        o.rising.pop();
    });
}
