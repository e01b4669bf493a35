//! STCC on one region of 1k … 1M boundary vertices, beside spade's `bulk_load_cdt` alone on the
//! same vertices and constraint edges (the floor: T1 is one bulk load).
//!
//! `cargo bench -p strata-stcc --bench stcc`; throughput is in boundary vertices per second.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use strata_stcc::{StccOptions, triangulate_plain, triangulate_region};

#[path = "support/regions.rs"]
mod regions;
use regions::{region, spade_alone};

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
