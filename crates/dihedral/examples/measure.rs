//! Prints the optimiser's before/after figures on the crate's Strata-like sample meshes.
//!
//! `cargo run -p strata-dihedral --release --example measure [-- GAMMA_DEG [PASSES [unlocked]]]`

use strata_dihedral::{OptimiseOptions, measure, samples};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut options = OptimiseOptions::default();
    if let Some(g) = args.get(1).and_then(|a| a.parse::<f64>().ok()) {
        options.target_angle = g.to_radians();
    }
    if let Some(p) = args.get(2).and_then(|a| a.parse::<usize>().ok()) {
        options.max_passes = p;
    }
    if args.get(3).is_some_and(|a| a == "unlocked") {
        options.lock_contours = false;
    }
    println!(
        "γ = {:.1}°, at most {} passes, contours {}\n",
        options.target_angle.to_degrees(),
        options.max_passes,
        if options.lock_contours {
            "locked"
        } else {
            "unlocked"
        }
    );
    for (name, mesh) in samples::fixtures() {
        match measure(&mesh, &options) {
            Ok((report, _)) => {
                println!(
                    "### {name} ({} triangles)\n\n{report}",
                    mesh.triangles.len()
                );
                let per_pass: Vec<String> = report
                    .per_pass
                    .iter()
                    .map(|p| format!("{}/{}", p.edges_improved, p.edges_tried))
                    .collect();
                println!("improved/tried per pass: {}\n", per_pass.join(", "));
            }
            Err(e) => println!("### {name}: {e}\n"),
        }
    }
}
