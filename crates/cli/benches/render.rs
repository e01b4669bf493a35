//! Render throughput: PNG and SVG of tori from 10k to 1M triangles, 800×600.
//!
//! `cargo bench -p strata-cli --bench render`

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use strata::core::NamedMesh;
use strata::core::checks::samples::torus;
use strata_cli::render::{RenderOptions, render_png, render_svg};

/// A torus of about `triangles` triangles (2·n·m with n = 2m).
fn ring(triangles: usize) -> Vec<NamedMesh> {
    let m = ((triangles / 4) as f64).sqrt().round() as u32;
    vec![NamedMesh {
        name: "ring".into(),
        mesh: torus(3.0, 1.0, 2 * m, m),
    }]
}

fn bench(c: &mut Criterion) {
    let options = RenderOptions::default();
    let mut group = c.benchmark_group("render_png");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    for triangles in [10_000, 100_000, 1_000_000] {
        let meshes = ring(triangles);
        group.throughput(Throughput::Elements(meshes[0].mesh.triangle_count() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(triangles), &meshes, |b, m| {
            b.iter(|| render_png(black_box(m), &options).expect("renders"));
        });
    }
    group.finish();
    let mut group = c.benchmark_group("render_svg");
    group.sample_size(10);
    for triangles in [10_000, 100_000] {
        let meshes = ring(triangles);
        group.throughput(Throughput::Elements(meshes[0].mesh.triangle_count() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(triangles), &meshes, |b, m| {
            b.iter(|| render_svg(black_box(m), &options).len());
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
