//! Phase timing (exploration only).
//! STCC on one region of 1k … 1M boundary vertices, beside spade's `bulk_load_cdt` alone on the
//! same vertices and constraint edges (the floor: T1 is one bulk load).
//!
//! `cargo bench -p strata-stcc --bench stcc`; throughput is in boundary vertices per second.

use spade::{ConstrainedDelaunayTriangulation, Point2};
use strata_core::{
    BoundaryEdge, BoundaryVertex, Colour, ColouredPolygon, ColouredRing, ContourPoint, DVec2,
    SegmentRef,
};
use strata_stcc::{StccOptions, triangulate_plain, triangulate_region};

/// A star-shaped ring of `n` vertices (a wavy outline with radial noise of about two vertex
/// spacings, like a traced contour), snapped to a binary grid, coloured in alternating chains of
/// 1–64 edges.
fn region(n: usize) -> ColouredPolygon {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let unit = 2f64.powi(-40);
    let mut vertices = Vec::with_capacity(n);
    let mut edges = Vec::with_capacity(n);
    let mut colour = Colour::Blue;
    let mut chain_left = 0;
    for k in 0..n {
        let theta = std::f64::consts::TAU * k as f64 / n as f64;
        let r = 1.0 + 0.2 * (5.0 * theta).sin() + 2.0 * std::f64::consts::TAU / n as f64 * next();
        let p = (DVec2::from_angle(theta) * r / unit).round() * unit;
        if chain_left == 0 {
            colour = if colour == Colour::Blue {
                Colour::Red
            } else {
                Colour::Blue
            };
            chain_left = 1 + (next() * 64.0) as usize;
        }
        chain_left -= 1;
        let place = Some(ContourPoint::Vertex {
            ring: 0,
            vertex: k as u32,
        });
        vertices.push(BoundaryVertex {
            position: p,
            lower: place,
            upper: place,
        });
        edges.push(BoundaryEdge {
            colour,
            segment: SegmentRef {
                ring: 0,
                segment: k as u32,
            },
        });
    }
    ColouredPolygon {
        outer: ColouredRing { vertices, edges },
        holes: Vec::new(),
    }
}

fn spade_alone(region: &ColouredPolygon) -> usize {
    let n = region.outer.vertices.len();
    let points: Vec<Point2<f64>> = region
        .outer
        .vertices
        .iter()
        .map(|v| Point2::new(v.position.x, v.position.y))
        .collect();
    let edges: Vec<[usize; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
    let cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::bulk_load_cdt(points, edges)
        .expect("valid bench region");
    spade::Triangulation::num_inner_faces(&cdt)
}

/// CPU time of this thread (ns), from /proc: robust against other processes on the machine.
fn cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
    s.split_whitespace()
        .next()
        .and_then(|x| x.parse::<f64>().ok())
        .expect("ns")
        / 1e9
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let r = region(n);
    for _ in 0..3 {
        let t = cpu();
        let p = triangulate_plain(&r).expect("ok");
        let b = cpu() - t;
        drop(p);
        let t = cpu();
        let f = spade_alone(&r);
        let a = cpu() - t;
        let t = cpu();
        let q = triangulate_region(&r, &StccOptions::default()).expect("ok");
        let c = cpu() - t;
        println!(
            "n={n} cpu: spade {a:.3}s ({f} faces) plain {b:.3}s region {c:.3}s ({} tris) ratio {:.3}",
            q.triangles.len(),
            c / a
        );
    }
}
