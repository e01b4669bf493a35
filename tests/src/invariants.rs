//! The design brief's invariants as one checker over a reconstructed object: closed oriented
//! manifold, positive volume, no zero-area triangles, contour fidelity, the input's own
//! coordinates on every input vertex, per-layer shadow tiling of the symmetric difference
//! against geo's boolean operations, the layer volume bounds, and (on small meshes) no
//! self-intersections.
//!
//! The checker looks only at the input, the output mesh and the normalised slices (kept with
//! `Options::keep_diagnostics`, in the object's frame, with the mesh's positions as the stages
//! made them there); it shares no code with the pipeline beyond the core mesh checks and the
//! optimiser's exact self-intersection test, and its area oracle is geo, not the overlay engine.
//! The checks by identity (contour fidelity, shadow tiling) run on the mesh as the stages made
//! it, in the frame; everything else on the mesh as written.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::fmt;

use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon};
use strata::ObjectReconstruction;
use strata::core::checks::{self, MeshCheck};
use strata::core::{
    ColouredPolygon, ContourObject, DVec2, LayerOverlay, NormalisedSlice, SplitPoint, TriMesh,
};

/// Relative tolerance of area comparisons (against the larger slice area of the layer).
pub const AREA_TOLERANCE: f64 = 1e-9;

/// geo's boolean operations snap every coordinate to an `i32` grid spanning the operands'
/// bounding box, so the oracle itself is only accurate to about one such grid step times the
/// perimeter. Comparisons allow `AREA_TOLERANCE` relative plus this many oracle grid steps times
/// the two slices' perimeters.
pub const ORACLE_GRID_STEPS: f64 = 2.0;

/// The oracle's grid step as a fraction of the operands' extent: i_float's adapter (under geo's
/// boolean operations) gives `i32` coordinates a budget of 29 bits and keeps 3 more as a
/// safety margin of its scale, so a step is at most 2⁻²⁶ of the extent. (Measured: with 2⁻³¹
/// the torture suite found layers where geo alone was off by 1e-8 of the slice area.)
pub const ORACLE_STEP_OF_EXTENT: f64 = 1.0 / (1u64 << 26) as f64;

/// Strata's own overlay rounds crossing points to the object's grid (at most √½ step away) and
/// normalisation routes a segment through a vertex of its slice up to 2 steps from it, so its
/// regions may differ from the exact difference by this many of its grid steps times the two
/// slices' perimeters. (It matters for a tiny slice in a large object, whose grid is coarse
/// for the slice: the torture suite found layers off by 8e-7 of such a slice's area.)
pub const OVERLAY_GRID_STEPS: f64 = 2.0;

fn perimeter(slice: &NormalisedSlice) -> f64 {
    slice
        .rings
        .iter()
        .map(|r| {
            (0..r.len())
                .map(|i| (r[(i + 1) % r.len()] - r[i]).length())
                .sum::<f64>()
        })
        .sum()
}

fn extent(slices: [&NormalisedSlice; 2]) -> f64 {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for p in slices.iter().flat_map(|s| s.rings.iter().flatten()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).max_element().max(0.0)
}

/// Which invariant a violation breaks: the class a failing case belongs to (the shrinker keeps
/// it while it reduces the case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ViolationKind {
    /// An edge without exactly two consistently oriented triangles.
    NotWatertight,
    /// A triangle of zero area.
    ZeroAreaTriangle,
    /// The enclosed volume is zero or negative.
    NonPositiveVolume,
    /// A vertex no triangle uses.
    UnusedVertex,
    /// The result carries no diagnostics (a harness error, not a pipeline bug).
    NoDiagnostics,
    /// A vertex where separate fans meet.
    NonManifoldVertex,
    /// An input contour vertex or edge missing from the mesh.
    ContourFidelity,
    /// An input vertex without its input coordinates in the mesh, or a vertex moved further
    /// than restoring them can move it.
    InputCoordinates,
    /// A layer's roof shadows do not tile the symmetric difference of its slices.
    ShadowTiling,
    /// A layer's volume lies outside its intersection and union bounds.
    LayerVolume,
    /// Two triangles meet other than in a shared vertex or edge.
    SelfIntersection,
}

impl ViolationKind {
    /// A short kebab-case name, for file names and summaries.
    pub fn name(self) -> &'static str {
        match self {
            ViolationKind::NotWatertight => "not-watertight",
            ViolationKind::ZeroAreaTriangle => "zero-area-triangle",
            ViolationKind::NonPositiveVolume => "non-positive-volume",
            ViolationKind::UnusedVertex => "unused-vertex",
            ViolationKind::NoDiagnostics => "no-diagnostics",
            ViolationKind::NonManifoldVertex => "non-manifold-vertex",
            ViolationKind::ContourFidelity => "contour-fidelity",
            ViolationKind::InputCoordinates => "input-coordinates",
            ViolationKind::ShadowTiling => "shadow-tiling",
            ViolationKind::LayerVolume => "layer-volume",
            ViolationKind::SelfIntersection => "self-intersection",
        }
    }
}

/// One broken invariant.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Which invariant.
    pub kind: ViolationKind,
    /// What exactly, in one line.
    pub detail: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.kind.name(), self.detail)
    }
}

/// Which invariants to check. The default checks all of them on an unoptimised mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CheckOptions {
    /// Compare the roof shadows of every layer with geo's symmetric difference. Only holds
    /// before the optimiser: its Steiner points move roof triangles across layers.
    pub shadow_tiling: bool,
    /// Run the exact self-intersection test on meshes of at most this many triangles (it is
    /// the slowest check; 0 turns it off).
    pub self_intersections_up_to: usize,
}

impl CheckOptions {
    /// Every check of an unoptimised mesh.
    pub fn plain() -> Self {
        CheckOptions {
            shadow_tiling: true,
            self_intersections_up_to: 4000,
        }
    }

    /// The checks that still apply after the dihedral optimiser (closed, manifold, oriented,
    /// positive volume, contour fidelity since contour edges are locked, no self-intersections).
    pub fn optimised() -> Self {
        CheckOptions {
            shadow_tiling: false,
            ..CheckOptions::plain()
        }
    }
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions::plain()
    }
}

/// What the checker measured, beside the violations.
#[derive(Debug, Clone, Default)]
pub struct Findings {
    /// Broken invariants, one line each.
    pub violations: Vec<Violation>,
    /// Layers whose roof-internal minimum dihedral is below α/8 (Theorem 3), reported not failed.
    pub theorem3_misses: Vec<String>,
    /// The mesh check.
    pub check: Option<MeshCheck>,
}

impl Findings {
    /// True when no invariant is broken.
    pub fn ok(&self) -> bool {
        self.violations.is_empty()
    }

    /// The kinds of the broken invariants, sorted.
    pub fn kinds(&self) -> BTreeSet<ViolationKind> {
        self.violations.iter().map(|v| v.kind).collect()
    }

    /// Every violation, one a line.
    pub fn summary(&self) -> String {
        self.violations
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// Collects violations of one object.
struct Report(Vec<Violation>);

impl Report {
    fn push(&mut self, kind: ViolationKind, detail: String) {
        self.0.push(Violation { kind, detail });
    }
}

fn key(p: DVec2, z: f64) -> (u64, u64, u64) {
    (
        (p.x + 0.0).to_bits(),
        (p.y + 0.0).to_bits(),
        (z + 0.0).to_bits(),
    )
}

/// Checks every invariant on one reconstructed (unoptimised) object, which must carry
/// diagnostics; `input` is the object it was reconstructed from.
pub fn check_object(input: &ContourObject, result: &ObjectReconstruction) -> Findings {
    check_object_with(input, result, &CheckOptions::plain())
}

/// Checks the invariants `options` selects on one reconstructed object, which must carry
/// diagnostics; `input` is the object it was reconstructed from.
pub fn check_object_with(
    input: &ContourObject,
    result: &ObjectReconstruction,
    options: &CheckOptions,
) -> Findings {
    use ViolationKind as K;
    let mut f = Findings::default();
    let mesh = &result.mesh;
    let check = checks::check_mesh(mesh);
    // An object whose every slice is empty (valid input: slices may have no rings) has nothing
    // to enclose; its mesh must be empty, and that is all there is to check.
    if let Some(diag) = &result.diagnostics
        && diag.slices.iter().all(|s| s.rings.is_empty())
    {
        if mesh.triangle_count() > 0 {
            f.violations.push(Violation {
                kind: K::NonPositiveVolume,
                detail: format!(
                    "every slice is empty, yet the mesh has {} triangles",
                    mesh.triangle_count()
                ),
            });
        }
        f.check = Some(check);
        return f;
    }
    let mut v = Report(Vec::new());
    if !check.is_watertight() {
        v.push(K::NotWatertight, format!("{:?}", check.edges));
    }
    if check.degenerate_triangles > 0 {
        v.push(
            K::ZeroAreaTriangle,
            format!("{} zero-area triangles", check.degenerate_triangles),
        );
    }
    if check.volume <= 0.0 {
        v.push(
            K::NonPositiveVolume,
            format!("volume {} is not positive", check.volume),
        );
    }
    if check.unused_vertices > 0 {
        v.push(
            K::UnusedVertex,
            format!("{} unused vertices", check.unused_vertices),
        );
    }
    if check.non_manifold_vertices > 0 {
        v.push(
            K::NonManifoldVertex,
            format!("{} non-manifold vertices", check.non_manifold_vertices),
        );
    }
    if options.self_intersections_up_to > 0
        && mesh.triangle_count() <= options.self_intersections_up_to
        && check.is_watertight()
    {
        let welded = welded(mesh);
        let pairs = strata::dihedral::self_intersections(&welded);
        if let Some(first) = pairs.first() {
            let corners = |t: u32| {
                let mut c = welded.triangles[t as usize];
                c.sort_unstable();
                c
            };
            let coincident = pairs
                .iter()
                .filter(|[t, u]| corners(*t) == corners(*u))
                .count();
            let what = if coincident == pairs.len() {
                "every pair is one triangle twice, facing both ways (a fold of zero thickness)"
                    .to_owned()
            } else {
                format!("{coincident} of them one triangle twice")
            };
            v.push(
                K::SelfIntersection,
                format!(
                    "{} pairs of triangles meet improperly, {what}; first {first:?}: {:?} and {:?}",
                    pairs.len(),
                    mesh.corners(first[0] as usize),
                    mesh.corners(first[1] as usize)
                ),
            );
        }
    }
    let Some(diag) = &result.diagnostics else {
        v.push(
            K::NoDiagnostics,
            "no diagnostics kept: run with keep_diagnostics".into(),
        );
        f.violations = v.0;
        f.check = Some(check);
        return f;
    };
    if diag.frame_positions.len() != mesh.positions.len() {
        v.push(
            K::NoDiagnostics,
            format!(
                "the diagnostics hold {} positions for a mesh of {} vertices",
                diag.frame_positions.len(),
                mesh.positions.len()
            ),
        );
        f.violations = v.0;
        f.check = Some(check);
        return f;
    }
    input_coordinates(
        input,
        mesh,
        diag,
        result.report.coordinates.kept_on_grid,
        &mut v,
    );
    // The mesh as the stages made it, in the frame: what the checks by identity compare with
    // the normalised slices, splits and overlays.
    let framed = TriMesh {
        positions: diag.frame_positions.clone(),
        triangles: mesh.triangles.clone(),
        classes: mesh.classes.clone(),
    };
    let mesh = &framed;
    contour_fidelity(mesh, &diag.slices, &diag.splits, &mut v);
    if options.shadow_tiling {
        let copies = Copies::new(mesh);
        for k in 0..diag.slices.len().saturating_sub(1) {
            let parts = &diag.layers[k];
            let hulls: Vec<PartHull> = parts.iter().map(|p| (part_hull(p), p.shift)).collect();
            let helds: Vec<HashMap<u32, DVec2>> = parts
                .iter()
                .map(|part| copies.held(part, &diag.slices[k + 1], &diag.splits[k + 1]))
                .collect();
            for (index, part) in parts.iter().enumerate() {
                let [lower, upper, upper_unheld] =
                    part_slices(part, [&diag.slices[k], &diag.slices[k + 1]]);
                shadow_tiling(
                    mesh,
                    [&lower, &upper, &upper_unheld],
                    part,
                    (&hulls, &helds, index),
                    (k, diag.grid.step),
                    &mut v,
                );
            }
        }
    }
    for layer in &result.report.layers {
        let slack = 1e-9 * layer.volume_max.abs().max(1e-300);
        if layer.volume < layer.volume_min - slack || layer.volume > layer.volume_max + slack {
            v.push(
                K::LayerVolume,
                format!(
                    "layer {}: volume {} outside [{}, {}]",
                    layer.index, layer.volume, layer.volume_min, layer.volume_max
                ),
            );
        }
        if let (Some(min), Some(bound)) = (layer.roof_min_dihedral, layer.alpha_over_8)
            && min < bound
        {
            f.theorem3_misses.push(format!(
                "layer {}: roof min dihedral {min:.4}° < α/8 = {bound:.4}°",
                layer.index
            ));
        }
    }
    f.violations = v.0;
    f.check = Some(check);
    f
}

/// A copy of `mesh` with the vertices at one exact position merged: where the input touches
/// itself, the pipeline keeps one vertex copy per sheet at the same position, and two sheets
/// that meet there meet in a shared vertex, not improperly.
fn welded(mesh: &TriMesh) -> TriMesh {
    let mut first: HashMap<(u64, u64, u64), u32> = HashMap::new();
    let canonical: Vec<u32> = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            *first
                .entry(key(DVec2::new(p.x, p.y), p.z))
                .or_insert(i as u32)
        })
        .collect();
    TriMesh {
        positions: mesh.positions.clone(),
        triangles: mesh
            .triangles
            .iter()
            .map(|t| t.map(|v| canonical[v as usize]))
            .collect(),
        classes: mesh.classes.clone(),
    }
}

/// Every input vertex that normalisation kept (its grid point, in the frame, is a vertex of
/// the normalised slice; the first input vertex of the slice in file order where several
/// snap to one grid point) is a mesh vertex with its input coordinates bit for bit, at its
/// slice's z, except for as many copies as the report says were kept on the grid (those are
/// at their grid point translated back exactly); every other normalised vertex (a crossing normalisation made) is its grid point
/// translated back exactly; and no vertex lies further than a grid step from where the stages
/// put it.
fn input_coordinates(
    input: &ContourObject,
    mesh: &TriMesh,
    diag: &strata::Diagnostics,
    kept_on_grid: usize,
    v: &mut Report,
) {
    let grid = &diag.grid;
    let frame = &diag.frame_positions;
    let mut kept_copies = 0;
    // Mesh vertices by their position in the frame.
    let mut at: HashMap<(u64, u64, u64), Vec<usize>> = HashMap::new();
    for (i, p) in frame.iter().enumerate() {
        at.entry(key(p.truncate(), p.z)).or_default().push(i);
    }
    for (k, (slice, normalised)) in input.slices.iter().zip(&diag.slices).enumerate() {
        let kept: HashSet<(u64, u64)> = normalised
            .rings
            .iter()
            .flatten()
            .map(|p| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()))
            .collect();
        let mut sourced: HashSet<(u64, u64)> = HashSet::new();
        for (r, ring) in slice.rings.iter().enumerate() {
            for (i, &p) in ring.points.iter().enumerate() {
                let q = grid.position(grid.snap(p - diag.origin));
                let q_bits = ((q.x + 0.0).to_bits(), (q.y + 0.0).to_bits());
                if !kept.contains(&q_bits) || !sourced.insert(q_bits) {
                    continue;
                }
                let copies = at.get(&key(q, slice.z)).map_or(&[][..], Vec::as_slice);
                // A copy left at its grid point (translated back exactly) is one the pipeline
                // reports as kept on the grid; their number is compared below.
                let on_grid = (q + diag.origin).extend(slice.z);
                kept_copies += copies
                    .iter()
                    .filter(|&&c| {
                        mesh.positions[c] != p.extend(slice.z) && mesh.positions[c] == on_grid
                    })
                    .count();
                let wrong = copies.iter().find(|&&c| {
                    mesh.positions[c] != p.extend(slice.z) && mesh.positions[c] != on_grid
                });
                if copies.is_empty() || wrong.is_some() {
                    v.push(
                        ViolationKind::InputCoordinates,
                        format!(
                            "slice {k} ring {r} point {i}: input vertex {p} (grid point {q} in the frame) {}",
                            match wrong {
                                Some(&c) => format!("comes out at {}", mesh.positions[c]),
                                None => "is not a mesh vertex".to_owned(),
                            }
                        ),
                    );
                    return;
                }
            }
        }
        for q in normalised.rings.iter().flatten() {
            let q_bits = ((q.x + 0.0).to_bits(), (q.y + 0.0).to_bits());
            if sourced.contains(&q_bits) {
                continue;
            }
            let world = (*q + diag.origin).extend(slice.z);
            for &c in at.get(&key(*q, slice.z)).map_or(&[][..], Vec::as_slice) {
                if mesh.positions[c] != world {
                    v.push(
                        ViolationKind::InputCoordinates,
                        format!(
                            "slice {k}: the crossing at grid point {q} (in the frame) comes out at {}, not at {world}",
                            mesh.positions[c]
                        ),
                    );
                    return;
                }
            }
        }
    }
    if kept_copies != kept_on_grid {
        v.push(
            ViolationKind::InputCoordinates,
            format!(
                "{kept_copies} input vertices are at their grid point instead of their input coordinates, but the report says {kept_on_grid}"
            ),
        );
        return;
    }
    for (i, (&p, &f)) in mesh.positions.iter().zip(frame).enumerate() {
        let moved = (p - diag.origin.extend(0.0) - f).abs();
        if p.z != f.z || moved.max_element() > grid.step {
            v.push(
                ViolationKind::InputCoordinates,
                format!(
                    "vertex {i} was put at {f} in the frame and comes out at {p}: further than a grid step ({}) from its translation",
                    grid.step
                ),
            );
            return;
        }
    }
}

/// Every normalised vertex is a mesh vertex at its slice's z, and every contour segment is a
/// chain of mesh edges through its split points.
fn contour_fidelity(
    mesh: &TriMesh,
    slices: &[NormalisedSlice],
    splits: &[Vec<SplitPoint>],
    v: &mut Report,
) {
    // Where the input touches itself a position has several vertex copies (one per sheet).
    let mut index: HashMap<(u64, u64, u64), Vec<u32>> = HashMap::new();
    for (i, p) in mesh.positions.iter().enumerate() {
        index
            .entry(key(DVec2::new(p.x, p.y), p.z))
            .or_default()
            .push(i as u32);
    }
    let edges: HashSet<[u32; 2]> = checks::edge_uses(mesh)
        .into_iter()
        .map(|e| e.edge)
        .collect();
    for (s, slice) in slices.iter().enumerate() {
        let mut by_segment: HashMap<(u32, u32), Vec<DVec2>> = HashMap::new();
        for split in &splits[s] {
            by_segment
                .entry((split.segment.ring, split.segment.segment))
                .or_default()
                .push(split.position);
        }
        for (r, ring) in slice.rings.iter().enumerate() {
            for i in 0..ring.len() {
                let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                let mut chain = vec![a];
                let mut inner = by_segment
                    .get(&(r as u32, i as u32))
                    .cloned()
                    .unwrap_or_default();
                inner.sort_by(|p, q| {
                    (*p - a)
                        .length_squared()
                        .total_cmp(&(*q - a).length_squared())
                });
                chain.extend(inner);
                chain.push(b);
                for w in chain.windows(2) {
                    let ends = [
                        index.get(&key(w[0], slice.z)),
                        index.get(&key(w[1], slice.z)),
                    ];
                    match ends {
                        [Some(xs), Some(ys)] => {
                            let joined = xs.iter().any(|&x| {
                                ys.iter().any(|&y| edges.contains(&[x.min(y), x.max(y)]))
                            });
                            if !joined {
                                v.push(ViolationKind::ContourFidelity, format!(
                                    "slice {s} ring {r} segment {i}: contour piece {} – {} is not a mesh edge",
                                    w[0], w[1]
                                ));
                                return;
                            }
                        }
                        _ => {
                            v.push(ViolationKind::ContourFidelity, format!(
                                "slice {s} ring {r} segment {i}: contour point {} or {} is not a mesh vertex at z = {}",
                                w[0], w[1], slice.z
                            ));
                            return;
                        }
                    }
                }
            }
        }
    }
}

/// True when `p` lies inside the slice's region by the even-odd rule (for points away from its
/// boundary, such as the centroid of a mesh triangle).
fn inside(slice: &NormalisedSlice, p: DVec2) -> bool {
    let mut inside = false;
    for ring in &slice.rings {
        for i in 0..ring.len() {
            let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
        }
    }
    inside
}

/// The slice's region by the even-odd rule, as geo polygons: the XOR of its rings.
pub fn slice_region(slice: &NormalisedSlice) -> MultiPolygon<f64> {
    slice
        .rings
        .iter()
        .map(|ring| {
            let coords: Vec<Coord<f64>> = ring.iter().map(|p| Coord { x: p.x, y: p.y }).collect();
            MultiPolygon::new(vec![Polygon::new(LineString::new(coords), vec![])])
        })
        .fold(MultiPolygon::new(vec![]), |acc, ring| acc.xor(&ring))
}

/// The rings of each slice that one part of a layer's overlay covers (every piece of every
/// ring of the part bounds one of its regions or walls), the upper ones moved into the part's
/// aligned frame: lower, upper with its held vertices where the part holds them, and upper
/// moved by the shift alone.
fn part_slices(part: &LayerOverlay, [lower, upper]: [&NormalisedSlice; 2]) -> [NormalisedSlice; 3] {
    let mut rings: [BTreeSet<u32>; 2] = [BTreeSet::new(), BTreeSet::new()];
    for region in part.falling.iter().chain(&part.rising) {
        for ring in region.rings() {
            for edge in &ring.edges {
                let side = usize::from(edge.colour == strata::core::Colour::Red);
                rings[side].insert(edge.segment.ring);
            }
        }
    }
    for wall in &part.walls {
        rings[0].insert(wall.lower.ring);
        rings[1].insert(wall.upper.ring);
    }
    // Upper vertices the aligned frame holds on a lower vertex are taken where it holds them.
    let held: HashMap<(u32, u32), DVec2> = part
        .moved_upper
        .iter()
        .map(|m| ((m.ring, m.vertex), m.held_at))
        .collect();
    let sub = |slice: &NormalisedSlice, rings: &BTreeSet<u32>, shift: DVec2, upper: bool| {
        NormalisedSlice {
            z: slice.z,
            rings: rings
                .iter()
                .map(|&r| {
                    slice.rings[r as usize]
                        .iter()
                        .enumerate()
                        .map(|(v, &p)| match held.get(&(r, v as u32)) {
                            Some(&at) if upper => at,
                            _ => p - shift,
                        })
                        .collect()
                })
                .collect(),
            repairs: Vec::new(),
        }
    };
    [
        sub(lower, &rings[0], DVec2::ZERO, false),
        sub(upper, &rings[1], part.shift, true),
        sub(upper, &rings[1], part.shift, false),
    ]
}

/// The convex hull of a part's regions and walls in its aligned frame (floating point, enough
/// to tell apart parts that the pipeline keeps from meeting).
fn part_hull(part: &LayerOverlay) -> Vec<DVec2> {
    let mut points: Vec<DVec2> = part
        .falling
        .iter()
        .chain(&part.rising)
        .flat_map(|r| r.rings().flat_map(|ring| ring.positions()))
        .chain(
            part.walls
                .iter()
                .flat_map(|w| [w.start.position, w.end.position]),
        )
        .collect();
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let order: Vec<DVec2> = if pass == 0 {
            points.clone()
        } else {
            points.iter().rev().copied().collect()
        };
        for p in order {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// How far `p` lies outside the convex `hull` (counter-clockwise): 0 inside or on it.
fn outside_hull(hull: &[DVec2], p: DVec2) -> f64 {
    let inside = hull.len() >= 3
        && (0..hull.len())
            .all(|i| (hull[(i + 1) % hull.len()] - hull[i]).perp_dot(p - hull[i]) >= 0.0);
    if inside {
        return 0.0;
    }
    (0..hull.len())
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
            let t = ((p - a).dot(b - a) / (b - a).length_squared().max(f64::MIN_POSITIVE))
                .clamp(0.0, 1.0);
            (p - (a + t * (b - a))).length()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The mesh's vertex copies by position and its edges, to tell apart the copies of the vertices
/// of several rings that touch at one point.
struct Copies {
    at: HashMap<(u64, u64, u64), Vec<u32>>,
    edges: HashSet<[u32; 2]>,
}

impl Copies {
    fn new(mesh: &TriMesh) -> Self {
        let mut at: HashMap<(u64, u64, u64), Vec<u32>> = HashMap::new();
        for (i, p) in mesh.positions.iter().enumerate() {
            at.entry(key(p.truncate(), p.z)).or_default().push(i as u32);
        }
        let edges = checks::edge_uses(mesh)
            .into_iter()
            .map(|e| e.edge)
            .collect();
        Copies { at, edges }
    }

    fn copies(&self, p: DVec2, z: f64) -> &[u32] {
        self.at.get(&key(p, z)).map_or(&[][..], Vec::as_slice)
    }

    /// The mesh vertices (by index) of the upper slice's vertices that the aligned `part` holds
    /// on a lower vertex, with where it holds them. The pipeline keeps one copy per ring where
    /// rings touch, and the aligned frame may hold one ring's vertex there and not another's:
    /// then a copy is the vertex of the ring whose contour pieces at that vertex are its mesh
    /// edges (contour fidelity checks that they are), by identity, not by position. A copy
    /// whose edges do not tell (the rings' pieces there coincide too) is taken as held when
    /// one of the vertices there is.
    fn held(
        &self,
        part: &LayerOverlay,
        upper: &NormalisedSlice,
        splits: &[SplitPoint],
    ) -> HashMap<u32, DVec2> {
        let mut out = HashMap::new();
        if part.moved_upper.is_empty() {
            return out;
        }
        let z = upper.z;
        // The points next to vertex v of ring r along its contour (split points included).
        let neighbours = |r: u32, v: u32| -> [DVec2; 2] {
            let ring = &upper.rings[r as usize];
            let n = ring.len() as u32;
            let p = ring[v as usize];
            let prev_segment = (v + n - 1) % n;
            let on = |segment: u32| {
                splits
                    .iter()
                    .filter(move |s| s.segment.ring == r && s.segment.segment == segment)
                    .map(|s| s.position)
            };
            let nearest = |points: Vec<DVec2>, fallback: DVec2| {
                points
                    .into_iter()
                    .min_by(|a, b| {
                        (*a - p)
                            .length_squared()
                            .total_cmp(&(*b - p).length_squared())
                    })
                    .unwrap_or(fallback)
            };
            [
                nearest(on(prev_segment).collect(), ring[prev_segment as usize]),
                nearest(on(v).collect(), ring[((v + 1) % n) as usize]),
            ]
        };
        let moved: HashMap<(u32, u32), DVec2> = part
            .moved_upper
            .iter()
            .map(|m| ((m.ring, m.vertex), m.held_at))
            .collect();
        for m in &part.moved_upper {
            // Every ring vertex of the upper slice at this position, with where it is held.
            let here: Vec<((u32, u32), Option<DVec2>)> = upper
                .rings
                .iter()
                .enumerate()
                .flat_map(|(r, ring)| {
                    ring.iter()
                        .enumerate()
                        .filter(|(_, q)| **q == m.position)
                        .map(move |(v, _)| (r as u32, v as u32))
                })
                .map(|rv| (rv, moved.get(&rv).copied()))
                .collect();
            for &c in self.copies(m.position, z) {
                if out.contains_key(&c) {
                    continue;
                }
                if here.iter().all(|(_, h)| *h == Some(m.held_at)) {
                    out.insert(c, m.held_at);
                    continue;
                }
                let joined = |q: DVec2| {
                    self.copies(q, z)
                        .iter()
                        .any(|&d| self.edges.contains(&[c.min(d), c.max(d)]))
                };
                let mine: Vec<Option<DVec2>> = here
                    .iter()
                    .filter(|((r, v), _)| neighbours(*r, *v).into_iter().all(joined))
                    .map(|(_, h)| *h)
                    .collect();
                match mine.first() {
                    Some(&first) if mine.iter().all(|h| *h == first) => {
                        if let Some(at) = first {
                            out.insert(c, at);
                        }
                    }
                    _ => {
                        out.insert(c, m.held_at);
                    }
                }
            }
        }
        out
    }
}

/// A part's convex hull in its aligned frame and its shift.
type PartHull = (Vec<DVec2>, DVec2);

/// The shadows of the roof triangles of one part of a layer tile `lower \ upper` (facing up)
/// and `upper \ lower` (facing down), by area against geo's boolean operations, in the part's
/// aligned frame: every triangle is moved back by the shift times its corners' relative heights.
/// When a layer has several parts, a triangle belongs to the part that holds one of its corners
/// (`helds[i]`: part i's held mesh vertices and where it holds them), or else to the one whose
/// hull holds its centroid moved back by that part's shift (`hulls[i]` is part i's hull and
/// shift, `this` the index of `layer`; the pipeline keeps parts from meeting). `upper_unheld` is `upper` without the
/// holds, where the caps and the upper layer's roofs were made.
fn shadow_tiling(
    mesh: &TriMesh,
    [lower, upper, upper_unheld]: [&NormalisedSlice; 3],
    layer: &LayerOverlay,
    (hulls, helds, this): (&[PartHull], &[HashMap<u32, DVec2>], usize),
    (k, grid_step): (usize, f64),
    v: &mut Report,
) {
    let (mut up, mut down) = (0.0, 0.0);
    // Flat triangles left out as caps or neighbours' roofs, by plane: when a roof is missing,
    // this says whether it lies flat in a slice plane facing the wrong way for this layer.
    let (mut skipped_lower, mut skipped_upper) = (0.0, 0.0);
    let dz = upper.z - lower.z;
    let held = &helds[this];
    let sheared = |i: u32| {
        let p = mesh.positions[i as usize];
        p.truncate() - ((p.z - lower.z) / dz) * layer.shift
    };
    let aligned = |i: u32| {
        let p = mesh.positions[i as usize];
        if p.z == upper.z
            && let Some(&at) = held.get(&i)
        {
            return at;
        }
        sheared(i)
    };
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.corners(t);
        let [ia, ib, ic] = mesh.triangles[t];
        let within = |z: f64| z >= lower.z && z <= upper.z;
        if !(within(a.z) && within(b.z) && within(c.z)) {
            continue;
        }
        // A triangle with a corner a part holds is that part's: held corners stand up to half
        // an edge off the shear, which can put its centroid by another part's hull.
        let held_by = (0..helds.len()).find(|&i| {
            [(ia, a), (ib, b), (ic, c)]
                .iter()
                .any(|&(v, p)| p.z == upper.z && helds[i].contains_key(&v))
        });
        if let Some(owner) = held_by.filter(|_| hulls.len() > 1) {
            if owner != this {
                continue;
            }
        } else if hulls.len() > 1 {
            let centroid = (a + b + c) / 3.0;
            let h = (centroid.z - lower.z) / dz;
            // The part whose hull holds the centroid moved back, or else the nearest: a thin
            // triangle along a hull's edge can have its centroid just outside once moved back
            // (rounding, and upper vertices held on a lower one), and parts never meet.
            let owner = hulls
                .iter()
                .map(|(hull, shift)| outside_hull(hull, centroid.truncate() - h * *shift))
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(index, _)| index);
            if owner != Some(this) {
                continue;
            }
        }
        let (a2, b2, c2) = (aligned(ia), aligned(ib), aligned(ic));
        let area = (b2 - a2).perp_dot(c2 - a2) / 2.0;
        // A triangle lying in a slice plane is a flat roof of this layer when it faces the way
        // this layer's roofs do there: up in the lower plane (a falling region bounded by the
        // lower slice alone), down in the upper plane. Facing the other way it is a cap or a
        // neighbouring layer's flat roof, inside that slice's region, unless it lies outside
        // it: then it is a flat roof of this layer's other kind (a rising region bounded by
        // the lower slice alone, a falling one bounded by the upper slice alone).
        // Caps and the upper layer's roofs were made where the vertices are, not where this
        // layer holds them: which of them lie here is told by the shear alone.
        let in_plane = |z: f64| a.z == z && b.z == z && c.z == z;
        let (a3, b3, c3) = (sheared(ia), sheared(ib), sheared(ic));
        let sheared_area = (b3 - a3).perp_dot(c3 - a3) / 2.0;
        let centroid = (a3 + b3 + c3) / 3.0;
        if in_plane(lower.z) && sheared_area < 0.0 && inside(lower, centroid) {
            skipped_lower -= area;
            continue;
        }
        if in_plane(upper.z) && sheared_area > 0.0 && inside(upper_unheld, centroid) {
            skipped_upper += area;
            continue;
        }
        if area > 0.0 {
            up += area;
        } else {
            down -= area;
        }
    }
    let (pl, pu) = (slice_region(lower), slice_region(upper));
    let falling = pl.difference(&pu).unsigned_area();
    let rising = pu.difference(&pl).unsigned_area();
    let scale = pl
        .unsigned_area()
        .max(pu.unsigned_area())
        .max(f64::MIN_POSITIVE);
    let oracle_step = extent([lower, upper]) * ORACLE_STEP_OF_EXTENT;
    let slack = AREA_TOLERANCE * scale
        + (ORACLE_GRID_STEPS * oracle_step + OVERLAY_GRID_STEPS * grid_step)
            * (perimeter(lower) + perimeter(upper));
    let overlay_area = |regions: &[ColouredPolygon]| regions.iter().map(|r| r.area()).sum::<f64>();
    let overlay = [overlay_area(&layer.falling), overlay_area(&layer.rising)];
    for ((what, got, want), from_overlay) in [("falling", up, falling), ("rising", down, rising)]
        .into_iter()
        .zip(overlay)
    {
        if (got - want).abs() > slack {
            // Which stage: when the overlay's own regions already differ from geo, the overlay
            // is at fault; when they agree and the roof does not, triangulation or lifting is.
            let blame = if (from_overlay - want).abs() > slack {
                "the overlay's regions differ from geo"
            } else {
                "the overlay's regions agree with geo, the roof does not"
            };
            v.push(ViolationKind::ShadowTiling, format!(
                "layer {k}: {what} roof shadows cover {got}, geo says {want}, the overlay's regions {from_overlay} (difference {:e} of the slice area; {blame}; flat triangles left out: {skipped_lower} facing down in the lower plane, {skipped_upper} facing up in the upper plane)",
                (got - want).abs() / scale
            ));
        }
    }
}
