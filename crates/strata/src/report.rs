//! The quality report: per object and per layer, everything the brief asks to be measured.
//! Angles are in degrees, times in seconds, lengths in the input's units.

use serde::Serialize;
use strata_core::checks::MeshCheck;
use strata_core::{LayerOverlay, NormalisedSlice, RegionTriangulation, Repair, RepairKind};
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
    pub volume_max: f64,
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
    overlay: &LayerOverlay,
    falling: &[RegionTriangulation],
    rising: &[RegionTriangulation],
    patch: &LayerPatch,
) -> LayerReport {
    let regions = || falling.iter().chain(rising);
    let alpha = min_option(regions().map(|r| deg(r.stats.alpha_t1)));
    let min_angle_t2 = min_option(regions().map(|r| deg(r.stats.min_angle_t2)));
    // Folded from +0.0: `Sum` for floats starts at -0.0, which an empty side would report.
    let falling_area = overlay.falling.iter().fold(0.0, |a, p| a + p.area());
    let rising_area = overlay.rising.iter().fold(0.0, |a, p| a + p.area());
    let dz = upper.z - lower.z;
    let intersection = lower.area() - falling_area;
    let q = &patch.quality;
    LayerReport {
        index,
        z_lower: lower.z,
        z_upper: upper.z,
        falling_regions: overlay.falling.len(),
        rising_regions: overlay.rising.len(),
        wall_pieces: overlay.walls.len(),
        junctions: overlay.junctions.len(),
        alpha,
        min_angle_t2,
        alpha_over_8: alpha.map(|a| a / 8.0),
        roof_min_dihedral: (q.roof_internal_edges > 0).then(|| deg(q.roof_internal_min_dihedral)),
        roof_mean_dihedral: q.roof_internal_mean_dihedral().map(deg),
        roof_internal_edges: q.roof_internal_edges,
        steiner_points: regions().map(|r| r.stats.steiner_total()).sum(),
        junction_triangles: q.junction_triangles,
        wall_triangles: q.wall_triangles,
        falling_area,
        rising_area,
        volume: intersection * dz + q.roof_volume,
        volume_min: intersection * dz,
        volume_max: (lower.area() + rising_area) * dz,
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
        },
        alpha,
        min_angle_t2: min_option(layers.iter().filter_map(|l| l.min_angle_t2)),
        alpha_over_8: alpha.map(|a| a / 8.0),
        roof_min_dihedral: min_option(layers.iter().filter_map(|l| l.roof_min_dihedral)),
        roof_mean_dihedral: (roof_edges > 0).then(|| roof_sum / roof_edges as f64),
        steiner_points: layers.iter().map(|l| l.steiner_points).sum::<usize>() + cap_steiner,
        split_rounds,
        touching_vertices_split: sheets.vertices_split,
        touching_edges: sheets.shared_edges,
        touching_edges_split: sheets.edge_midpoints,
        repairs,
        layers,
        optimiser: optimiser.as_ref().map(OptimiserSummary::from),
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
