//! # strata
//!
//! Closed, watertight 3D solids from stacks of parallel planar contours, by the contour
//! interpolation of Bereg, Jiang and Zhu ("Contour Interpolation with Bounded Dihedral Angles").
//!
//! ```no_run
//! use strata::{reconstruct, Options};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let read = strata::io::read_contours_json(std::path::Path::new("fixtures/y-branch.json"))?;
//! let result = reconstruct(&read.stack, &Options::default())?;
//! for object in &result.objects {
//!     println!("{}: {} triangles, volume {:.3}", object.name,
//!              object.mesh.triangle_count(), object.report.mesh.volume);
//! }
//! # Ok(()) }
//! ```
//!
//! This is the facade: it re-exports each stage crate as a module and wires them together.
//! **Owns:** the order of the stages, the fixpoint that makes neighbouring layers split shared
//! contour edges alike, caps, the rebuilds that let go of held vertices whose hold broke a
//! layer (`holds`) or move to a coarser grid, the parallelism over objects and layers (rayon),
//! and the quality report. **Owns no geometry of its own:** every geometric decision is made in a stage crate.
#![cfg_attr(not(test), warn(clippy::unwrap_used))]

mod frame;
mod holds;
mod input;
mod object;
mod report;
pub mod terrain;

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use thiserror::Error;

pub use input::{ReadOptions, read_input};
pub use report::{
    AlignmentReport, CoordinatesReport, DihedralSummary, HoldsReport, LayerReport, MeshReport,
    ObjectReport, OptimiserSummary, RepairReport, RunReport, StageTimes,
};
pub use strata_core as core;
pub use strata_dihedral as dihedral;
pub use strata_io as io;
pub use strata_lift as lift;
pub use strata_overlay as overlay;
pub use strata_stcc as stcc;
pub use terrain::{SurfaceCheck, TerrainOptions, check_surface, map_report_json, terrain_surface};

use strata_core::{
    ContourError, ContourStack, NormalisedSlice, SplitPoint, TriMesh, ValidationLimits,
};
use strata_lift::GreenHeight;

/// How the first and last slice of an object (and of every branch that starts or ends) are closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Caps {
    /// A flat cap: the triangulated slice region at the slice's height.
    #[default]
    Flat,
    /// A tent: interpolate to an empty slice half a slice spacing beyond the last slice.
    Tent,
}

/// Everything `reconstruct` can be told.
#[derive(Debug, Clone)]
pub struct Options {
    /// How the ends are closed.
    pub caps: Caps,
    /// How green Steiner points get their height.
    pub green_height: GreenHeight,
    /// Thin lenses between nearly coinciding contours (every rung at most this many slice
    /// spacings long) are lifted as leaning walls instead of STCC roofs; 0 turns it off
    /// (`strata_lift::LiftOptions::lens_width`).
    pub lens_width: f64,
    /// Run the dihedral optimiser (paper §3) with these options after stacking.
    pub optimise: Option<strata_dihedral::OptimiseOptions>,
    /// Worker threads; `None` uses rayon's global pool (one thread per core).
    pub threads: Option<usize>,
    /// Input limits applied before anything else.
    pub limits: ValidationLimits,
    /// Overlay options (grid policy).
    pub overlay: strata_overlay::OverlayOptions,
    /// Alignment of contours that shift between slices (oblique structures): which contours
    /// belong together and when a layer is overlaid in a frame that makes them overlap.
    pub align: strata_overlay::AlignOptions,
    /// Connections between contours of neighbouring slices to force or forbid (from the input
    /// file's `"connections"` and the caller); see [`strata_core::Connection`].
    pub connections: Vec<strata_core::Connection>,
    /// STCC options.
    pub stcc: strata_stcc::StccOptions,
    /// How flat caps are refined (Steiner points inside them, for well-shaped triangles).
    pub cap_refinement: strata_stcc::CapRefinement,
    /// How many times the layers may be re-overlaid so that neighbouring layers split shared
    /// contour edges at the same points. Two rounds suffice unless snapped junctions create new
    /// crossings (inputs with features below the grid resolution); then a split can travel up
    /// and down the stack for a while (a torture stack of four slices took 10 rounds).
    pub max_split_rounds: usize,
    /// Keep the normalised slices and final split points in the result (for invariant checks).
    pub keep_diagnostics: bool,
}

impl Options {
    /// These options as they suit an input whose map information (`ContoursInput::map`, from
    /// [`read_input`]) is `map`: map data (a terrain block
    /// or regions from GeoJSON) is a height field, so its levels are never shifted into
    /// alignment, and nearly coinciding contour lines (a cliff) keep STCC roofs rather than
    /// leaning walls, so that the terrain surface stays a graph over the map and its sides stay
    /// the block's walls.
    pub fn for_map(&self, map: Option<&strata_core::MapInfo>) -> Options {
        let mut options = self.clone();
        if map.is_some() {
            options.align.enabled = false;
            options.lens_width = 0.0;
        }
        options
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            caps: Caps::default(),
            green_height: GreenHeight::default(),
            lens_width: strata_lift::LiftOptions::default().lens_width,
            optimise: None,
            threads: None,
            limits: ValidationLimits::default(),
            overlay: Default::default(),
            align: Default::default(),
            connections: Vec::new(),
            stcc: Default::default(),
            cap_refinement: Default::default(),
            max_split_rounds: 16,
            keep_diagnostics: false,
        }
    }
}

/// Where in an object a stage failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Slice `k` (normalisation, caps).
    Slice(usize),
    /// Layer `k`, between slices `k` and `k + 1`.
    Layer(usize),
    /// The cap below the first slice or above the last one.
    Cap {
        /// True for the top cap.
        top: bool,
    },
    /// The object as a whole.
    Object,
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Place::Slice(k) => write!(f, "slice {k}"),
            Place::Layer(k) => write!(f, "layer {k} (slices {k}–{})", k + 1),
            Place::Cap { top: false } => f.write_str("bottom cap"),
            Place::Cap { top: true } => f.write_str("top cap"),
            Place::Object => f.write_str("the object"),
        }
    }
}

/// Why a stage failed.
#[derive(Debug, Error)]
pub enum StageError {
    /// Normalisation or overlay.
    #[error(transparent)]
    Overlay(#[from] strata_overlay::OverlayError),
    /// Triangulation.
    #[error("region {region}: {source}")]
    Stcc {
        /// `falling N` or `rising N`.
        region: String,
        /// The STCC error.
        source: strata_stcc::StccError,
    },
    /// Lifting and stacking.
    #[error(transparent)]
    Lift(#[from] strata_lift::LiftError),
    /// The dihedral optimiser.
    #[error(transparent)]
    Optimise(#[from] strata_dihedral::OptimiseError),
    /// The split fixpoint did not settle.
    #[error(
        "neighbouring layers kept adding split points after {rounds} rounds; the contours have features finer than the overlay grid"
    )]
    SplitsDidNotSettle {
        /// Rounds run.
        rounds: usize,
    },
    /// Giving the mesh the input's own coordinates would have broken it (an internal error:
    /// the moves are a fraction of a grid step).
    #[error(
        "restoring the input's coordinates would flip {flipped} triangle(s) and make {intersecting} pair(s) of triangles meet (first near {near}); no mesh is made"
    )]
    ExactCoordinates {
        /// Triangles turned over or flattened.
        flipped: usize,
        /// Pairs of triangles that would meet.
        intersecting: usize,
        /// A corner of the first such triangle, in the input's coordinates.
        near: strata_core::DVec3,
    },
    /// A connection names contours the object does not have, or slices that are not neighbours.
    #[error("connection {lower:?} → {upper:?}: {problem}")]
    Connection {
        /// (slice, contour) below.
        lower: [usize; 2],
        /// (slice, contour) above.
        upper: [usize; 2],
        /// What is wrong.
        problem: String,
    },
    /// An object of one slice has no spacing to build tents from.
    #[error(
        "the object has a single slice and no other object gives a slice spacing, so it cannot be given a thickness"
    )]
    NoThickness,
}

/// Why `reconstruct` failed.
#[derive(Debug, Error)]
pub enum ReconstructError {
    /// The input breaks a rule of the contour model.
    #[error(transparent)]
    Input(#[from] ContourError),
    /// A stage failed on one object.
    #[error("object {object:?}, {place}: {source}")]
    Stage {
        /// Object name.
        object: String,
        /// Where.
        place: Place,
        /// Why (boxed: stage errors carry geometry and would make every `Result` large).
        source: Box<StageError>,
    },
    /// `inspect_layer` was asked for a layer the object does not have.
    #[error("object {object:?} has {layers} layer(s) (0 to {}); there is no layer {layer}", layers.saturating_sub(1))]
    NoSuchLayer {
        /// Object name.
        object: String,
        /// The layer asked for.
        layer: usize,
        /// How many layers the object has.
        layers: usize,
    },
    /// The thread pool could not be built.
    #[error("could not start {threads} worker threads: {message}")]
    Threads {
        /// Requested threads.
        threads: usize,
        /// What rayon said.
        message: String,
    },
}

impl ReconstructError {
    /// True when the input is at fault (bad data), false for an internal failure.
    pub fn is_input_error(&self) -> bool {
        match self {
            ReconstructError::Input(_) | ReconstructError::NoSuchLayer { .. } => true,
            ReconstructError::Stage { source, .. } => matches!(
                **source,
                StageError::SplitsDidNotSettle { .. }
                    | StageError::NoThickness
                    | StageError::Connection { .. }
            ),
            ReconstructError::Threads { .. } => false,
        }
    }
}

/// Progress of a reconstruction: layers (including caps) done out of the total.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Layers finished.
    pub done: usize,
    /// Layers in all.
    pub total: usize,
}

/// One reconstructed object.
#[derive(Debug, Clone)]
pub struct ObjectReconstruction {
    /// Object name.
    pub name: String,
    /// The closed mesh.
    pub mesh: TriMesh,
    /// Quality report.
    pub report: ObjectReport,
    /// Normalised slices and their final split points (only with `keep_diagnostics`).
    pub diagnostics: Option<Diagnostics>,
}

/// Intermediate results kept for invariant checks, in the object's frame: the stages ran on
/// the object translated by `−origin`, and everything here but `origin` is in that frame.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    /// The translation from the frame to the input's coordinates (z is never translated).
    pub origin: strata_core::DVec2,
    /// Every mesh vertex's position as the stages made it, in the frame, before the input's
    /// coordinates were restored (same indices as the mesh's).
    pub frame_positions: Vec<strata_core::DVec3>,
    /// The object's overlay grid, in the frame (every 2D point of the mesh's contours lay on
    /// it before the input's coordinates were restored).
    pub grid: strata_core::Grid,
    /// The normalised slices.
    pub slices: Vec<NormalisedSlice>,
    /// For each slice, every point its contour is split at, sorted.
    pub splits: Vec<Vec<SplitPoint>>,
    /// The final overlay of every layer: its parts, each in its own aligned frame (one part,
    /// shift zero, unless the layer was aligned).
    pub layers: Vec<Vec<strata_core::LayerOverlay>>,
}

/// The result of [`reconstruct`].
#[derive(Debug, Clone)]
pub struct Reconstruction {
    /// Objects in input order.
    pub objects: Vec<ObjectReconstruction>,
}

/// Reconstructs every object of `stack`.
pub fn reconstruct(
    stack: &ContourStack,
    options: &Options,
) -> Result<Reconstruction, ReconstructError> {
    reconstruct_with_progress(stack, options, &|_| {})
}

/// [`reconstruct`], calling `progress` after every layer.
pub fn reconstruct_with_progress(
    stack: &ContourStack,
    options: &Options,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Reconstruction, ReconstructError> {
    stack.validate(&options.limits)?;
    match options.threads {
        None => run(stack, options, progress),
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| ReconstructError::Threads {
                threads,
                message: e.to_string(),
            })?
            .install(|| run(stack, options, progress)),
    }
}

fn run(
    stack: &ContourStack,
    options: &Options,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Reconstruction, ReconstructError> {
    let total: usize = stack
        .objects
        .iter()
        .map(|o| o.slices.len().saturating_sub(1) + 2)
        .sum();
    let done = AtomicUsize::new(0);
    let tick = || {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress(Progress { done: d, total });
    };
    let fallback_spacing = stack_median_spacing(stack);
    let objects = stack
        .objects
        .par_iter()
        .map(|object| {
            object::reconstruct_object(object, options, fallback_spacing, &tick)
                .map_err(stage_error(object))
        })
        .collect();
    let objects = object::in_index_order(objects)?;
    Ok(Reconstruction { objects })
}

/// One layer taken apart: its overlay and both triangulations of each region, for drawing.
#[derive(Debug, Clone)]
pub struct LayerInspection {
    /// Height of the lower slice.
    pub z_lower: f64,
    /// Height of the upper slice.
    pub z_upper: f64,
    /// The layer's overlay (regions, walls, junctions, splits).
    pub overlay: strata_core::LayerOverlay,
    /// T1 (the constrained Delaunay triangulation) of each region: falling, then rising.
    pub t1: Vec<strata_core::RegionTriangulation>,
    /// T2 (after the colour repairs) of each region, in the same order.
    pub t2: Vec<strata_core::RegionTriangulation>,
}

/// Takes layer `layer` (between slices `layer` and `layer + 1`) of `object` apart: what
/// `strata inspect` draws.
pub fn inspect_layer(
    object: &strata_core::ContourObject,
    layer: usize,
    options: &Options,
) -> Result<LayerInspection, ReconstructError> {
    validate_object(object, options)?;
    if layer + 1 >= object.slices.len() {
        return Err(ReconstructError::NoSuchLayer {
            object: object.name.clone(),
            layer,
            layers: object.slices.len().saturating_sub(1),
        });
    }
    object::inspect_layer(object, layer, options).map_err(stage_error(object))
}

/// The final overlay of every layer of `object` (layer `k` lies between slices `k` and
/// `k + 1`): the falling and rising regions STCC triangulates, with their walls, junctions and
/// splits. What the benchmarks feed to a bare CDT to measure the pipeline against its floor.
pub fn layer_overlays(
    object: &strata_core::ContourObject,
    options: &Options,
) -> Result<Vec<Vec<strata_core::LayerOverlay>>, ReconstructError> {
    validate_object(object, options)?;
    object::layer_overlays(object, options).map_err(stage_error(object))
}

/// What normalisation repairs in each object of `stack` (object name, repairs), without
/// reconstructing anything: what `strata check` lists.
pub fn normalisation_repairs(
    stack: &ContourStack,
    options: &Options,
) -> Result<Vec<(String, Vec<RepairReport>)>, ReconstructError> {
    stack.validate(&options.limits)?;
    stack
        .objects
        .iter()
        .map(|object| {
            object::normalisation_repairs(object, options)
                .map(|repairs| (object.name.clone(), repairs))
                .map_err(stage_error(object))
        })
        .collect()
}

/// Checks one object against the contour model, as a stack of its own.
fn validate_object(
    object: &strata_core::ContourObject,
    options: &Options,
) -> Result<(), ReconstructError> {
    let single = ContourStack {
        units: None,
        objects: vec![object.clone()],
    };
    single.validate(&options.limits)?;
    Ok(())
}

/// Turns a stage's `(place, error)` into the error of `object`.
fn stage_error(
    object: &strata_core::ContourObject,
) -> impl Fn((Place, StageError)) -> ReconstructError + '_ {
    |(place, source)| ReconstructError::Stage {
        object: object.name.clone(),
        place,
        source: Box::new(source),
    }
}

/// Median spacing between consecutive slices over the whole stack.
fn stack_median_spacing(stack: &ContourStack) -> Option<f64> {
    let mut gaps: Vec<f64> = stack
        .objects
        .iter()
        .flat_map(|o| o.slices.windows(2).map(|w| w[1].z - w[0].z))
        .collect();
    if gaps.is_empty() {
        return None;
    }
    gaps.sort_by(f64::total_cmp);
    Some(gaps[gaps.len() / 2])
}
