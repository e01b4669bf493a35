//! The bench of `benches/stcc.rs` in CPU time rather than wall-clock time: the medians of
//! this thread's CPU time (`/proc/thread-self/schedstat`, Linux only) for spade's bulk load
//! alone, `triangulate_plain` and `triangulate_region`. Robust against other processes sharing
//! the machine, which skew criterion's wall-clock figures. Timer resolution is a scheduler tick,
//! so the 1k figures are meaningless.
//!
//! `cargo run --release -p strata-stcc --example cpu_time`

use strata_stcc::{StccOptions, triangulate_plain, triangulate_region};

#[path = "../benches/support/regions.rs"]
mod regions;
use regions::{region, spade_alone};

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
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        let r = region(n);
        let reps = if n >= 1_000_000 {
            7
        } else if n >= 100_000 {
            9
        } else {
            31
        };
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..reps {
            let t = cpu();
            let p = triangulate_plain(&r).expect("ok");
            b.push(cpu() - t);
            drop(p);
            let t = cpu();
            spade_alone(&r);
            a.push(cpu() - t);
            let t = cpu();
            let q = triangulate_region(&r, &StccOptions::default()).expect("ok");
            c.push(cpu() - t);
            drop(q);
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (a, b, c) = (median(&mut a), median(&mut b), median(&mut c));
        println!(
            "n={n:>8} cpu median of {reps}: spade {:>9.2} ms  plain {:>9.2} ms  region {:>9.2} ms  region/spade {:.2}  region {:.0} kvert/s",
            a * 1e3,
            b * 1e3,
            c * 1e3,
            c / a,
            n as f64 / c / 1e3
        );
    }
}
