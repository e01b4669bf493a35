//! A canonical, rounded summary of one layer (pixel staircases sharing collinear runs, plus a
//! crossing ring), so that any change in what the overlay outputs shows up in review.
#![allow(clippy::unwrap_used)] // tests unwrap: a failure is the test failing

mod common;

use std::fmt::Write;

use common::*;
use strata_core::{BoundaryVertex, ContourPoint, LayerOverlay};

fn place(p: Option<ContourPoint>) -> String {
    match p {
        None => "-".into(),
        Some(ContourPoint::Vertex { ring, vertex }) => format!("v{ring}.{vertex}"),
        Some(ContourPoint::OnSegment(s)) => format!("s{}.{}", s.ring, s.segment),
    }
}

fn vertex(v: &BoundaryVertex) -> String {
    format!(
        "({:.3}, {:.3}) {}/{}",
        v.position.x,
        v.position.y,
        place(v.lower),
        place(v.upper)
    )
}

fn summary(o: &LayerOverlay) -> String {
    let mut out = String::new();
    for (name, set) in [("falling", &o.falling), ("rising", &o.rising)] {
        for (k, polygon) in set.iter().enumerate() {
            writeln!(out, "{name} {k}: area {:.4}", polygon.area()).unwrap();
            for (r, ring) in polygon.rings().enumerate() {
                writeln!(out, "  ring {r}:").unwrap();
                for (v, e) in ring.vertices.iter().zip(&ring.edges) {
                    writeln!(
                        out,
                        "    {} -> {:?} s{}.{}",
                        vertex(v),
                        e.colour,
                        e.segment.ring,
                        e.segment.segment
                    )
                    .unwrap();
                }
            }
        }
    }
    for w in &o.walls {
        writeln!(out, "wall {} -> {}", vertex(&w.start), vertex(&w.end)).unwrap();
    }
    for j in &o.junctions {
        writeln!(out, "junction {}", vertex(j)).unwrap();
    }
    for (name, splits) in [("lower", &o.lower_splits), ("upper", &o.upper_splits)] {
        for s in splits.iter() {
            writeln!(
                out,
                "{name} split s{}.{} ({:.3}, {:.3})",
                s.segment.ring, s.segment.segment, s.position.x, s.position.y
            )
            .unwrap();
        }
    }
    out
}

#[test]
fn staircases_and_a_crossing_ring() {
    let lower = [staircase_lower(), vec![[6.0, 0.0], [8.0, 0.0], [7.0, 2.0]]];
    let upper = [staircase_upper(), vec![[6.0, 1.0], [8.0, 1.0], [7.0, 3.0]]];
    let layer = run(&lower, &upper);
    insta::assert_snapshot!(summary(&layer.overlay));
}
