//! The whole pipeline, `strata::reconstruct` with default options, on the synthetic stacks of
//! `strata_tests::synthetic` (a wobbly ellipsoid and a ring splitting into two) at about 10k
//! and 100k input vertices; throughput is in input vertices per second. Beside each size,
//! `bare_cdts` is the floor: spade's `bulk_load_cdt` alone on every region the pipeline
//! triangulates (`strata_tests::floor`).
//!
//! `cargo bench -p strata-tests --bench reconstruct`. The 1M-vertex stacks take tens of seconds
//! per run, too long for criterion's ten samples on a small machine: they run only when
//! `STRATA_BENCH_1M` is set, and `cargo xtask bench` measures them (best of a few runs) by default.
//!
//! The bench lives in `strata-tests` rather than `crates/strata` because the crate map
//! (`tests/integration/crate_graph.rs`) forbids `strata` depending on `strata-tests`, even as a
//! dev-dependency, and the generator is shared with `cargo xtask bench` from here.

use std::time::Duration;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use strata::{Options, reconstruct};
use strata_tests::floor;
use strata_tests::synthetic::{self, Shape};

fn bench(c: &mut Criterion) {
    let mut sizes = vec![10_000usize, 100_000];
    if std::env::var_os("STRATA_BENCH_1M").is_some() {
        sizes.push(1_000_000);
    }
    let options = Options::default();
    for shape in Shape::ALL {
        let mut group = c.benchmark_group(format!("reconstruct_{}", shape.name()));
        group.sample_size(10);
        group.warm_up_time(Duration::from_secs(1));
        for &size in &sizes {
            let stack = synthetic::stack(shape, size);
            group.throughput(Throughput::Elements(stack.vertex_count() as u64));
            group.measurement_time(Duration::from_secs(match size {
                0..=10_000 => 6,
                10_001..=100_000 => 15,
                _ => 60,
            }));
            group.bench_with_input(BenchmarkId::from_parameter(size), &stack, |b, stack| {
                b.iter(|| {
                    reconstruct(stack, &options)
                        .expect("the synthetic stacks reconstruct")
                        .objects
                        .len()
                })
            });
            // The floor beside it: spade's bulk loads alone on the same regions.
            let regions = floor::layer_regions(&stack, &options).expect("the stacks overlay");
            group.bench_with_input(BenchmarkId::new("bare_cdts", size), &regions, |b, r| {
                b.iter_batched(|| r.clone(), floor::bare_cdts, BatchSize::LargeInput)
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
