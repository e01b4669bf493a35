//! The bench regions, shared by `benches/stcc.rs` and `examples/cpu_time.rs` (included with
//! `#[path]`).

use spade::{ConstrainedDelaunayTriangulation, Point2};
use strata_core::{
    BoundaryEdge, BoundaryVertex, Colour, ColouredPolygon, ColouredRing, ContourPoint, DVec2,
    SegmentRef,
};

/// A star-shaped ring of `n` vertices (a wavy outline with radial noise of about two vertex
/// spacings, like a traced contour), snapped to a binary grid, coloured in alternating chains of
/// 1–64 edges.
pub fn region(n: usize) -> ColouredPolygon {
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

/// spade's `bulk_load_cdt` alone on the region's vertices and ring edges; the number of faces.
pub fn spade_alone(region: &ColouredPolygon) -> usize {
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
