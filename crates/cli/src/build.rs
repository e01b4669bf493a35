//! `strata build IN -o OUT`: reconstruct every object and write one mesh file.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use strata::core::{MapInfo, NamedMesh, TerrainBlock};
use strata::io::{MeshFormat, ObjectSelection, WriteOptions};
use strata::lift::GreenHeight;
use strata::{
    Caps, MeshReport, ObjectReconstruction, Options, ReadOptions, Reconstruction, RunReport,
    SurfaceCheck, TerrainOptions,
};

use crate::Failure;
use crate::input::{Input, read_input_with};

/// Arguments of `strata build`.
#[derive(clap::Args, Debug, Clone)]
#[command(
    after_help = "Examples:\n  strata build fixtures/y-branch.json -o y-branch.glb --report y-branch-report.json\n  strata build plan.dcm --roi Liver --roi Heart -o organs.obj --optimise=3\n  strata build fixtures/terrain/hills-utm33n.geojson -o hills.glb\n  strata build contours.geojson --z-property HOEHE --surface -o terrain.ply\n\nExit status: 0 ok, 1 bad input or unwritable output (nothing is written), 2 internal error\n(a bug, including a mesh that fails its watertight, manifold or volume checks; nothing is\nwritten then either)."
)]
pub struct BuildArgs {
    /// The contour file: strata-contours/1 JSON, DICOM RTSTRUCT or GeoJSON, recognised by
    /// content.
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
    #[arg(long, value_enum, default_value_t = GreenArg::Blend)]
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
    /// Overlay every layer as it is: do not shift contours that move between slices into
    /// alignment, and do not connect contours that do not overlap.
    #[arg(long)]
    pub no_align: bool,
    /// Connect two contours of neighbouring slices even when they do not overlap (as imodmesh
    /// lets you): SLICE:CONTOUR-SLICE:CONTOUR, the upper slice right above the lower one,
    /// counting from 0 in the file's order; OBJECT/ in front to name the object. Repeatable.
    #[arg(long = "connect", value_name = "S:C-S:C", value_parser = parse_connect)]
    pub connect: Vec<strata::core::Connection>,
    /// Never connect these two contours by alignment's matching (same form as --connect).
    /// Contours that overlap are joined by the overlay whatever this says; the report counts
    /// them. Repeatable.
    #[arg(long = "separate", value_name = "S:C-S:C", value_parser = parse_separate)]
    pub separate: Vec<strata::core::Connection>,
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
    /// GeoJSON: the feature property holding the elevation (default: the first of ELEV,
    /// ELEVATION, ELE, CONTOUR, HEIGHT, LEVEL, Z, ALT, ALTITUDE, VALUE present, in any case;
    /// else the third coordinates).
    #[arg(long, value_name = "NAME")]
    pub z_property: Option<String>,
    /// GeoJSON contour lines: the map's extent, in the file's coordinates (degrees for
    /// lon/lat); lines are cut at it (default: the file's bbox, else the lines' bounding box).
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = parse_extent, allow_hyphen_values = true)]
    pub extent: Option<[f64; 4]>,
    /// GeoJSON contour lines: the height of the block's flat base (default: one contour
    /// interval below the lowest level).
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    pub base: Option<f64>,
    /// GeoJSON contour lines: write only the terrain surface (an open TIN whose one boundary
    /// loop lies on the extent) instead of the closed block.
    #[arg(long)]
    pub surface: bool,
}

/// `--extent`: four finite numbers, `xmin < xmax`, `ymin < ymax`.
fn parse_extent(text: &str) -> Result<[f64; 4], String> {
    let numbers: Vec<f64> = text
        .split(',')
        .map(|part| {
            part.trim()
                .parse::<f64>()
                .map_err(|_| format!("{:?} is not a number", part.trim()))
        })
        .collect::<Result<_, _>>()?;
    let [xmin, ymin, xmax, ymax] = numbers[..] else {
        return Err(format!(
            "give four numbers XMIN,YMIN,XMAX,YMAX, not {}",
            numbers.len()
        ));
    };
    if !numbers.iter().all(|v| v.is_finite()) || xmin >= xmax || ymin >= ymax {
        return Err("the extent needs XMIN < XMAX and YMIN < YMAX".to_owned());
    }
    Ok([xmin, ymin, xmax, ymax])
}

/// What `strata::read_input` is told.
pub fn read_options(args: &BuildArgs) -> ReadOptions {
    ReadOptions {
        objects: ObjectSelection::from_names(&args.rois),
        terrain: TerrainOptions {
            z_property: args.z_property.clone(),
            extent: args.extent,
            base: args.base,
            ..TerrainOptions::default()
        },
    }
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
    /// Where the outline interpolated between the slices passes (the cubic through four
    /// slices where there are four; follows the shape between slices; no Theorem 3 bound).
    Blend,
    /// Half-way between the slices (the paper; Theorem 3 assumes it).
    Mid,
    /// By distance to the lower and upper contour (smoother; no Theorem 3 bound).
    Distance,
}

/// `--connect`: [OBJECT/]SLICE:CONTOUR-SLICE:CONTOUR.
fn parse_connect(text: &str) -> Result<strata::core::Connection, String> {
    parse_connection(text, true)
}

/// `--separate`: [OBJECT/]SLICE:CONTOUR-SLICE:CONTOUR.
fn parse_separate(text: &str) -> Result<strata::core::Connection, String> {
    parse_connection(text, false)
}

fn parse_connection(text: &str, connect: bool) -> Result<strata::core::Connection, String> {
    let (object, pair) = match text.rsplit_once('/') {
        Some((object, pair)) => (Some(object.to_owned()), pair),
        None => (None, text),
    };
    let contour = |part: &str| -> Result<[usize; 2], String> {
        let (slice, contour) = part
            .split_once(':')
            .ok_or_else(|| format!("{part:?} is not SLICE:CONTOUR"))?;
        let number = |t: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("{t:?} is not a slice or contour number"))
        };
        Ok([number(slice)?, number(contour)?])
    };
    let (lower, upper) = pair
        .split_once('-')
        .ok_or_else(|| format!("{pair:?} is not SLICE:CONTOUR-SLICE:CONTOUR"))?;
    Ok(strata::core::Connection {
        object,
        lower: contour(lower)?,
        upper: contour(upper)?,
        connect,
    })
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
            GreenArg::Blend => GreenHeight::Blend,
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
        align: strata::overlay::AlignOptions {
            enabled: !args.no_align,
            ..Default::default()
        },
        connections: args.connect.iter().chain(&args.separate).cloned().collect(),
        ..Options::default()
    }
}

/// `options` with the input file's own connections first (the command line's after them).
fn with_file_connections(mut options: Options, input: &Input) -> Options {
    let mut connections = input.connections.clone();
    connections.append(&mut options.connections);
    options.connections = connections;
    options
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
    let input = read_input_with(&args.input, &read_options(args))?;
    let block = input.map.as_ref().and_then(|m| m.terrain);
    if args.surface {
        if block.is_none() {
            return Err(Failure::BadInput(format!(
                "error: {}: --surface needs GeoJSON contour lines, and this file holds a contour stack\n  help: leave --surface out",
                args.input.display()
            )));
        }
        if args.caps != CapsArg::Flat {
            return Err(Failure::BadInput(
                "error: --surface needs flat caps (the block's base is cut away by its flatness)\n  help: leave --caps out".to_owned(),
            ));
        }
    }
    let result = reconstruct(
        &input,
        &with_file_connections(options(args), &input).for_map(input.map.as_ref()),
        args.quiet,
    )?;
    let picture = args.picture.then(|| args.output.with_extension("svg"));
    let outputs = Outputs {
        mesh: &args.output,
        format,
        report: args.report.as_deref(),
        picture: picture.clone(),
    };
    let input_name = args.input.display().to_string();
    let units = input.stack.units.as_deref();
    let surface = match (&input.map, block) {
        (Some(map), Some(block)) => Some(write_terrain_outputs(
            &result,
            &input_name,
            units,
            map,
            args.surface.then_some(block),
            &outputs,
        )?),
        (Some(map), None) => {
            write_map_outputs(&result, &input_name, units, map, &outputs)?;
            None
        }
        _ => {
            write_outputs(&result, &input_name, units, &outputs)?;
            None
        }
    };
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
        if let Some(map) = &input.map {
            print_map(out, map, &input, block)?;
        }
        if repaired > 0 {
            writeln!(
                out,
                "  note: {repaired} contour repair(s) (the report lists them; so does `strata check`)"
            )?;
        }
        for object in result.objects.iter().filter(|o| o.report.alignment_dropped) {
            writeln!(
                out,
                "  note: {} was overlaid without alignment (its aligned layers kept adding split points to each other)",
                object.name
            )?;
        }
        for object in result.objects.iter().filter(|o| o.report.coarser_grids > 0) {
            writeln!(
                out,
                "  note: {} was built on a grid {}x as coarse (snap rounding made a contour touch itself on the finer one)",
                object.name,
                1u32 << object.report.coarser_grids
            )?;
        }
        match surface.flatten() {
            Some(check) => print_surface(out, &check, units)?,
            None => print_summary(out, &result, units)?,
        }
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

/// The frame (and terrain block) lines of the summary.
fn print_map(
    out: &mut impl Write,
    map: &MapInfo,
    input: &Input,
    block: Option<TerrainBlock>,
) -> std::io::Result<()> {
    writeln!(out, "  frame: {}", map.frame)?;
    if let Some(block) = block {
        let levels = input
            .stack
            .objects
            .get(block.object)
            .map(|o| o.slices.iter().skip(1).map(|s| s.z).collect::<Vec<f64>>())
            .unwrap_or_default();
        let (lowest, highest) = (
            levels.first().copied().unwrap_or_default(),
            levels.last().copied().unwrap_or_default(),
        );
        let e = block.extent;
        writeln!(
            out,
            "  terrain: {} levels from {lowest} to {highest}, base {}, extent x {} to {}, y {} to {}",
            levels.len(),
            block.base,
            e.min.x,
            e.max.x,
            e.min.y,
            e.max.y
        )?;
    }
    Ok(())
}

/// The summary line of a terrain surface.
fn print_surface(
    out: &mut impl Write,
    check: &SurfaceCheck,
    units: Option<&str>,
) -> std::io::Result<()> {
    let unit = |power: &str| units.map(|u| format!(" {u}{power}")).unwrap_or_default();
    writeln!(
        out,
        "  surface: {} triangles, open, {} boundary loop on the extent, area {:.6}{}, volume above the base {:.6}{}",
        check.triangles,
        check.boundary_loops,
        check.area,
        unit("²"),
        check.volume_above_base,
        unit("³")
    )
}

/// [`write_outputs`] for a contour stack read from map data (GeoJSON regions): the report
/// also names the frame.
fn write_map_outputs(
    result: &Reconstruction,
    input_name: &str,
    units: Option<&str>,
    map: &MapInfo,
    outputs: &Outputs,
) -> Result<(), Failure> {
    require_valid_solids(result)?;
    let json = strata::map_report_json(&RunReport::new(input_name, units, result), map, None);
    write_files(&named_meshes(result, |o| o.mesh.clone()), &json, outputs)
}

/// Writes a terrain block, or with `surface` only its terrain surface (checked as an open
/// disc on the extent instead of as a solid), with the report naming frame, extent and base.
/// Returns the surface's checks when it wrote the surface.
fn write_terrain_outputs(
    result: &Reconstruction,
    input_name: &str,
    units: Option<&str>,
    map: &MapInfo,
    surface: Option<TerrainBlock>,
    outputs: &Outputs,
) -> Result<Option<SurfaceCheck>, Failure> {
    // The block is checked as a solid either way: the surface is cut from it.
    require_valid_solids(result)?;
    let report = RunReport::new(input_name, units, result);
    let Some(block) = surface else {
        let json = strata::map_report_json(&report, map, None);
        write_files(&named_meshes(result, |o| o.mesh.clone()), &json, outputs)?;
        return Ok(None);
    };
    let object = result.objects.get(block.object).ok_or_else(|| {
        Failure::Internal("the terrain object is missing from the reconstruction".to_owned())
    })?;
    let mesh = strata::terrain_surface(&object.mesh, &block);
    let check = strata::check_surface(&mesh, &block.extent, block.base);
    let problems = check.problems();
    if !problems.is_empty() {
        return Err(Failure::Internal(format!(
            "the terrain surface failed its checks, so nothing was written:\n  object {:?}: {}",
            object.name,
            problems.join(", ")
        )));
    }
    let json = strata::map_report_json(&report, map, Some(&check));
    let meshes = vec![NamedMesh {
        name: object.name.clone(),
        mesh,
    }];
    write_files(&meshes, &json, outputs)?;
    Ok(Some(check))
}

fn named_meshes(
    result: &Reconstruction,
    mesh: impl Fn(&ObjectReconstruction) -> strata::core::TriMesh,
) -> Vec<NamedMesh> {
    result
        .objects
        .iter()
        .map(|o| NamedMesh {
            name: o.name.clone(),
            mesh: mesh(o),
        })
        .collect()
}

/// Writes the meshes, the report text and the picture, each atomically.
fn write_files(meshes: &[NamedMesh], report: &str, outputs: &Outputs) -> Result<(), Failure> {
    strata::io::write_meshes(
        outputs.mesh,
        meshes,
        outputs.format,
        &WriteOptions::default(),
    )
    .map_err(|e| Failure::Write(e.to_string()))?;
    if let Some(path) = outputs.report {
        strata::io::write_atomically(path, true, |w| w.write_all(report.as_bytes()))
            .map_err(|e| Failure::Write(e.to_string()))?;
    }
    if let Some(path) = &outputs.picture {
        let svg =
            strata_cli::render::render_svg(meshes, &strata_cli::render::RenderOptions::default());
        strata::io::write_atomically(path, true, |w| w.write_all(svg.as_bytes()))
            .map_err(|e| Failure::Write(e.to_string()))?;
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
