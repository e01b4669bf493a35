//! One optimiser pass on noisy tori of 100k and 1M triangles (`cargo bench -p strata-dihedral`).
//!
//! Throughput is in edges examined per second: every edge of the mesh is measured once per
//! pass. `setup` is `Optimiser::new` alone (validation, half-edges, the "before" statistics);
//! `setup + pass` adds one full pass with the default options.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use strata_dihedral::{OptimiseOptions, Optimiser, samples};

fn bench(c: &mut Criterion) {
    let options = OptimiseOptions::default();
    let mut group = c.benchmark_group("dihedral");
    group.sample_size(10);
    for (n, m) in [(250u32, 200u32), (1000, 500)] {
        let mesh = samples::noisy_torus(3.0, 1.0, n, m, 0.5, 1);
        let triangles = mesh.triangles.len();
        let edges = triangles * 3 / 2;
        group.throughput(Throughput::Elements(edges as u64));
        group.bench_function(format!("setup/{triangles}"), |b| {
            b.iter_batched_ref(
                || mesh.clone(),
                |mesh| Optimiser::new(mesh, &options).map(|o| o.passes_run()),
                BatchSize::LargeInput,
            )
        });
        group.bench_function(format!("setup + pass/{triangles}"), |b| {
            b.iter_batched_ref(
                || mesh.clone(),
                |mesh| {
                    let mut o = Optimiser::new(mesh, &options).expect("a torus is closed");
                    o.run_pass().stats
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
