//! Times the pipeline on a synthetic stack (wavy circles that cross between slices).
use std::time::Instant;
use strata::core::{ContourObject, ContourStack, DVec2, Ring, Slice};
use strata::{Options, reconstruct};
fn main() {
    let n: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let slices: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let threads: usize = std::env::args().nth(3).unwrap().parse().unwrap();
    let per = n / slices;
    let stack = ContourStack {
        units: None,
        objects: vec![ContourObject {
            name: "wavy".into(),
            slices: (0..slices)
                .map(|k| {
                    let phase = k as f64 * 0.37;
                    Slice {
                        z: k as f64,
                        rings: vec![Ring::new(
                            (0..per)
                                .map(|i| {
                                    let a = std::f64::consts::TAU * i as f64 / per as f64;
                                    let r = 100.0
                                        + 3.0 * (a * 40.0 + phase).sin()
                                        + 5.0 * (k as f64 * 0.2).sin();
                                    DVec2::new(r * a.cos(), r * a.sin())
                                })
                                .collect(),
                        )],
                    }
                })
                .collect(),
        }],
    };
    let options = Options {
        threads: Some(threads),
        ..Options::default()
    };
    let t = Instant::now();
    let r = reconstruct(&stack, &options).unwrap();
    let dt = t.elapsed().as_secs_f64();
    let o = &r.objects[0];
    println!(
        "{n} vertices, {slices} slices, {threads} threads: {dt:.3} s = {:.0} vertices/s; {} triangles; times {:?}",
        n as f64 / dt,
        o.mesh.triangle_count(),
        o.report.times
    );
}
