//! `strata build IN -o OUT`: reconstruct every object and write one mesh file.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use strata::core::NamedMesh;
use strata::io::{MeshFormat, WriteOptions};
use strata::lift::GreenHeight;
use strata::{Caps, MeshReport, ObjectReconstruction, Options, Reconstruction, RunReport};

use crate::Failure;
use crate::input::{Input, read_input};

/// Arguments of `strata build`.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Examples:\n  strata build fixtures/y-branch.json -o y-branch.glb --report y-branch-report.json\n  strata build plan.dcm --roi Liver --roi Heart -o organs.obj --optimise=3\n\nExit status: 0 ok, 1 bad input or unwritable output (nothing is written), 2 internal error\n(a bug, including a mesh that fails its watertight, manifold or volume checks; nothing is\nwritten then either)."
)]
pub struct BuildArgs {
    /// The contour file: strata-contours/1 JSON or DICOM RTSTRUCT, recognised by content.
    pub input: PathBuf,
    /// The mesh file to write; the format follows the extension (.glb .obj .stl .ply) unless
    /// --format says otherwise.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the full quality report as JSON.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// How the first and last slice are closed.
    #[arg(long, value_enum, default_value_t = CapsArg::Flat)]
    pub caps: CapsArg,
    /// Height of the green Steiner points between two slices.
    #[arg(long, value_enum, default_value_t = GreenArg::Mid)]
    pub green_height: GreenArg,
    /// Run the dihedral-angle optimiser (paper §3) for up to PASSES passes (2 when no number is
    /// given). Contour edges stay locked.
    #[arg(long, value_name = "PASSES", num_args = 0..=1, require_equals = true, default_missing_value = "2")]
    pub optimise: Option<usize>,
    /// With --optimise: let the optimiser split contour edges too (the mesh then no longer
    /// contains every input contour edge; the report says so).
    #[arg(long, requires = "optimise")]
    pub optimise_unlocked: bool,
    /// With --optimise: the target angle γ in degrees; only edges sharper than this get a
    /// Steiner point (default 120: creases where the surface turns by more than 60°).
    #[arg(long, value_name = "DEGREES", requires = "optimise", default_value_t = 120.0,
          value_parser = parse_target_angle)]
    pub optimise_target: f64,
    /// Only these objects (ROI names in RTSTRUCT, object names in JSON); repeatable.
    #[arg(long = "roi", value_name = "NAME")]
    pub rois: Vec<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output format, overriding the extension: glb, obj, stl, stl-ascii, ply.
    #[arg(long)]
    pub format: Option<String>,
    /// Also write a shaded picture of the mesh beside the output (OUT with .svg).
    #[arg(long)]
    pub picture: bool,
    /// No progress bar and no summary.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `--caps`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CapsArg {
    /// The triangulated slice region at the slice's height.
    Flat,
    /// Interpolate to an empty slice half a slice spacing beyond.
    Tent,
}

/// `--green-height`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GreenArg {
    /// Half-way between the slices (the paper; Theorem 3 assumes it).
    Mid,
    /// By distance to the lower and upper contour (smoother; no Theorem 3 bound).
    Distance,
}

/// `--optimise-target`: an angle strictly between 0 and 180 degrees.
fn parse_target_angle(text: &str) -> Result<f64, String> {
    let degrees: f64 = text
        .parse()
        .map_err(|_| format!("{text:?} is not a number of degrees"))?;
    if degrees > 0.0 && degrees < 180.0 {
        Ok(degrees)
    } else {
        Err(format!("{degrees} is not between 0 and 180 degrees"))
    }
}

/// The reconstruction options `args` ask for.
pub fn options(args: &BuildArgs) -> Options {
    Options {
        caps: match args.caps {
            CapsArg::Flat => Caps::Flat,
            CapsArg::Tent => Caps::Tent,
        },
        green_height: match args.green_height {
            GreenArg::Mid => GreenHeight::Mid,
            GreenArg::Distance => GreenHeight::Distance,
        },
        optimise: args
            .optimise
            .map(|passes| strata::dihedral::OptimiseOptions {
                max_passes: passes,
                lock_contours: !args.optimise_unlocked,
                target_angle: args.optimise_target.to_radians(),
                ..Default::default()
            }),
        threads: args.threads,
        ..Options::default()
    }
}

/// The mesh format for `output`, from `--format` or the extension.
pub fn mesh_format(output: &Path, format: Option<&str>) -> Result<MeshFormat, Failure> {
    let chosen = match format {
        Some(name) => name.parse::<MeshFormat>().map_err(|e| e.to_string()),
        None => MeshFormat::from_path(output).map_err(|e| e.to_string()),
    };
    chosen.map_err(|e| {
        Failure::BadInput(format!(
            "error: {e}\n  help: name the output .glb, .obj, .stl or .ply, or pass --format"
        ))
    })
}

/// Runs the reconstruction with a progress bar on a terminal.
pub fn reconstruct(
    input: &Input,
    options: &Options,
    quiet: bool,
) -> Result<Reconstruction, Failure> {
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} layers ({eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_message("reconstructing");
        bar
    });
    let progress = |p: strata::Progress| {
        if let Some(bar) = &bar {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
        }
    };
    let result = strata::reconstruct_with_progress(&input.stack, options, &progress);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    result.map_err(|error| reconstruct_failure(&error))
}

/// Bad input (exit status 1) or a bug (exit status 2), by what the facade says.
pub fn reconstruct_failure(error: &strata::ReconstructError) -> Failure {
    if error.is_input_error() {
        Failure::BadInput(format!("error: {error}"))
    } else {
        Failure::Internal(error.to_string())
    }
}

/// What `build` and `demo` write.
pub struct Outputs<'a> {
    /// The mesh file.
    pub mesh: &'a Path,
    /// Its format.
    pub format: MeshFormat,
    /// The JSON report, when asked for.
    pub report: Option<&'a Path>,
    /// The picture, when asked for.
    pub picture: Option<PathBuf>,
}

/// Writes the mesh, the report and the picture, each atomically; nothing at all when some
/// object's mesh is not a valid solid (see [`require_valid_solids`]).
pub fn write_outputs(
    result: &Reconstruction,
    input_name: &str,
    units: Option<&str>,
    outputs: &Outputs,
) -> Result<(), Failure> {
    require_valid_solids(result)?;
    let meshes: Vec<NamedMesh> = result
        .objects
        .iter()
        .map(|o| NamedMesh {
            name: o.name.clone(),
            mesh: o.mesh.clone(),
        })
        .collect();
    strata::io::write_meshes(
        outputs.mesh,
        &meshes,
        outputs.format,
        &WriteOptions::default(),
    )
    .map_err(|e| Failure::Write(e.to_string()))?;
    if let Some(path) = outputs.report {
        let json = RunReport::new(input_name, units, result).to_json();
        strata::io::write_atomically(path, true, |w| w.write_all(json.as_bytes()))
            .map_err(|e| Failure::Write(e.to_string()))?;
    }
    if let Some(path) = &outputs.picture {
        let svg =
            strata_cli::render::render_svg(&meshes, &strata_cli::render::RenderOptions::default());
        strata::io::write_atomically(path, true, |w| w.write_all(svg.as_bytes()))
            .map_err(|e| Failure::Write(e.to_string()))?;
    }
    Ok(())
}

/// Every mesh the library returns is a valid solid (closed, manifold, consistently oriented,
/// no zero-area triangle, positive volume) and the library checks it; a mesh that is not is a
/// bug, so it is an internal error (exit status 2) that names each failing object and what
/// failed, and nothing is written.
pub fn require_valid_solids(result: &Reconstruction) -> Result<(), Failure> {
    let failures: Vec<String> = result
        .objects
        .iter()
        .filter_map(|o| {
            let problems = solid_problems(&o.report.mesh);
            (!problems.is_empty()).then(|| format!("object {:?}: {}", o.name, problems.join(", ")))
        })
        .collect();
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::Internal(format!(
            "the mesh failed its checks, so nothing was written:\n  {}",
            failures.join("\n  ")
        )))
    }
}

/// What makes `mesh` not a valid solid, in words; empty when it is one.
fn solid_problems(mesh: &MeshReport) -> Vec<String> {
    let mut problems = Vec::new();
    if !mesh.watertight {
        problems.push(
            "not watertight (an edge without exactly two consistently oriented triangles)"
                .to_owned(),
        );
    }
    if !mesh.edge_manifold {
        problems.push("an edge with three or more triangles".to_owned());
    }
    if mesh.non_manifold_vertices > 0 {
        problems.push(format!(
            "{} non-manifold vertices",
            mesh.non_manifold_vertices
        ));
    }
    if mesh.degenerate_triangles > 0 {
        problems.push(format!("{} zero-area triangles", mesh.degenerate_triangles));
    }
    // NaN counts as a failure too.
    if mesh.volume.is_nan() || mesh.volume <= 0.0 {
        problems.push(format!("volume {} (not positive)", mesh.volume));
    }
    problems
}

/// One line per object for people. Called after [`write_outputs`], which refuses any mesh that
/// is not a valid solid, so every object printed is watertight.
pub fn print_summary(
    out: &mut impl Write,
    result: &Reconstruction,
    units: Option<&str>,
) -> std::io::Result<()> {
    let unit = units.map(|u| format!(" {u}³")).unwrap_or_default();
    for object in &result.objects {
        writeln!(out, "{}", object_line(object, &unit))?;
    }
    Ok(())
}

fn object_line(object: &ObjectReconstruction, unit: &str) -> String {
    let r = &object.report;
    let bound = match r.alpha_over_8 {
        // α is set by the input (two nearly touching contours make a thin CDT triangle), so it
        // can be tiny; keep its digits visible.
        Some(b) if b < 0.01 => format!(" (α/8 = {b:.1e}°)"),
        Some(b) => format!(" (α/8 = {b:.2}°)"),
        None => String::new(),
    };
    format!(
        "  {}: {} triangles, watertight, volume {:.6}{unit}, min dihedral {:.2}°{bound}, {:.2} s",
        object.name,
        r.mesh.triangles,
        r.mesh.volume,
        r.mesh.min_dihedral,
        r.times.total()
    )
}

/// Runs `strata build`.
pub fn run(args: &BuildArgs, out: &mut impl Write) -> Result<(), Failure> {
    let started = Instant::now();
    let format = mesh_format(&args.output, args.format.as_deref())?;
    let input = read_input(&args.input, &args.rois)?;
    let result = reconstruct(&input, &options(args), args.quiet)?;
    let picture = args.picture.then(|| args.output.with_extension("svg"));
    write_outputs(
        &result,
        &args.input.display().to_string(),
        input.stack.units.as_deref(),
        &Outputs {
            mesh: &args.output,
            format,
            report: args.report.as_deref(),
            picture: picture.clone(),
        },
    )?;
    if !args.quiet {
        let repaired = input.notes.len()
            + result
                .objects
                .iter()
                .map(|o| o.report.repairs.len())
                .sum::<usize>();
        writeln!(
            out,
            "{}: {}, {} object(s)",
            args.input.display(),
            crate::check::format_name(input.format),
            result.objects.len()
        )?;
        if repaired > 0 {
            writeln!(
                out,
                "  note: {repaired} contour repair(s) (the report lists them; so does `strata check`)"
            )?;
        }
        print_summary(out, &result, input.stack.units.as_deref())?;
        writeln!(
            out,
            "wrote {}{}{} in {:.2} s",
            args.output.display(),
            args.report
                .as_ref()
                .map(|p| format!(", {}", p.display()))
                .unwrap_or_default(),
            picture
                .as_ref()
                .map(|p| format!(", {}", p.display()))
                .unwrap_or_default(),
            started.elapsed().as_secs_f64()
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Command {
        #[command(flatten)]
        args: BuildArgs,
    }

    fn parse(args: &[&str]) -> BuildArgs {
        let mut all = vec!["strata", "in.json", "-o", "out.glb"];
        all.extend_from_slice(args);
        Command::try_parse_from(all).expect("valid arguments").args
    }

    #[test]
    fn the_optimiser_options_follow_the_flags() {
        assert!(options(&parse(&[])).optimise.is_none());
        let defaults = options(&parse(&["--optimise"]))
            .optimise
            .expect("asked for");
        assert_eq!(defaults.max_passes, 2);
        assert!(defaults.lock_contours);
        assert_eq!(
            defaults.target_angle,
            strata::dihedral::OptimiseOptions::default().target_angle
        );
        let set = options(&parse(&[
            "--optimise=3",
            "--optimise-target",
            "150",
            "--optimise-unlocked",
        ]))
        .optimise
        .expect("asked for");
        assert_eq!(set.max_passes, 3);
        assert_eq!(set.target_angle, 150f64.to_radians());
        assert!(!set.lock_contours);
    }

    #[test]
    fn caps_green_height_and_threads_follow_the_flags() {
        let o = options(&parse(&[
            "--caps",
            "tent",
            "--green-height",
            "distance",
            "--threads",
            "3",
        ]));
        assert_eq!(o.caps, Caps::Tent);
        assert_eq!(o.green_height, GreenHeight::Distance);
        assert_eq!(o.threads, Some(3));
    }

    fn cube() -> Reconstruction {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube.json");
        let read = strata::io::read_contours_json(&path).expect("the cube fixture reads");
        strata::reconstruct(&read.stack, &Options::default()).expect("the cube reconstructs")
    }

    #[test]
    fn a_mesh_that_fails_its_checks_is_an_internal_error_naming_the_object() {
        let mut result = cube();
        assert!(require_valid_solids(&result).is_ok());
        let mesh = &mut result.objects[0].report.mesh;
        mesh.watertight = false;
        mesh.degenerate_triangles = 2;
        mesh.volume = f64::NAN;
        let Err(Failure::Internal(message)) = require_valid_solids(&result) else {
            panic!("a broken mesh must be refused as an internal error");
        };
        let name = &result.objects[0].name;
        assert!(message.contains(&format!("object {name:?}")), "{message}");
        assert!(message.contains("not watertight"), "{message}");
        assert!(message.contains("2 zero-area triangles"), "{message}");
        assert!(message.contains("volume NaN"), "{message}");
        assert!(message.contains("nothing was written"), "{message}");
    }

    #[test]
    fn nothing_is_written_for_a_mesh_that_fails_its_checks() {
        let mut result = cube();
        result.objects[0].report.mesh.non_manifold_vertices = 1;
        let dir = std::env::temp_dir().join(format!("strata-invalid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a temporary directory");
        let (mesh, report) = (dir.join("out.glb"), dir.join("report.json"));
        let outputs = Outputs {
            mesh: &mesh,
            format: MeshFormat::Glb,
            report: Some(&report),
            picture: None,
        };
        assert!(matches!(
            write_outputs(&result, "cube.json", None, &outputs),
            Err(Failure::Internal(_))
        ));
        assert!(!mesh.exists() && !report.exists());
        std::fs::remove_dir_all(&dir).expect("cleaned up");
    }
}
