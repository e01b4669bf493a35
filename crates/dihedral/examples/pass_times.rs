//! CPU time of each pass on a noisy torus (Linux: `/proc/thread-self/schedstat`), as quoted in
//! docs/QUALITY.md.
//!
//! `cargo run -p strata-dihedral --release --example pass_times -- [N [PASSES [NOISE]]]` runs
//! the default options on the core torus with N × N/2 quads (2·N²/2 triangles; N = 1000 gives
//! 1M) and normal noise up to NOISE mean edge lengths (default 0.5).

use strata_dihedral::{OptimiseOptions, Optimiser, samples};

/// CPU seconds of this thread so far (0 where the kernel does not say).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns / 1e9)
}

fn arg<T: std::str::FromStr>(k: usize, default: T) -> T {
    std::env::args()
        .nth(k)
        .and_then(|a| a.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let (n, passes, noise): (u32, usize, f64) = (arg(1, 1000), arg(2, 3), arg(3, 0.5));
    let mut mesh = samples::noisy_torus(3.0, 1.0, n, n / 2, noise, 1);
    println!("{} triangles, noise {noise}", mesh.triangles.len());
    let options = OptimiseOptions {
        max_passes: passes,
        ..OptimiseOptions::default()
    };
    let t = cpu_seconds();
    let mut optimiser = match Optimiser::new(&mut mesh, &options) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return;
        }
    };
    println!("set-up {:.3} s", cpu_seconds() - t);
    while optimiser.wants_another_pass() {
        let t = cpu_seconds();
        let pass = optimiser.run_pass().stats;
        let dt = cpu_seconds() - t;
        println!(
            "pass {}: {dt:.3} s for {} edges ({:.2}M edges/s), {} tried, {} improved",
            optimiser.passes_run(),
            pass.edges_examined,
            pass.edges_examined as f64 / dt / 1e6,
            pass.edges_tried,
            pass.edges_improved
        );
    }
    let t = cpu_seconds();
    let report = optimiser.finish();
    println!("finish {:.3} s\n\n{report}", cpu_seconds() - t);
}
