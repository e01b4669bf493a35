//! `cargo xtask shape`: the shape of the surface on many generated stacks.
//!
//! ```text
//! cargo xtask shape [--seeds N] [--seed S]
//! ```
//!
//! Builds every stack of `strata_tests::families::all(seed)` for the `N` seeds from `S` on
//! (default 10 from 2026: 510 stacks) with the default options, from all their slices, and
//! tables the report's shape figures per family: triangles with an angle below 5° and below
//! 1°, and the stacks with folds (dihedral angles below 30° at edges the input does not force
//! sharp), then names those stacks. A survey, not a gate: it fails only when a build fails.

use rayon::prelude::*;

struct Args {
    seeds: u64,
    seed: u64,
}

fn parse(args: &[String]) -> Result<Args, String> {
    let mut parsed = Args {
        seeds: 10,
        seed: 2026,
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |what: &str| crate::flag_value(&mut it, arg, what);
        match arg.as_str() {
            "--seeds" => parsed.seeds = crate::whole_number(arg, &value("a number")?)?,
            "--seed" => parsed.seed = crate::whole_number(arg, &value("a number")?)?,
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(parsed)
}

/// One built stack.
struct Built {
    family: &'static str,
    name: String,
    mesh: Result<strata::MeshReport, String>,
}

/// Runs the task; returns the process exit status.
pub fn run(args: &[String]) -> i32 {
    let args = match parse(args) {
        Ok(args) => args,
        Err(message) => {
            eprintln!("error: {message}\nusage: cargo xtask shape [--seeds N] [--seed S]");
            return 2;
        }
    };
    let stacks: Vec<(u64, strata_tests::families::FamilyStack)> = (args.seed
        ..args.seed + args.seeds)
        .flat_map(|seed| {
            strata_tests::families::all(seed)
                .into_iter()
                .map(move |s| (seed, s))
        })
        .collect();
    eprintln!(
        "shape: {} stacks from seeds {}..{}",
        stacks.len(),
        args.seed,
        args.seed + args.seeds
    );
    let options = strata::Options {
        threads: Some(1),
        ..strata::Options::default()
    };
    let built: Vec<Built> = stacks
        .par_iter()
        .map(|(seed, stack)| Built {
            family: stack.family,
            name: format!("{}@{seed}", stack.name),
            mesh: strata::reconstruct(&stack.stack, &options)
                .map(|r| r.objects[0].report.mesh.clone())
                .map_err(|e| e.to_string()),
        })
        .collect();
    let mut families: Vec<&'static str> = built.iter().map(|b| b.family).collect();
    families.sort_unstable();
    families.dedup();
    println!(
        "| family | stacks | triangles | below 5° | below 1° | stacks with folds < 30° | fold edges | min unforced dihedral |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut failed = 0;
    let row = |label: &str, of: &dyn Fn(&Built) -> bool| {
        let meshes: Vec<&strata::MeshReport> = built
            .iter()
            .filter(|b| of(b))
            .filter_map(|b| b.mesh.as_ref().ok())
            .collect();
        let triangles: usize = meshes.iter().map(|m| m.triangles).sum();
        let share = |n: usize| 100.0 * n as f64 / triangles.max(1) as f64;
        let below_5: usize = meshes.iter().map(|m| m.triangles_below_5).sum();
        let below_1: usize = meshes.iter().map(|m| m.triangles_below_1).sum();
        let folded = meshes.iter().filter(|m| m.folds_below_30 > 0).count();
        let folds: usize = meshes.iter().map(|m| m.folds_below_30).sum();
        let worst = meshes
            .iter()
            .map(|m| m.min_dihedral_unforced)
            .fold(f64::INFINITY, f64::min);
        println!(
            "| {label} | {} | {triangles} | {:.2} % | {:.2} % | {folded} | {folds} | {worst:.2}° |",
            meshes.len(),
            share(below_5),
            share(below_1),
        );
    };
    for family in &families {
        row(family, &|b| b.family == *family);
    }
    row("**all**", &|_| true);
    let mut folded: Vec<(&str, usize, f64)> = Vec::new();
    for b in &built {
        match &b.mesh {
            Ok(m) if m.folds_below_30 > 0 => {
                folded.push((&b.name, m.folds_below_30, m.min_dihedral_unforced));
            }
            Ok(_) => {}
            Err(e) => {
                eprintln!("error: {}: {e}", b.name);
                failed += 1;
            }
        }
    }
    folded.sort_by(|a, b| a.2.total_cmp(&b.2));
    println!();
    println!("stacks with folds (fold edges, min unforced dihedral):");
    for (name, folds, worst) in folded {
        println!("- {name}: {folds}, {worst:.2}°");
    }
    i32::from(failed > 0)
}
