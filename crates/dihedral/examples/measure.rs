//! Prints the optimiser's before/after figures on the crate's Strata-like sample meshes
//! (`strata_dihedral::samples::fixtures`), as recorded in docs/QUALITY.md.
//!
//! ```text
//! cargo run -p strata-dihedral --release --example measure                 # default options
//! cargo run -p strata-dihedral --release --example measure -- 100 2        # γ = 100°, 2 passes
//! cargo run -p strata-dihedral --release --example measure -- 120 3 unlocked
//! cargo run -p strata-dihedral --release --example measure -- sweep        # γ × passes table
//! ```

use strata_dihedral::{OptimiseOptions, measure, samples};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).is_some_and(|a| a == "sweep") {
        sweep();
        return;
    }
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

/// Gain in the worst-10 % mean (over as many edges as before) and triangles added, for a grid
/// of γ and pass limits.
fn sweep() {
    println!("| mesh | γ | 1 pass | 2 passes | 3 passes | 4 passes |");
    println!("|---|---:|---|---|---|---|");
    for (name, mesh) in samples::fixtures() {
        for gamma in [90.0, 100.0, 110.0, 120.0, 135.0, 150.0] {
            let cells: Vec<String> = (1..=4)
                .map(|passes| {
                    let options = OptimiseOptions {
                        target_angle: f64::to_radians(gamma),
                        max_passes: passes,
                        ..OptimiseOptions::default()
                    };
                    match measure(&mesh, &options) {
                        Ok((r, out)) => format!(
                            "{:+.1}° / {:+.1}° (+{:.0} % tri)",
                            r.worst_10pct_gain_deg(),
                            r.worst_same_count_gain_deg(),
                            100.0
                                * (out.triangles.len() as f64 / mesh.triangles.len() as f64 - 1.0)
                        ),
                        Err(e) => e.to_string(),
                    }
                })
                .collect();
            println!("| {name} | {gamma}° | {} |", cells.join(" | "));
        }
    }
}
