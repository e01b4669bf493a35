//! Writing a 10M-triangle mesh (a fine torus grid, 5M vertices) to every format, beside writing
//! the same number of bytes with one `write_all` (the floor any writer can reach). Target: every
//! format within 2× of its `write_all` baseline.
//!
//! `cargo bench -p strata-io --bench write_meshes` (set `STRATA_BENCH_TRIANGLES` for another
//! size). Files go to a temporary directory and are not synced (`durable: false`), and neither
//! is the baseline, so both measure encoding plus the copy into the page cache.

use std::hint::black_box;
use std::io::Write;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use strata_core::checks::samples::torus;
use strata_core::{NamedMesh, VertexClass};
use strata_io::{MeshFormat, WriteOptions, write_meshes};

const DEFAULT_TRIANGLES: usize = 10_000_000;

fn bench_mesh() -> Vec<NamedMesh> {
    let triangles: usize = std::env::var("STRATA_BENCH_TRIANGLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_TRIANGLES);
    // A torus of n × m quads has 2nm triangles and nm vertices; m ≈ 0.8 n.
    let quads = triangles / 2;
    let n = ((quads as f64 / 0.8).sqrt().round() as u32).max(3);
    let m = ((quads as f64 / f64::from(n)).round() as u32).max(3);
    let mut mesh = torus(1000.0, 300.0, n, m);
    // Runs of classes, as lift produces them.
    let classes = [
        VertexClass::Contour,
        VertexClass::Split,
        VertexClass::Steiner,
        VertexClass::Optimiser,
    ];
    for (i, class) in mesh.classes.iter_mut().enumerate() {
        *class = classes[(i / 1000) % 4];
    }
    vec![NamedMesh {
        name: "torus".into(),
        mesh,
    }]
}

fn writers(c: &mut Criterion) {
    let meshes = bench_mesh();
    let dir = tempfile::tempdir().expect("a temporary directory");
    let options = WriteOptions {
        durable: false,
        ..WriteOptions::default()
    };
    let mut group = c.benchmark_group("write_meshes");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    for format in MeshFormat::ALL {
        let path = dir
            .path()
            .join(format!("out-{format}.{}", format.extension()));
        let bytes = write_meshes(&path, &meshes, format, &options)
            .expect("the bench mesh is valid")
            .bytes;
        group.throughput(Throughput::Bytes(bytes));
        group.bench_function(format!("{format}"), |b| {
            b.iter(|| write_meshes(black_box(&path), &meshes, format, &options).expect("written"))
        });
        // The same bytes, already in memory, with one write_all.
        let content = std::fs::read(&path).expect("the file just written");
        let baseline = dir.path().join("baseline.bin");
        group.bench_function(format!("{format}-write_all"), |b| {
            b.iter(|| {
                let mut file = std::fs::File::create(&baseline).expect("created");
                file.write_all(black_box(&content)).expect("written");
            })
        });
        drop(content);
        std::fs::remove_file(&path).ok();
        std::fs::remove_file(&baseline).ok();
    }
    group.finish();
}

criterion_group!(benches, writers);
criterion_main!(benches);
