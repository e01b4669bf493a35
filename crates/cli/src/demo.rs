//! `strata demo`: the whole pipeline on a shipped fixture, with no input file needed.

use std::io::Write;
use std::path::PathBuf;

use strata::io::MeshFormat;
use strata::{Options, Reconstruction};

use crate::Failure;
use crate::build::{Outputs, print_summary, write_outputs};

/// The demo stack: a vessel with a lumen that bifurcates, 48 slices (fixtures/demo.json).
const DEMO_JSON: &str = include_str!("../../../fixtures/demo.json");

/// Arguments of `strata demo`.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Example:\n  strata demo                 writes strata-demo/demo.glb, demo-report.json and demo.svg\n  strata demo --out /tmp/d    the same into /tmp/d\n\nExit status: 0 ok, 1 the folder cannot be written, 2 internal error."
)]
pub struct DemoArgs {
    /// The folder to write into (created if missing).
    #[arg(long, default_value = "strata-demo")]
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Reconstructs the demo stack.
pub fn demo_reconstruction(threads: Option<usize>) -> Result<Reconstruction, Failure> {
    let read = strata::io::parse_contours_json(DEMO_JSON.as_bytes(), "demo.json")
        .map_err(|e| Failure::Internal(format!("the shipped demo stack does not read: {e}")))?;
    let options = Options {
        threads,
        ..Options::default()
    };
    strata::reconstruct(&read.stack, &options)
        .map_err(|e| Failure::Internal(format!("the shipped demo stack does not reconstruct: {e}")))
}

/// Runs `strata demo`.
pub fn run(args: &DemoArgs, out: &mut impl Write) -> Result<(), Failure> {
    std::fs::create_dir_all(&args.out).map_err(|e| {
        Failure::BadInput(format!(
            "error: cannot create the folder {}: {e}\n  help: pass --out with a folder you can write to",
            args.out.display()
        ))
    })?;
    writeln!(
        out,
        "Reconstructing the demo stack (a bifurcating vessel with a lumen, 48 slices) ..."
    )?;
    let result = demo_reconstruction(args.threads)?;
    let mesh = args.out.join("demo.glb");
    let report = args.out.join("demo-report.json");
    let picture = args.out.join("demo.svg");
    write_outputs(
        &result,
        "demo.json (built in)",
        Some("mm"),
        &Outputs {
            mesh: &mesh,
            format: MeshFormat::Glb,
            report: Some(&report),
            picture: Some(picture.clone()),
        },
    )?;
    print_summary(out, &result, Some("mm"))?;
    writeln!(
        out,
        "wrote {} (open it in any glTF viewer), {} and {}",
        mesh.display(),
        report.display(),
        picture.display()
    )?;
    Ok(())
}
