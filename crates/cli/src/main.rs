//! The `strata` command line.
//!
//! Exit status: 0 when the command succeeded, 1 when the input (a file or the command line) is
//! bad or the output cannot be written (nothing is left half-written), 2 on an internal error
//! (a bug).

mod build;
mod check;
mod demo;
mod input;
mod inspect;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit status for bad input and unwritable output: something the user can fix.
const EXIT_BAD_INPUT: u8 = 1;
/// What to do when an output file cannot be written.
const WRITE_HELP: &str =
    "check that the folder exists and that you may write there, and that the disk is not full";
/// Exit status for internal errors (bugs).
const EXIT_INTERNAL: u8 = 2;

/// Closed, watertight 3D solids from stacks of parallel planar contours.
#[derive(Parser)]
#[command(
    name = "strata",
    version,
    after_help = "Examples:\n  strata demo                                       reconstruct the shipped demo into strata-demo/\n  strata build fixtures/y-branch.json -o y.glb      reconstruct a contour file\n  strata check fixtures/y-branch.json               validate a contour stack and summarise it\n\nExit status: 0 ok, 1 bad input or unwritable output, 2 internal error."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reconstruct every object of a contour file and write one mesh file.
    ///
    /// Reads strata-contours/1 JSON or DICOM RTSTRUCT (by content), prints one line per object
    /// (triangles, watertight, volume, minimum dihedral angle against the paper's α/8 bound,
    /// time) and optionally writes the full report as JSON and a picture.
    Build(build::BuildArgs),
    /// Run the whole pipeline on a shipped stack (a bifurcating vessel with a lumen, 48 slices).
    ///
    /// Needs no input file; writes the mesh, the report and a picture into a folder.
    Demo(demo::DemoArgs),
    /// Draw one layer's overlay and STCC triangulation (the paper's Fig. 1-3) as SVG.
    Inspect(inspect::InspectArgs),
    /// Validate a contour file and summarise it.
    ///
    /// Prints objects, slices, contours, vertices, bounding box, slice spacing, and what was
    /// repaired or rejected.
    Check(check::CheckArgs),
    /// Draw a shaded picture of a mesh file (SVG or PNG).
    ///
    /// A three-quarter view by default, or any azimuth and elevation; coloured by object or by
    /// vertex class; optionally with a histogram of the dihedral angles.
    Render(strata_cli::render::command::RenderArgs),
    /// Panics on purpose, so that the tests can check how internal errors are reported.
    #[cfg(debug_assertions)]
    #[command(hide = true)]
    DebugPanic,
}

/// Why a command did not succeed.
pub enum Failure {
    /// The input is bad; the message says where and what to do (exit status 1).
    BadInput(String),
    /// The output could not be written (exit status 1).
    Output(std::io::Error),
    /// An output file could not be written; the message names it (exit status 1).
    Write(String),
    /// A bug: something the library guarantees did not hold (exit status 2).
    Internal(String),
}

impl From<std::io::Error> for Failure {
    fn from(error: std::io::Error) -> Self {
        Failure::Output(error)
    }
}

fn run(cli: &Cli) -> Result<(), Failure> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match &cli.command {
        Command::Build(args) => build::run(args, &mut out)?,
        Command::Demo(args) => demo::run(args, &mut out)?,
        Command::Inspect(args) => inspect::run(args, &mut out)?,
        Command::Check(args) => check::run(args, &mut out)?,
        Command::Render(args) => {
            use strata_cli::render::command::{RenderFailure, run};
            run(args, &mut out).map_err(|failure| match failure {
                RenderFailure::BadInput(message) => Failure::BadInput(message),
                RenderFailure::Output(error) => Failure::Output(error),
            })?;
        }
        #[cfg(debug_assertions)]
        Command::DebugPanic => panic!("debug-panic was asked to panic"),
    }
    out.flush()?;
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            let _ = error.print();
            // --help and --version are not errors; a bad command line is bad input.
            return if error.use_stderr() {
                ExitCode::from(EXIT_BAD_INPUT)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<&str>()
            .copied()
            .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
            .unwrap_or("(no message)");
        let place = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "strata: internal error: {message}{place}\n\
             This is a bug in strata, not a problem with your input. Please report it at {}/issues \
             with the command line and, if you can, the input file.",
            env!("CARGO_PKG_REPOSITORY")
        );
    }));
    match std::panic::catch_unwind(|| run(&cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(Failure::BadInput(message))) => {
            eprintln!("{message}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Ok(Err(Failure::Output(error))) => {
            eprintln!("error: cannot write the output: {error}\n  help: {WRITE_HELP}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Ok(Err(Failure::Write(message))) => {
            eprintln!("error: cannot write the output: {message}\n  help: {WRITE_HELP}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Ok(Err(Failure::Internal(message))) => {
            eprintln!(
                "strata: internal error: {message}\n\
                 This is a bug in strata, not a problem with your input. Please report it at {}/issues \
                 with the command line and, if you can, the input file.",
                env!("CARGO_PKG_REPOSITORY")
            );
            ExitCode::from(EXIT_INTERNAL)
        }
        // The panic hook has already said what happened.
        Err(_) => ExitCode::from(EXIT_INTERNAL),
    }
}
