//! STCC on one region of 1k … 1M boundary vertices, beside spade's `bulk_load_cdt` alone on the
//! same vertices and constraint edges (the floor: T1 is one bulk load).
//!
//! `cargo bench -p strata-stcc --bench stcc`; throughput is in boundary vertices per second.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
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

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("stcc");
    group.warm_up_time(Duration::from_secs(1));
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        let r = region(n);
        group.throughput(Throughput::Elements(n as u64));
        group.sample_size(if n >= 100_000 { 10 } else { 30 });
        group.measurement_time(Duration::from_secs(if n >= 1_000_000 { 20 } else { 5 }));
        group.bench_with_input(BenchmarkId::new("spade_bulk_load_cdt", n), &r, |b, r| {
            b.iter(|| spade_alone(r))
        });
        group.bench_with_input(BenchmarkId::new("triangulate_plain", n), &r, |b, r| {
            b.iter(|| triangulate_plain(r).expect("valid").triangles.len())
        });
        group.bench_with_input(BenchmarkId::new("triangulate_region", n), &r, |b, r| {
            b.iter(|| {
                triangulate_region(r, &StccOptions::default())
                    .expect("valid")
                    .triangles
                    .len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
