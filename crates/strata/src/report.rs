//! The quality report: per object and per layer, everything the brief asks to be measured.
//! Angles are in degrees, times in seconds, lengths in the input's units.

use serde::Serialize;
use strata_core::checks::MeshCheck;
use strata_core::{NormalisedSlice, Repair, RepairKind};
use strata_lift::LayerPatch;

/// Wall-clock time of every stage for one object (stages run one after another; each is
/// internally parallel).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StageTimes {
    /// Normalising slices.
    pub normalise: f64,
    /// Overlaying layers, all split rounds.
    pub overlay: f64,
    /// STCC triangulation of all regions.
    pub stcc: f64,
    /// Lifting layers and building caps.
    pub lift: f64,
    /// Welding patches into one mesh.
    pub assemble: f64,
    /// The dihedral optimiser (0 when off).
    pub optimise: f64,
    /// Mesh checks.
    pub check: f64,
}

impl StageTimes {
    /// Sum of all stages.
    pub fn total(&self) -> f64 {
        self.normalise
            + self.overlay
            + self.stcc
            + self.lift
            + self.assemble
            + self.optimise
            + self.check
    }
}

/// Quality of one layer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayerReport {
    /// Layer index (between slices `index` and `index + 1`).
    pub index: usize,
    /// Lower slice height.
    pub z_lower: f64,
    /// Upper slice height.
    pub z_upper: f64,
    /// Falling regions (lower only).
    pub falling_regions: usize,
    /// Rising regions (upper only).
    pub rising_regions: usize,
    /// Wall pieces.
    pub wall_pieces: usize,
    /// Junctions.
    pub junctions: usize,
    /// α: the smallest angle of T1 over all regions (degrees; `None` without regions).
    pub alpha: Option<f64>,
    /// Smallest angle of T2 over all regions.
    pub min_angle_t2: Option<f64>,
    /// α / 8, the bound of Theorem 3.
    pub alpha_over_8: Option<f64>,
    /// Smallest dihedral angle between two roof triangles of one region.
    pub roof_min_dihedral: Option<f64>,
    /// Mean of those dihedral angles.
    pub roof_mean_dihedral: Option<f64>,
    /// Number of roof-internal edges.
    pub roof_internal_edges: usize,
    /// Green Steiner points added.
    pub steiner_points: usize,
    /// Vertical triangles joining junction copies.
    pub junction_triangles: usize,
    /// Wall triangles.
    pub wall_triangles: usize,
    /// Area of `P_lower \ P_upper`.
    pub falling_area: f64,
    /// Area of `P_upper \ P_lower`.
    pub rising_area: f64,
    /// Volume of the layer's solid.
    pub volume: f64,
    /// area(P_lower ∩ P_upper) · Δz, the least volume the layer may have.
    pub volume_min: f64,
    /// area(P_lower ∪ P_upper) · Δz, the most.
    ///
    /// For an aligned layer the regions, areas and both volume bounds are those of the aligned
    /// frame (the upper contours moved by their part's shift): the shear back preserves volume.
    pub volume_max: f64,
    /// How the layer was aligned, when it was (or when contours were matched by proximity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alignment: Option<AlignmentReport>,
}

/// How one layer was aligned (see `strata_overlay::plan_alignment`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlignmentReport {
    /// Parts the layer was overlaid in (groups of contours that share one translation).
    pub parts: usize,
    /// The translation of the upper slice of every shifted part (x, y), in file units.
    pub shifts: Vec<[f64; 2]>,
    /// Pairs of contours that do not overlap but were connected because they are each other's
    /// unambiguous nearest match.
    pub matched_by_proximity: usize,
    /// Times two parts that could have met between the slices were merged into one with a
    /// common translation.
    pub merged: usize,
    /// Groups left unshifted because moving them would leave the overlay grid's range.
    pub kept_in_place: usize,
    /// Connections the input or the caller forced.
    pub forced: usize,
    /// Forbidden connections between contours that overlap, which the overlay joins anyway.
    pub forbidden_but_overlapping: usize,
}

/// Verdicts and measures of the final mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshReport {
    /// Vertices.
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// Every edge has two triangles, consistently oriented.
    pub watertight: bool,
    /// No edge with three or more triangles.
    pub edge_manifold: bool,
    /// Vertices where the surface pinches (only where the input touches itself).
    pub non_manifold_vertices: usize,
    /// Zero-area triangles.
    pub degenerate_triangles: usize,
    /// Connected components.
    pub components: usize,
    /// Genus (when watertight).
    pub genus: Option<i64>,
    /// Enclosed volume.
    pub volume: f64,
    /// Surface area.
    pub area: f64,
    /// Smallest dihedral angle over all edges: roofs, seams, walls, junction triangles, caps.
    pub min_dihedral: f64,
    /// Smallest dihedral angle over the edges the input does not force sharp (not the rim of a
    /// flat cap, not at a contour corner sharper than 30°).
    pub min_dihedral_unforced: f64,
    /// Edges, not forced sharp by the input, whose dihedral angle is below 30°.
    pub folds_below_30: usize,
    /// Edges left out of those two figures as forced by the input.
    pub forced_edges: usize,
    /// Smallest angle of any triangle, in space.
    pub min_triangle_angle: f64,
    /// Triangles with an angle below 5°.
    pub triangles_below_5: usize,
    /// Triangles with an angle below 1°.
    pub triangles_below_1: usize,
}

/// The input's own coordinates in the mesh: what restoring them moved, and the check that the
/// moves broke nothing (see docs/QUALITY.md, "Exact input coordinates").
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CoordinatesReport {
    /// The object's frame: the stages ran on the object translated by minus this (x, y), in
    /// file units; `[0, 0]` for an object around the origin.
    pub frame_origin: [f64; 2],
    /// Mesh vertices given an input vertex's own coordinates, bit for bit.
    pub input_vertices: usize,
    /// Vertices whose output position is not the exact translation of the position the stages
    /// gave them: input vertices off their grid point, and Steiner points rounded to `f64`.
    pub moved_vertices: usize,
    /// The largest of those moves (at most half a grid step's diagonal for an input vertex, an
    /// `f64` rounding for the others).
    pub largest_move: f64,
    /// Mesh vertices of input vertices left at their grid point (translated back exactly)
    /// because giving them the input's coordinates would have turned a triangle over or made
    /// two meet: where the surface folds more tightly than a grid step (Steiner points a
    /// fraction of a step from a contour vertex). Every other input vertex has the input's
    /// coordinates bit for bit.
    pub kept_on_grid: usize,
    /// Triangles with a moved corner, each checked exactly for a flip and against every
    /// triangle near it.
    pub triangles_checked: usize,
    /// `"clean"`: no triangle flipped and none started to meet another. Anything else is an
    /// internal error, and no mesh is written.
    pub verdict: &'static str,
}

/// Upper vertices that aligned layers hold on a lower vertex in their aligned frame (see
/// `AlignOptions::snap_fraction`), and those let go of because the hold turned a triangle over
/// or made two meet (docs/QUALITY.md, "Held vertices").
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct HoldsReport {
    /// Upper vertices held away from where their layer's shift puts them, in the final mesh.
    pub held: usize,
    /// Upper vertices let go of (left where the shift puts them) because their hold broke the
    /// surface.
    pub released: usize,
    /// Layers where every hold was let go of: rounds of letting go of the broken ones kept
    /// finding more (four rounds), or the layer's overlay failed with holds.
    pub layers_unheld: usize,
    /// How many times the object was built again with holds let go of; 0 almost always.
    pub rebuilds: u32,
}

/// One repair normalisation made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RepairReport {
    /// Slice index.
    pub slice: usize,
    /// Input ring index, when the repair concerns one.
    pub ring: Option<usize>,
    /// What was done.
    pub what: String,
    /// True when the ring was left out (it encloses no area), false when it was changed and kept.
    pub dropped: bool,
}

/// Dihedral angles of a mesh in degrees (the optimiser's before / after).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DihedralSummary {
    /// Edges measured.
    pub edges: usize,
    /// Smallest angle.
    pub min: f64,
    /// Mean angle.
    pub mean: f64,
    /// 10th percentile.
    pub p10: f64,
    /// Mean of the worst 10 %.
    pub mean_worst_10pct: f64,
    /// Edge counts in 10° bins from 0° to 180°.
    pub histogram: Vec<usize>,
}

impl From<&strata_dihedral::DihedralStats> for DihedralSummary {
    fn from(s: &strata_dihedral::DihedralStats) -> Self {
        DihedralSummary {
            edges: s.edges,
            min: s.min_deg,
            mean: s.mean_deg,
            p10: s.p10_deg,
            mean_worst_10pct: s.mean_worst_10pct_deg,
            histogram: s.histogram.iter().map(|b| b.count).collect(),
        }
    }
}

/// The dihedral optimiser's effect (paper §3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimiserSummary {
    /// Passes run.
    pub passes: usize,
    /// Edges examined over all passes.
    pub edges_examined: usize,
    /// Edges replaced by a Steiner point.
    pub edges_improved: usize,
    /// Steiner points added.
    pub steiner_added: usize,
    /// True when contour edges were not locked (`--optimise-unlocked`): the mesh may then no
    /// longer contain every input contour edge.
    pub unlocked: bool,
    /// Before.
    pub before: DihedralSummary,
    /// After.
    pub after: DihedralSummary,
    /// Enclosed volume before.
    pub volume_before: f64,
    /// Enclosed volume after.
    pub volume_after: f64,
}

impl From<&strata_dihedral::OptimiseReport> for OptimiserSummary {
    fn from(r: &strata_dihedral::OptimiseReport) -> Self {
        OptimiserSummary {
            passes: r.passes,
            edges_examined: r.edges_examined,
            edges_improved: r.edges_improved,
            steiner_added: r.steiner_added,
            unlocked: r.unlocked,
            before: (&r.before).into(),
            after: (&r.after).into(),
            volume_before: r.volume_before,
            volume_after: r.volume_after,
        }
    }
}

/// Quality of one object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectReport {
    /// Object name.
    pub name: String,
    /// The final mesh.
    pub mesh: MeshReport,
    /// Smallest α over all layers.
    pub alpha: Option<f64>,
    /// Smallest T2 angle over all layers.
    pub min_angle_t2: Option<f64>,
    /// α / 8 for the smallest α.
    pub alpha_over_8: Option<f64>,
    /// Smallest roof-internal dihedral over all layers.
    pub roof_min_dihedral: Option<f64>,
    /// Mean roof-internal dihedral over all layers.
    pub roof_mean_dihedral: Option<f64>,
    /// Green Steiner points over all layers and caps.
    pub steiner_points: usize,
    /// Overlay rounds until neighbouring layers agreed on split points.
    pub split_rounds: usize,
    /// True when the aligned overlays' split points did not settle and the object was overlaid
    /// again without alignment (see `AlignOptions`), so that it still builds.
    pub alignment_dropped: bool,
    /// How many times the object was overlaid again on a grid twice as coarse because snap
    /// rounding made a contour touch itself (`OverlayError::SnapConflict`); 0 almost always.
    pub coarser_grids: u32,
    /// Upper vertices of aligned layers held on a lower vertex, and the holds let go of.
    pub holds: HoldsReport,
    /// Vertex copies added where the input touches itself, so that each touching sheet is a
    /// manifold of its own.
    pub touching_vertices_split: usize,
    /// Edges the input's touching made shared by more than two triangles before separation.
    pub touching_edges: usize,
    /// Midpoint copies given to the wedges of such edges that still shared both ends after the
    /// vertex copies (a contour pinched at the same point in neighbouring slices).
    pub touching_edges_split: usize,
    /// Repairs made while normalising.
    pub repairs: Vec<RepairReport>,
    /// Per layer.
    pub layers: Vec<LayerReport>,
    /// The optimiser, when it ran.
    pub optimiser: Option<OptimiserSummary>,
    /// The input's own coordinates restored in the mesh.
    pub coordinates: CoordinatesReport,
    /// Time per stage.
    pub times: StageTimes,
}

fn deg(radians: f64) -> f64 {
    radians.to_degrees()
}

fn min_option(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.fold(None, |acc, v| Some(acc.map_or(v, |a: f64| a.min(v))))
}

pub(crate) fn layer_report(
    index: usize,
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    parts: &[crate::object::TriangulatedLayer],
    patches: &[LayerPatch],
    plan: &strata_overlay::AlignmentPlan,
) -> LayerReport {
    // Zipped lenses carry an empty triangulation and no STCC figures.
    let regions = || {
        parts
            .iter()
            .flat_map(|p| p.falling.iter().chain(&p.rising))
            .filter(|r| !r.triangles.is_empty())
    };
    let overlays = || parts.iter().map(|p| &p.overlay);
    let alpha = min_option(regions().map(|r| deg(r.stats.alpha_t1)));
    let min_angle_t2 = min_option(regions().map(|r| deg(r.stats.min_angle_t2)));
    // Folded from +0.0: `Sum` for floats starts at -0.0, which an empty side would report.
    let falling_area = overlays()
        .flat_map(|o| &o.falling)
        .fold(0.0, |a, p| a + p.area());
    let rising_area = overlays()
        .flat_map(|o| &o.rising)
        .fold(0.0, |a, p| a + p.area());
    let dz = upper.z - lower.z;
    let intersection = lower.area() - falling_area;
    let sum = |f: &dyn Fn(&strata_lift::PatchQuality) -> usize| -> usize {
        patches.iter().map(|p| f(&p.quality)).sum()
    };
    let roof_edges = sum(&|q| q.roof_internal_edges);
    let roof_min = patches
        .iter()
        .filter(|p| p.quality.roof_internal_edges > 0)
        .map(|p| p.quality.roof_internal_min_dihedral)
        .fold(f64::INFINITY, f64::min);
    let roof_sum: f64 = patches
        .iter()
        .map(|p| p.quality.roof_internal_dihedral_sum)
        .sum();
    let roof_volume: f64 = patches.iter().fold(0.0, |a, p| a + p.quality.roof_volume);
    let alignment = (!plan.is_plain()
        || !plan.matched.is_empty()
        || plan.forced > 0
        || plan.forbidden_but_overlapping > 0)
        .then(|| AlignmentReport {
            shifts: plan
                .parts
                .iter()
                .filter(|p| p.shift != strata_core::DVec2::ZERO)
                .map(|p| [p.shift.x, p.shift.y])
                .collect(),
            parts: plan.parts.len(),
            matched_by_proximity: plan.matched.len(),
            merged: plan.merged,
            kept_in_place: plan.out_of_range,
            forced: plan.forced,
            forbidden_but_overlapping: plan.forbidden_but_overlapping,
        });
    LayerReport {
        index,
        z_lower: lower.z,
        z_upper: upper.z,
        falling_regions: overlays().map(|o| o.falling.len()).sum(),
        rising_regions: overlays().map(|o| o.rising.len()).sum(),
        wall_pieces: overlays().map(|o| o.walls.len()).sum(),
        junctions: overlays().map(|o| o.junctions.len()).sum(),
        alpha,
        min_angle_t2,
        alpha_over_8: alpha.map(|a| a / 8.0),
        roof_min_dihedral: (roof_edges > 0).then(|| deg(roof_min)),
        roof_mean_dihedral: (roof_edges > 0).then(|| deg(roof_sum / roof_edges as f64)),
        roof_internal_edges: roof_edges,
        steiner_points: regions().map(|r| r.stats.steiner_total()).sum(),
        junction_triangles: sum(&|q| q.junction_triangles),
        wall_triangles: sum(&|q| q.wall_triangles),
        falling_area,
        rising_area,
        volume: intersection * dz + roof_volume,
        volume_min: intersection * dz,
        volume_max: (lower.area() + rising_area) * dz,
        alignment,
    }
}

pub(crate) fn repair_report(slice: usize, repair: &Repair) -> RepairReport {
    let what = match &repair.kind {
        RepairKind::MergedRepeatedPoints { removed } => {
            format!("merged {removed} repeated point(s)")
        }
        RepairKind::RemovedSpikes { removed } => format!("removed {removed} zero-width spike(s)"),
        RepairKind::ResolvedSelfIntersection => {
            "the contour crosses itself; resolved by the even-odd rule".to_owned()
        }
        RepairKind::ResolvedRingOverlap { other } => {
            format!("the contour overlaps contour {other}; resolved by the even-odd rule")
        }
        RepairKind::Vanished => "the contour encloses no area after the even-odd rule".to_owned(),
        RepairKind::Other(text) => text.clone(),
    };
    RepairReport {
        slice,
        ring: repair.ring,
        what,
        dropped: matches!(repair.kind, RepairKind::Vanished),
    }
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn object_report(
    name: &str,
    layers: Vec<LayerReport>,
    check: &MeshCheck,
    shape: &strata_core::checks::ShapeQuality,
    caps: &[LayerPatch; 2],
    split_rounds: usize,
    sheets: strata_lift::SheetSeparation,
    repairs: Vec<RepairReport>,
    optimiser: Option<strata_dihedral::OptimiseReport>,
    times: StageTimes,
) -> ObjectReport {
    let alpha = min_option(layers.iter().filter_map(|l| l.alpha));
    let roof_edges: usize = layers.iter().map(|l| l.roof_internal_edges).sum();
    let roof_sum: f64 = layers
        .iter()
        .filter_map(|l| {
            l.roof_mean_dihedral
                .map(|m| m * l.roof_internal_edges as f64)
        })
        .sum();
    let cap_steiner: usize = caps
        .iter()
        .map(|c| {
            c.vertices
                .iter()
                .filter(|v| v.class == strata_core::VertexClass::Steiner)
                .count()
        })
        .sum();
    ObjectReport {
        name: name.to_owned(),
        mesh: MeshReport {
            vertices: check.vertices,
            triangles: check.triangles,
            watertight: check.is_watertight(),
            edge_manifold: check.edges.non_manifold == 0,
            non_manifold_vertices: check.non_manifold_vertices,
            degenerate_triangles: check.degenerate_triangles,
            components: check.components,
            genus: check.genus(),
            volume: check.volume,
            area: check.area,
            min_dihedral: deg(check.min_dihedral),
            min_dihedral_unforced: deg(shape.min_dihedral_unforced),
            folds_below_30: shape.folds_below_30_degrees,
            forced_edges: shape.forced_edges,
            min_triangle_angle: deg(shape.min_angle),
            triangles_below_5: shape.below_5_degrees,
            triangles_below_1: shape.below_1_degree,
        },
        alpha,
        min_angle_t2: min_option(layers.iter().filter_map(|l| l.min_angle_t2)),
        alpha_over_8: alpha.map(|a| a / 8.0),
        roof_min_dihedral: min_option(layers.iter().filter_map(|l| l.roof_min_dihedral)),
        roof_mean_dihedral: (roof_edges > 0).then(|| roof_sum / roof_edges as f64),
        steiner_points: layers.iter().map(|l| l.steiner_points).sum::<usize>() + cap_steiner,
        split_rounds,
        alignment_dropped: false,
        coarser_grids: 0,
        holds: HoldsReport::default(),
        touching_vertices_split: sheets.vertices_split,
        touching_edges: sheets.shared_edges,
        touching_edges_split: sheets.edge_midpoints,
        repairs,
        layers,
        optimiser: optimiser.as_ref().map(OptimiserSummary::from),
        coordinates: CoordinatesReport::default(),
        times,
    }
}

/// The whole report of one run, as `--report` writes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// Format tag.
    pub format: &'static str,
    /// Strata's version.
    pub strata_version: &'static str,
    /// The input file, as given.
    pub input: String,
    /// Length unit of the input.
    pub units: Option<String>,
    /// Per object.
    pub objects: Vec<ObjectReport>,
}

impl RunReport {
    /// The report of `result`, read from `input` in `units`.
    pub fn new(input: &str, units: Option<&str>, result: &crate::Reconstruction) -> Self {
        RunReport {
            format: "strata-report/1",
            strata_version: env!("CARGO_PKG_VERSION"),
            input: input.to_owned(),
            units: units.map(str::to_owned),
            objects: result.objects.iter().map(|o| o.report.clone()).collect(),
        }
    }

    /// Pretty-printed JSON. Non-finite numbers (which no report field should hold) become null.
    pub fn to_json(&self) -> String {
        // Serialising plain structs of numbers, strings and vectors cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}
