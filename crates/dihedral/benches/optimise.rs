//! One optimiser pass on noisy tori of 100k and 1M triangles (`cargo bench -p strata-dihedral`).
//!
//! Throughput is in edges examined per second: every edge of the mesh is measured once per
//! pass. `setup` is `Optimiser::new` alone (validation, half-edges, the "before" statistics);
//! `setup + pass` adds the first pass with the default options (the heaviest one: it builds the
//! spatial grid and makes most of the moves). Noise is the largest normal displacement in mean
//! edge lengths: at 0.5, 11 % of the edges get a Steiner point in the first pass; at 0.35, 4.5 %.
//!
//! Time is the benchmark thread's **CPU time** (Linux `/proc/thread-self/schedstat`), not wall
//! time: the development machine is shared by several builds, and wall time there measures the
//! queue for the CPU. Elsewhere it falls back to wall time.

use std::time::{SystemTime, UNIX_EPOCH};

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use strata_dihedral::{OptimiseOptions, Optimiser, samples};

/// CPU time of the current thread in nanoseconds.
struct ThreadCpuTime;

fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| {
            SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
        })
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().saturating_sub(start)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NanosFormatter
    }
}

/// Formats nanoseconds as ms or s, and throughput per CPU second.
struct NanosFormatter;

impl ValueFormatter for NanosFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (div, unit) = if typical >= 1e9 {
            (1e9, "s (cpu)")
        } else {
            (1e6, "ms (cpu)")
        };
        values.iter_mut().for_each(|v| *v /= div);
        unit
    }

    fn scale_throughputs(
        &self,
        _typical: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        let n = match throughput {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) => {
                *n as f64
            }
            _ => 1.0,
        };
        values.iter_mut().for_each(|v| *v = n / (*v / 1e9) / 1e6);
        "M edges/s (cpu)"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

fn bench(c: &mut Criterion<ThreadCpuTime>) {
    let options = OptimiseOptions::default();
    let mut group = c.benchmark_group("dihedral");
    group.sample_size(10);
    for (n, m, noise) in [(250u32, 200u32, 0.5), (1000, 500, 0.5), (1000, 500, 0.35)] {
        let mesh = samples::noisy_torus(3.0, 1.0, n, m, noise, 1);
        let triangles = mesh.triangles.len();
        let edges = triangles * 3 / 2;
        group.throughput(Throughput::Elements(edges as u64));
        if noise == 0.5 {
            group.bench_function(format!("setup/{triangles}"), |b| {
                b.iter_batched_ref(
                    || mesh.clone(),
                    |mesh| Optimiser::new(mesh, &options).map(|o| o.passes_run()),
                    BatchSize::LargeInput,
                )
            });
        }
        group.bench_function(format!("setup + pass/{triangles}/noise {noise}"), |b| {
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

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = bench
}
criterion_main!(benches);
