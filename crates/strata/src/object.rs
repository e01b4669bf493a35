//! The pipeline for one object: normalise, overlay (to a split fixpoint), triangulate, lift, cap,
//! weld, check, optimise.

use std::collections::HashMap;
use std::time::Instant;

use rayon::prelude::*;
use strata_core::{
    ColouredPolygon, ContourObject, DVec2, Grid, LayerOverlay, NormalisedSlice,
    RegionTriangulation, SegmentRef, Side, SplitPoint, checks,
};
use strata_lift::{LayerPatch, LayerSpec, LiftOptions};
use strata_overlay::{AlignmentPlan, Holds, normalise_slice, overlay_layer};

use crate::frame::Frame;
use crate::holds::{self, LayerHolds};
use crate::report::{self, LayerReport, RepairReport, StageTimes};
use crate::{Caps, Diagnostics, ObjectReconstruction, Options, Place, StageError};

type StageResult<T> = Result<T, (Place, StageError)>;

/// One part of a layer's overlay (the whole layer unless it was aligned) with its regions
/// triangulated.
pub(crate) struct TriangulatedLayer {
    pub(crate) overlay: LayerOverlay,
    pub(crate) falling: Vec<RegionTriangulation>,
    pub(crate) rising: Vec<RegionTriangulation>,
}

/// Every part of one layer's overlay (one unless the layer was aligned) and how it was planned.
pub(crate) struct LayerOverlays {
    /// The parts, each in its own aligned frame.
    pub(crate) parts: Vec<LayerOverlay>,
    /// The alignment plan the parts follow.
    pub(crate) plan: AlignmentPlan,
}

impl LayerOverlays {
    /// Every split point the parts put on the contour of `side`, where it lies on that slice.
    fn slice_splits(&self, side: Side) -> Vec<SplitPoint> {
        self.parts
            .iter()
            .flat_map(|p| p.slice_splits(side))
            .collect()
    }
}

/// How many times an object whose overlay's snap rounding conflicts is built again, each time
/// on a grid twice as coarse.
const COARSER_GRIDS: u32 = 4;

/// Rounds of letting go of the holds that broke a layer's surface after which a layer that
/// still has a broken one holds nothing.
const MAX_HOLD_ROUNDS: u32 = 4;

/// Reconstructs one object; where snap rounding on its overlay grid makes a contour touch
/// itself in a way rerouting cannot resolve ([`strata_overlay::OverlayError::SnapConflict`]),
/// again on a grid twice as coarse (up to [`COARSER_GRIDS`] times), which rounds the
/// near-coincidence differently; the report says how many times (`coarser_grids`). Coarser,
/// not finer: where the grid is held at its floor (a small object far from the origin) a finer
/// one would be below the output's own precision, and restoring the input's coordinates would
/// flip triangles. The mesh keeps the input's coordinates either way (see `frame`).
///
/// Where holding an upper vertex of an aligned layer on a lower one broke the lifted surface
/// (see `holds`), the object is built again with those holds let go of, until no hold breaks
/// it; a layer that still has a broken hold after [`MAX_HOLD_ROUNDS`] rounds, or whose overlay
/// fails with holds, holds nothing.
/// Progress counts each layer once over all the builds: a build again ticks only what the
/// ones before left of the object's share.
pub(crate) fn reconstruct_object(
    object: &ContourObject,
    options: &Options,
    fallback_spacing: Option<f64>,
    tick: &(dyn Fn() + Sync),
) -> StageResult<ObjectReconstruction> {
    let mut coarser = 0;
    let mut holds: Vec<Holds> = Vec::new();
    let mut rebuilds = 0;
    // Ticks are passed on up to the object's share of the progress (a tick per layer and two
    // for the caps, as the caller counts), over all builds together.
    let share = object.slices.len().saturating_sub(1) + 2;
    let ticked = std::sync::atomic::AtomicUsize::new(0);
    let counted_tick = || {
        if ticked.fetch_add(1, std::sync::atomic::Ordering::Relaxed) < share {
            tick();
        }
    };
    loop {
        let attempt = ObjectAttempt {
            coarser,
            holds: &holds,
        };
        match reconstruct_object_on_grid(object, options, &attempt, fallback_spacing, &counted_tick)
        {
            Err((_, StageError::Overlay(strata_overlay::OverlayError::SnapConflict { .. })))
                if coarser < COARSER_GRIDS =>
            {
                // The coarser grid normalises the rings anew: holds named on the old ones go.
                coarser += 1;
                holds.clear();
            }
            // An aligned layer whose overlay fails with its holds is overlaid without them
            // (the failure is then the overlay's own, and reported as such if it stays).
            Err((Place::Layer(k), StageError::Overlay(error)))
                if !matches!(error, strata_overlay::OverlayError::SnapConflict { .. })
                    && attempt_held(&holds, k) =>
            {
                rebuilds += 1;
                if holds.len() <= k {
                    holds.resize(k + 1, Holds::All);
                }
                holds[k] = Holds::Nothing;
            }
            Ok(Built::Object(mut built)) => {
                let report = &mut built.report;
                report.coarser_grids = coarser;
                report.holds.rebuilds = rebuilds;
                for layer in &holds {
                    match layer {
                        Holds::All => {}
                        Holds::AllBut(released) => report.holds.released += released.len(),
                        Holds::Nothing => report.holds.layers_unheld += 1,
                    }
                }
                return Ok(*built);
            }
            Ok(Built::HoldsBroke(broken)) => {
                rebuilds += 1;
                for (k, vertices) in broken {
                    if holds.len() <= k {
                        holds.resize(k + 1, Holds::All);
                    }
                    holds[k] = match std::mem::take(&mut holds[k]) {
                        _ if rebuilds >= MAX_HOLD_ROUNDS => Holds::Nothing,
                        Holds::AllBut(mut released) => {
                            released.extend(vertices);
                            released.sort_unstable();
                            released.dedup();
                            Holds::AllBut(released)
                        }
                        _ => Holds::AllBut(vertices),
                    };
                }
            }
            Err(failed) => return Err(failed),
        }
    }
}

/// Whether layer `k` may hold upper vertices under `holds`.
fn attempt_held(holds: &[Holds], k: usize) -> bool {
    holds.get(k) != Some(&Holds::Nothing)
}

/// How one build of an object is to be made: on its grid made `coarser` times twice as coarse,
/// each layer `k` holding the upper vertices `holds[k]` allows (every one within reach when
/// `holds` is shorter).
struct ObjectAttempt<'a> {
    coarser: u32,
    holds: &'a [Holds],
}

impl ObjectAttempt<'_> {
    fn holds(&self, layer: usize) -> &Holds {
        self.holds.get(layer).unwrap_or(&Holds::All)
    }
}

/// What one build of an object came to.
enum Built {
    /// The object.
    Object(Box<ObjectReconstruction>),
    /// Holds that broke the surface, as (layer, its upper vertices to let go of); nothing was
    /// assembled.
    HoldsBroke(Vec<(usize, Vec<[u32; 2]>)>),
}

/// `grid` with a step `2^times` as large, its origin the grid point of that step nearest its own
/// (powers of two: exact).
fn coarsened(grid: Grid, times: u32) -> Grid {
    let step = grid.step * 2f64.powi(times as i32);
    Grid {
        origin: (grid.origin / step).round() * step,
        step,
    }
}

/// [`reconstruct_object`] as `attempt` says.
fn reconstruct_object_on_grid(
    object: &ContourObject,
    options: &Options,
    attempt: &ObjectAttempt<'_>,
    fallback_spacing: Option<f64>,
    tick: &(dyn Fn() + Sync),
) -> StageResult<Built> {
    let mut times = StageTimes::default();
    let started = Instant::now();
    // Every stage runs in the object's local frame; the mesh gets the input's coordinates back
    // after assembly (see `frame`).
    let input = object;
    let frame = Frame::new(
        input,
        coarsened(choose_grid(input, options)?, attempt.coarser),
    );
    let local = frame.local_object(input);
    let object = &local;
    let (grid, slices) = normalise_object_on(object, frame.grid, options)?;
    times.normalise = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let links = layer_links(object, &slices, &grid, options)?;
    let (layers, splits, rounds, alignment_dropped) =
        overlay_settled(&slices, &grid, &links, attempt.holds, options)?;
    times.overlay = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let plans: Vec<AlignmentPlan> = layers.iter().map(|l| l.plan.clone()).collect();
    let layers: Vec<Vec<TriangulatedLayer>> = in_index_order(
        layers
            .into_par_iter()
            .enumerate()
            .map(|(k, layer)| {
                layer
                    .parts
                    .into_iter()
                    .map(|overlay| {
                        triangulate_layer(overlay, slices[k + 1].z - slices[k].z, options)
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| (Place::Layer(k), e))
            })
            .collect(),
    )?;
    times.stcc = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let lift_options = lift_options(options);
    // Each layer's triangulations are dropped as soon as its patch and report are made (only
    // the overlay is kept, and only for the diagnostics), so that the triangulations of every
    // layer, the patches and the mesh are never all alive at once.
    let keep_overlays = options.keep_diagnostics;
    // The slices' distance fields, for heights that follow the shape between slices.
    let fields: Vec<Option<strata_lift::SliceField>> =
        if options.green_height == strata_lift::GreenHeight::Blend {
            slices
                .par_iter()
                .map(strata_lift::SliceField::new)
                .collect()
        } else {
            Vec::new()
        };
    let field = |k: usize| fields.get(k).and_then(Option::as_ref);
    #[allow(clippy::type_complexity)]
    let lifted: Vec<(
        Vec<LayerPatch>,
        LayerReport,
        LayerHolds,
        Option<Vec<LayerOverlay>>,
    )> = in_index_order(
        layers
            .into_par_iter()
            .enumerate()
            .map(|(k, parts)| {
                let spec = LayerSpec {
                    z_lower: slices[k].z,
                    z_upper: slices[k + 1].z,
                    lower_slice: Some(k as u32),
                    upper_slice: Some(k as u32 + 1),
                };
                let layer_fields = strata_lift::LayerFields {
                    below: k
                        .checked_sub(1)
                        .and_then(|b| field(b).map(|f| (f, slices[k].z - slices[b].z))),
                    lower: field(k),
                    upper: field(k + 1),
                    above: field(k + 2).map(|f| (f, slices[k + 2].z - slices[k + 1].z)),
                };
                let patches = parts
                    .iter()
                    .map(|part| {
                        strata_lift::lift_layer(
                            &spec,
                            &part.overlay,
                            &part.falling,
                            &part.rising,
                            &layer_fields,
                            &lift_options,
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| (Place::Layer(k), e.into()));
                tick();
                let patches = patches?;
                let holds = if *attempt.holds(k) == Holds::Nothing {
                    LayerHolds::default()
                } else {
                    let overlays: Vec<&LayerOverlay> = parts.iter().map(|p| &p.overlay).collect();
                    holds::judge_holds(slices[k + 1].z, &overlays, &patches)
                };
                let report = report::layer_report(
                    k,
                    &slices[k],
                    &slices[k + 1],
                    &parts,
                    &patches,
                    &plans[k],
                );
                let overlays =
                    keep_overlays.then(|| parts.into_iter().map(|p| p.overlay).collect());
                Ok((patches, report, holds, overlays))
            })
            .collect(),
    )?;
    let broken: Vec<(usize, Vec<[u32; 2]>)> = lifted
        .iter()
        .enumerate()
        .filter(|(_, layer)| !layer.2.broken.is_empty())
        .map(|(k, layer)| (k, layer.2.broken.clone()))
        .collect();
    if !broken.is_empty() {
        return Ok(Built::HoldsBroke(broken));
    }
    let mut patches = Vec::with_capacity(lifted.len());
    let mut layer_reports = Vec::with_capacity(lifted.len());
    let mut overlays = Vec::new();
    let mut held = 0;
    for (parts, report, holds, overlay) in lifted {
        patches.extend(parts);
        layer_reports.push(report);
        held += holds.held;
        overlays.extend(overlay);
    }
    let caps = build_caps(
        &slices,
        &grid,
        &splits,
        options,
        fallback_spacing,
        &lift_options,
    )?;
    tick();
    tick();
    times.lift = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let in_order: Vec<&LayerPatch> = std::iter::once(&caps[0])
        .chain(&patches)
        .chain(std::iter::once(&caps[1]))
        .collect();
    let mut mesh = strata_lift::assemble_in_parallel(&in_order);
    drop(in_order);
    drop(patches);
    let (non_manifold, table) = rayon::join(
        || checks::non_manifold_vertices(&mesh),
        || checks::EdgeTable::new(&mesh),
    );
    let non_manifold_count = non_manifold.len();
    let sheets = strata_lift::separate_sheets_with(&mut mesh, non_manifold, &table);
    // With no vertex split and no edge halved the mesh is unchanged, and until the optimiser
    // runs its topology is the one the table and the non-manifold count describe.
    let unchanged = sheets.vertices_split == 0 && sheets.edge_midpoints == 0;
    let mut reusable = unchanged.then_some((table, non_manifold_count));
    times.assemble = started.elapsed().as_secs_f64();

    let optimiser = match &options.optimise {
        None => None,
        Some(optimise_options) => {
            reusable = None;
            let started = Instant::now();
            let outcome = strata_dihedral::optimise(&mut mesh, optimise_options)
                .map_err(|e| (Place::Object, e.into()))?;
            times.optimise = started.elapsed().as_secs_f64();
            Some(outcome)
        }
    };

    let started = Instant::now();
    // The checks read the mesh in the frame, the restore writes input coordinates into a copy:
    // independent, so they run side by side.
    let mut restored = mesh.clone();
    let ((check, shape), restore) = rayon::join(
        || check_in_parallel(&mesh, reusable, &slices),
        || frame.restore_and_check(input, &mut restored),
    );
    let (coordinates, frame_positions) = restore.map_err(|e| (Place::Object, e))?;
    let mesh = restored;
    times.check = started.elapsed().as_secs_f64();

    let repairs = slices
        .iter()
        .enumerate()
        .flat_map(|(k, s)| s.repairs.iter().map(move |r| report::repair_report(k, r)))
        .collect();
    let mut report = report::object_report(
        &object.name,
        layer_reports,
        &check,
        &shape,
        &caps,
        rounds,
        sheets,
        repairs,
        optimiser,
        times,
    );
    report.coordinates = coordinates;
    report.alignment_dropped = alignment_dropped;
    report.holds.held = held;
    let diagnostics = options.keep_diagnostics.then_some(Diagnostics {
        origin: frame.origin,
        frame_positions,
        grid,
        slices,
        splits,
        layers: overlays,
    });
    Ok(Built::Object(Box::new(ObjectReconstruction {
        name: object.name.clone(),
        mesh,
        report,
        diagnostics,
    })))
}

/// What lift is told by `options`.
fn lift_options(options: &Options) -> LiftOptions {
    LiftOptions {
        green_height: options.green_height,
        lens_width: options.lens_width,
        ..LiftOptions::default()
    }
}

/// The values of `results`, or the error of the lowest index. Parallel work is collected into a
/// `Vec` first and then through this: rayon's own `collect` into a `Result` returns whichever
/// error some thread meets first, so the error reported would depend on scheduling.
pub(crate) fn in_index_order<T, E>(results: Vec<Result<T, E>>) -> Result<Vec<T>, E> {
    results.into_iter().collect()
}

/// The object's overlay grid.
fn choose_grid(object: &ContourObject, options: &Options) -> StageResult<Grid> {
    strata_overlay::choose_grid(object, &options.overlay).map_err(|e| (Place::Object, e.into()))
}

/// Chooses the object's grid and normalises every slice onto it (in parallel).
fn normalise_object(
    object: &ContourObject,
    options: &Options,
) -> StageResult<(Grid, Vec<NormalisedSlice>)> {
    normalise_object_on(object, choose_grid(object, options)?, options)
}

/// Normalises every slice of `object` onto `grid` (in parallel).
fn normalise_object_on(
    object: &ContourObject,
    grid: Grid,
    options: &Options,
) -> StageResult<(Grid, Vec<NormalisedSlice>)> {
    let slices = object
        .slices
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            normalise_slice(s, &grid, &options.overlay).map_err(|e| (Place::Slice(k), e.into()))
        })
        .collect();
    Ok((grid, in_index_order(slices)?))
}

/// [`checks::check_mesh`] and the shape figures ([`checks::shape_quality`], with the edges the
/// input forces sharp left out: see [`forced_edges`]), their independent parts run in parallel;
/// `known` is the mesh's edge table and non-manifold vertex count when they are already at hand.
fn check_in_parallel(
    mesh: &strata_core::TriMesh,
    known: Option<(checks::EdgeTable, usize)>,
    slices: &[NormalisedSlice],
) -> (checks::MeshCheck, checks::ShapeQuality) {
    let (table, non_manifold) = match known {
        Some((table, non_manifold)) => (table, non_manifold),
        None => rayon::join(
            || checks::EdgeTable::new(mesh),
            || checks::non_manifold_vertices(mesh).len(),
        ),
    };
    let sharp = sharp_corners(slices);
    let forced = forced_edges(mesh, &sharp);
    let ((edges, shape), faces) = rayon::join(
        || {
            rayon::join(
                || checks::edge_checks(mesh, &table),
                || checks::shape_quality(mesh, &table, &forced),
            )
        },
        || checks::face_checks(mesh),
    );
    (
        checks::combine_checks(mesh, edges, faces, non_manifold),
        shape,
    )
}

/// Contour vertices whose interior angle is below [`SHARP_CORNER`], by (x, y, z) bits: the
/// surface must fold at them.
fn sharp_corners(slices: &[NormalisedSlice]) -> std::collections::HashSet<(u64, u64, u64)> {
    let limit = SHARP_CORNER.to_radians();
    let mut sharp = std::collections::HashSet::new();
    for slice in slices {
        for ring in &slice.rings {
            let n = ring.len();
            for i in 0..n {
                let (p, v, q) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                // The region lies to the left: the interior angle turns from v→q to v→p
                // counter-clockwise.
                let (a, b) = (q - v, p - v);
                let mut angle = a.perp_dot(b).atan2(a.dot(b));
                if angle < 0.0 {
                    angle += std::f64::consts::TAU;
                }
                if angle < limit {
                    sharp.insert((
                        (v.x + 0.0).to_bits(),
                        (v.y + 0.0).to_bits(),
                        (slice.z + 0.0).to_bits(),
                    ));
                }
            }
        }
    }
    sharp
}

/// Contour corners sharper than this (degrees) force the surface to fold sharply there.
const SHARP_CORNER: f64 = 30.0;

/// Which edges the input forces sharp: the rim where a flat cap meets the rest of the surface
/// (an edge at one height with a triangle lying flat at that height beside it), and the edges
/// at a contour corner sharper than [`SHARP_CORNER`].
fn forced_edges<'a>(
    mesh: &'a strata_core::TriMesh,
    sharp: &'a std::collections::HashSet<(u64, u64, u64)>,
) -> impl Fn(u32, u32, u32, u32) -> bool + Sync + 'a {
    move |a, b, t1, t2| {
        let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        let key = |p: strata_core::DVec3| {
            (
                (p.x + 0.0).to_bits(),
                (p.y + 0.0).to_bits(),
                (p.z + 0.0).to_bits(),
            )
        };
        if sharp.contains(&key(pa)) || sharp.contains(&key(pb)) {
            return true;
        }
        let flat_at = |t: u32, z: f64| mesh.corners(t as usize).iter().all(|c| c.z == z);
        pa.z == pb.z && (flat_at(t1, pa.z) || flat_at(t2, pa.z))
    }
}

/// The final overlay of every layer of `object` (after the split fixpoint), as
/// [`reconstruct_object`] triangulates them.
pub(crate) fn layer_overlays(
    object: &ContourObject,
    options: &Options,
) -> StageResult<Vec<Vec<LayerOverlay>>> {
    let (grid, slices) = normalise_object(object, options)?;
    let links = layer_links(object, &slices, &grid, options)?;
    let (layers, ..) = overlay_settled(&slices, &grid, &links, &[], options)?;
    Ok(layers.into_iter().map(|l| l.parts).collect())
}

/// Normalises every slice of `object` (quantising, merging repeated points, resolving
/// self-intersections and overlaps by the even-odd rule) and returns what that repaired.
pub(crate) fn normalisation_repairs(
    object: &ContourObject,
    options: &Options,
) -> StageResult<Vec<RepairReport>> {
    let (_, slices) = normalise_object(object, options)?;
    Ok(slices
        .iter()
        .enumerate()
        .flat_map(|(k, slice)| {
            slice
                .repairs
                .iter()
                .map(move |r| report::repair_report(k, r))
        })
        .collect())
}

/// Normalises every slice and overlays every layer to the split fixpoint, then triangulates
/// layer `k` both ways: T1 (plain CDT) and T2 (STCC) for each of its regions (falling first).
pub(crate) fn inspect_layer(
    object: &ContourObject,
    k: usize,
    options: &Options,
) -> StageResult<crate::LayerInspection> {
    let (grid, slices) = normalise_object(object, options)?;
    let links = layer_links(object, &slices, &grid, options)?;
    let (mut layers, _, _) = overlay_to_fixpoint(&slices, &grid, &links, &[], options)?;
    let parts = layers.swap_remove(k).parts;
    let overlay = merge_parts(parts);
    let regions: Vec<&ColouredPolygon> = overlay.falling.iter().chain(&overlay.rising).collect();
    let stcc_error = |i: usize, source| {
        (
            Place::Layer(k),
            StageError::Stcc {
                region: format!("{i}"),
                source,
            },
        )
    };
    let t1 = regions
        .iter()
        .enumerate()
        .map(|(i, r)| strata_stcc::triangulate_plain(r).map_err(|e| stcc_error(i, e)))
        .collect::<StageResult<Vec<_>>>()?;
    let t2 = regions
        .iter()
        .enumerate()
        .map(|(i, r)| {
            strata_stcc::triangulate_region(r, &options.stcc).map_err(|e| stcc_error(i, e))
        })
        .collect::<StageResult<Vec<_>>>()?;
    Ok(crate::LayerInspection {
        z_lower: slices[k].z,
        z_upper: slices[k + 1].z,
        overlay,
        t1,
        t2,
    })
}

/// Overlays every layer until neighbouring layers agree on the split points of the slice they
/// share: a slice's contour must be split at the junctions of the layer below *and* of the layer
/// above, or the mesh would have T-junctions. Round 1 overlays with no extra splits and plans
/// each layer's alignment from that plain overlay (the plan then stays fixed); each later round
/// re-overlays only the layers whose slices gained splits, with the union of both neighbours'
/// splits. Returns the final overlays, the split points of every slice (where they lie on the
/// slice, whatever frame a layer was overlaid in), and the rounds.
/// [`overlay_to_fixpoint`], and, when aligned layers keep adding split points to each other
/// (a shifted contour running within rounding of its neighbour's, each layer's crossings cutting
/// the other's segments anew), the same without alignment, which settles as the plain overlay
/// always has; the last value says whether alignment was dropped.
#[allow(clippy::type_complexity)]
fn overlay_settled(
    slices: &[NormalisedSlice],
    grid: &Grid,
    links: &[LayerLinks],
    holds: &[Holds],
    options: &Options,
) -> StageResult<(Vec<LayerOverlays>, Vec<Vec<SplitPoint>>, usize, bool)> {
    match overlay_to_fixpoint(slices, grid, links, holds, options) {
        Err((_, StageError::SplitsDidNotSettle { .. })) if options.align.enabled => {
            let mut plain = options.clone();
            plain.align.enabled = false;
            let (layers, splits, rounds) = overlay_to_fixpoint(slices, grid, links, holds, &plain)?;
            Ok((layers, splits, rounds, true))
        }
        settled => settled.map(|(layers, splits, rounds)| (layers, splits, rounds, false)),
    }
}

fn overlay_to_fixpoint(
    slices: &[NormalisedSlice],
    grid: &Grid,
    links: &[LayerLinks],
    holds: &[Holds],
    options: &Options,
) -> StageResult<(Vec<LayerOverlays>, Vec<Vec<SplitPoint>>, usize)> {
    let layer_count = slices.len().saturating_sub(1);
    let mut splits: Vec<Vec<SplitPoint>> = vec![Vec::new(); slices.len()];
    let mut layers: Vec<Option<LayerOverlays>> = (0..layer_count).map(|_| None).collect();
    let mut dirty = vec![true; layer_count];
    // The split sets (lower, upper) each layer was last overlaid with.
    let mut used: Vec<[Vec<SplitPoint>; 2]> = vec![[Vec::new(), Vec::new()]; layer_count];
    let mut shared_segments: Vec<Option<SegmentIndex>> = vec![None; slices.len()];
    for round in 1..=options.max_split_rounds {
        let recomputed: Vec<(usize, LayerOverlays)> = in_index_order(
            (0..layer_count)
                .into_par_iter()
                .filter(|&k| dirty[k])
                .map(|k| {
                    let plan = layers[k].as_ref().map(|l| &l.plan);
                    let layer_holds = holds.get(k).unwrap_or(&Holds::All);
                    let layer = LayerInputs {
                        links: &links[k],
                        holds: layer_holds,
                    };
                    overlay_one_layer(slices, k, grid, &splits, plan, &layer, options)
                        .map(|o| (k, o))
                        .map_err(|e| (Place::Layer(k), e.into()))
                })
                .collect(),
        )?;
        for (k, overlay) in recomputed {
            used[k] = [splits[k].clone(), splits[k + 1].clone()];
            layers[k] = Some(overlay);
        }
        // The split set each slice needs now: the union of what both neighbouring layers report,
        // closed under shared segments.
        let mut wanted: Vec<Vec<SplitPoint>> = (0..slices.len())
            .map(|s| {
                let mut wanted: Vec<SplitPoint> = Vec::new();
                if s > 0
                    && let Some(below) = &layers[s - 1]
                {
                    wanted.extend(below.slice_splits(Side::Upper));
                }
                if let Some(Some(above)) = layers.get(s) {
                    wanted.extend(above.slice_splits(Side::Lower));
                }
                wanted
            })
            .collect();
        share_splits_of_common_segments(slices, &mut shared_segments, &mut wanted);
        // A layer is overlaid again only if a slice of it now wants a split point that is
        // neither one it was overlaid with nor one it found itself: inserting a point where the
        // layer already splits the segment changes nothing (in round 1 every layer finds its
        // own junctions, which its neighbours then want too; without this every layer with a
        // junction would be overlaid twice).
        for (k, d) in dirty.iter_mut().enumerate() {
            let Some(layer) = &layers[k] else {
                *d = true;
                continue;
            };
            *d = !covers(&wanted[k], &used[k][0], &layer.slice_splits(Side::Lower))
                || !covers(
                    &wanted[k + 1],
                    &used[k][1],
                    &layer.slice_splits(Side::Upper),
                );
        }
        for (slice_splits, wanted) in splits.iter_mut().zip(wanted) {
            *slice_splits = wanted;
        }
        if !dirty.iter().any(|&d| d) {
            let layers = layers.into_iter().flatten().collect();
            return Ok((layers, splits, round));
        }
    }
    Err((
        Place::Object,
        StageError::SplitsDidNotSettle {
            rounds: options.max_split_rounds,
        },
    ))
}

/// Overlays layer `k` with the slices' current split points: by `plan` when the layer was
/// planned already, otherwise plain, planning its alignment from that plain overlay (and
/// overlaying its parts when the plan shifts any).
fn overlay_one_layer(
    slices: &[NormalisedSlice],
    k: usize,
    grid: &Grid,
    splits: &[Vec<SplitPoint>],
    plan: Option<&AlignmentPlan>,
    LayerInputs { links, holds }: &LayerInputs<'_>,
    options: &Options,
) -> Result<LayerOverlays, strata_overlay::OverlayError> {
    let (lower, upper) = (&slices[k], &slices[k + 1]);
    let parts_of = |plan: &AlignmentPlan| {
        plan.parts
            .iter()
            .map(|part| {
                strata_overlay::overlay_part(
                    lower,
                    upper,
                    grid,
                    [&splits[k], &splits[k + 1]],
                    part,
                    &options.align,
                    holds,
                    &options.overlay,
                )
            })
            .collect::<Result<Vec<_>, _>>()
    };
    let plain = || {
        overlay_layer(
            lower,
            upper,
            grid,
            &splits[k],
            &splits[k + 1],
            &options.overlay,
        )
    };
    match plan {
        Some(plan) if !plan.is_plain() => Ok(LayerOverlays {
            parts: parts_of(plan)?,
            plan: plan.clone(),
        }),
        Some(plan) => Ok(LayerOverlays {
            parts: vec![plain()?],
            plan: plan.clone(),
        }),
        None => {
            let overlay = plain()?;
            let plan = strata_overlay::plan_alignment(
                lower,
                upper,
                &overlay,
                grid,
                [&links.forced, &links.forbidden],
                &options.align,
            );
            let parts = if plan.is_plain() {
                vec![overlay]
            } else {
                parts_of(&plan)?
            };
            Ok(LayerOverlays { parts, plan })
        }
    }
}

/// What the caller says about one layer: the connections it forces or forbids, and the upper
/// vertices its aligned parts may hold.
struct LayerInputs<'a> {
    links: &'a LayerLinks,
    holds: &'a Holds,
}

/// The connections of one layer the caller forces or forbids, as (lower ring, upper ring) of
/// the normalised slices.
#[derive(Debug, Clone, Default)]
pub(crate) struct LayerLinks {
    forced: Vec<[u32; 2]>,
    forbidden: Vec<[u32; 2]>,
}

/// The caller's connections for `object`, per layer, on its normalised rings (a contour
/// number names every normalised ring it became). A connection that names a slice or contour
/// the object does not have, or slices that are not neighbours, is an input error.
fn layer_links(
    object: &ContourObject,
    slices: &[NormalisedSlice],
    grid: &Grid,
    options: &Options,
) -> StageResult<Vec<LayerLinks>> {
    let mut links = vec![LayerLinks::default(); slices.len().saturating_sub(1)];
    let mine: Vec<&strata_core::Connection> = options
        .connections
        .iter()
        .filter(|c| c.object.as_deref().is_none_or(|name| name == object.name))
        .collect();
    if mine.is_empty() {
        return Ok(links);
    }
    let sources: Vec<Vec<Option<usize>>> = object
        .slices
        .iter()
        .zip(slices)
        .map(|(input, normalised)| strata_overlay::ring_sources(input, normalised, grid))
        .collect();
    for c in mine {
        let bad = |problem: &str| {
            (
                Place::Object,
                StageError::Connection {
                    lower: c.lower,
                    upper: c.upper,
                    problem: problem.to_owned(),
                },
            )
        };
        let [ls, lc] = c.lower;
        let [us, uc] = c.upper;
        if us != ls + 1 {
            return Err(bad(
                "the upper contour must be on the slice right above the lower one",
            ));
        }
        if us >= slices.len() {
            return Err(bad(&format!("the object has {} slices", slices.len())));
        }
        for (s, contour) in [(ls, lc), (us, uc)] {
            if contour >= object.slices[s].rings.len() {
                return Err(bad(&format!(
                    "slice {s} has {} contours",
                    object.slices[s].rings.len()
                )));
            }
        }
        let rings_of = |s: usize, contour: usize| -> Vec<u32> {
            sources[s]
                .iter()
                .enumerate()
                .filter(|(_, source)| **source == Some(contour))
                .map(|(r, _)| r as u32)
                .collect()
        };
        let pairs = rings_of(ls, lc)
            .into_iter()
            .flat_map(|l| rings_of(us, uc).into_iter().map(move |u| [l, u]));
        let layer = &mut links[ls];
        if c.connect {
            layer.forced.extend(pairs);
        } else {
            layer.forbidden.extend(pairs);
        }
    }
    Ok(links)
}

/// The parts of one layer as one overlay, for drawing (each part stays in its own frame).
fn merge_parts(parts: Vec<LayerOverlay>) -> LayerOverlay {
    let mut merged = LayerOverlay::default();
    for part in parts {
        merged.falling.extend(part.falling);
        merged.rising.extend(part.rising);
        merged.walls.extend(part.walls);
        merged.junctions.extend(part.junctions);
        merged.lower_splits.extend(part.lower_splits);
        merged.upper_splits.extend(part.upper_splits);
    }
    merged
}

/// A slice's segments by their endpoints (exact grid positions, in either direction).
type SegmentIndex = HashMap<[u64; 4], SegmentRef>;

fn segment_key(a: DVec2, b: DVec2) -> [u64; 4] {
    let bits = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
    let (a, b) = (bits(a), bits(b));
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    [lo.0, lo.1, hi.0, hi.1]
}

fn segment_index(slice: &NormalisedSlice) -> SegmentIndex {
    let mut index = HashMap::with_capacity(slice.vertex_count());
    for (r, ring) in slice.rings.iter().enumerate() {
        for i in 0..ring.len() {
            let segment = SegmentRef {
                ring: r as u32,
                segment: i as u32,
            };
            let (a, b) = slice.segment(segment);
            index.entry(segment_key(a, b)).or_insert(segment);
        }
    }
    index
}

/// Where two neighbouring slices share a segment (the same two grid endpoints), a split of it
/// in one slice must split it in the other at the same grid point. A split point is a grid
/// point, so it may lie a fraction of a step off its segment; the slice it was not given would
/// keep the straight segment, and the two would bound a sliver a few rounding steps wide that
/// no triangulation can fill exactly. Adds those splits, transitively along runs of shared
/// segments, and canonicalises every set. `indices` caches each slice's segment index.
fn share_splits_of_common_segments(
    slices: &[NormalisedSlice],
    indices: &mut [Option<SegmentIndex>],
    wanted: &mut [Vec<SplitPoint>],
) {
    for set in wanted.iter_mut() {
        canonicalise(set);
    }
    loop {
        let mut added = false;
        for s in 0..slices.len() {
            for t in [s.wrapping_sub(1), s + 1] {
                if t >= slices.len() || wanted[s].is_empty() {
                    continue;
                }
                let index = indices[t].get_or_insert_with(|| segment_index(&slices[t]));
                let new: Vec<SplitPoint> = wanted[s]
                    .iter()
                    .filter_map(|split| {
                        let (a, b) = slices[s].segment(split.segment);
                        index.get(&segment_key(a, b)).map(|&segment| SplitPoint {
                            segment,
                            position: split.position,
                        })
                    })
                    .collect();
                let before = wanted[t].len();
                wanted[t].extend(new);
                canonicalise(&mut wanted[t]);
                added |= wanted[t].len() != before;
            }
        }
        if !added {
            return;
        }
    }
}

/// Sorts split points by segment and position and removes duplicates, so that split sets can be
/// compared exactly.
fn canonicalise(splits: &mut Vec<SplitPoint>) {
    splits.sort_by_key(split_key);
    splits.dedup_by_key(|s| split_key(s));
}

/// A split point's identity: its segment and exact position (`+ 0.0` makes -0 and 0 one key).
fn split_key(s: &SplitPoint) -> (SegmentRef, u64, u64) {
    (
        s.segment,
        (s.position.x + 0.0).to_bits(),
        (s.position.y + 0.0).to_bits(),
    )
}

/// Whether every split point of `wanted` is in `used` or in `found`.
fn covers(wanted: &[SplitPoint], used: &[SplitPoint], found: &[SplitPoint]) -> bool {
    // Most often nothing changed: both are canonical, so compare them in order first.
    if wanted.len() == used.len()
        && wanted
            .iter()
            .zip(used)
            .all(|(a, b)| split_key(a) == split_key(b))
    {
        return true;
    }
    let known: std::collections::HashSet<_> = used.iter().chain(found).map(split_key).collect();
    wanted.iter().all(|w| known.contains(&split_key(w)))
}

/// Triangulates every region of one layer part `dz` thick, but for the thin lenses lift zips
/// without a triangulation (they get an empty one).
fn triangulate_layer(
    overlay: LayerOverlay,
    dz: f64,
    options: &Options,
) -> Result<TriangulatedLayer, StageError> {
    let lift = lift_options(options);
    let run = |regions: &[ColouredPolygon], kind: &str| -> Result<Vec<_>, StageError> {
        in_index_order(
            regions
                .par_iter()
                .enumerate()
                .map(|(i, region)| {
                    if strata_lift::zips(region, dz, &lift) {
                        return Ok(RegionTriangulation::default());
                    }
                    strata_stcc::triangulate_region(region, &options.stcc).map_err(|source| {
                        StageError::Stcc {
                            region: format!("{kind} {i}"),
                            source,
                        }
                    })
                })
                .collect(),
        )
    };
    let falling = run(&overlay.falling, "falling")?;
    let rising = run(&overlay.rising, "rising")?;
    Ok(TriangulatedLayer {
        overlay,
        falling,
        rising,
    })
}

/// The bottom and top caps (flat or tents). An object of one slice always gets tents, since two
/// flat caps at one height would enclose nothing.
fn build_caps(
    slices: &[NormalisedSlice],
    grid: &Grid,
    splits: &[Vec<SplitPoint>],
    options: &Options,
    fallback_spacing: Option<f64>,
    lift_options: &LiftOptions,
) -> StageResult<[LayerPatch; 2]> {
    let last = slices.len() - 1;
    let caps = if last == 0 { Caps::Tent } else { options.caps };
    let spacing_below = if last > 0 {
        Some(slices[1].z - slices[0].z)
    } else {
        fallback_spacing
    };
    let spacing_above = if last > 0 {
        Some(slices[last].z - slices[last - 1].z)
    } else {
        fallback_spacing
    };
    let cap = |top: bool| -> StageResult<LayerPatch> {
        let place = Place::Cap { top };
        let k = if top { last } else { 0 };
        let slice = &slices[k];
        match caps {
            Caps::Flat => {
                let empty = NormalisedSlice::default();
                let overlay = overlay_layer(slice, &empty, grid, &splits[k], &[], &options.overlay)
                    .map_err(|e| (place, e.into()))?;
                let regions = overlay
                    .falling
                    .iter()
                    .enumerate()
                    .map(|(i, region)| {
                        strata_stcc::triangulate_cap(region, &options.cap_refinement).map_err(
                            |source| {
                                (
                                    place,
                                    StageError::Stcc {
                                        region: format!("cap {i}"),
                                        source,
                                    },
                                )
                            },
                        )
                    })
                    .collect::<StageResult<Vec<_>>>()?;
                strata_lift::lift_flat_cap(k as u32, slice.z, &regions, top)
                    .map_err(|e| (place, e.into()))
            }
            Caps::Tent => {
                let spacing = if top { spacing_above } else { spacing_below }
                    .ok_or((place, StageError::NoThickness))?;
                let empty_z = if top {
                    slice.z + spacing / 2.0
                } else {
                    slice.z - spacing / 2.0
                };
                let empty = NormalisedSlice {
                    z: empty_z,
                    ..NormalisedSlice::default()
                };
                let (lower, upper, lower_splits, upper_splits): (
                    _,
                    _,
                    &[SplitPoint],
                    &[SplitPoint],
                ) = if top {
                    (slice, &empty, &splits[k], &[])
                } else {
                    (&empty, slice, &[], &splits[k])
                };
                let overlay = overlay_layer(
                    lower,
                    upper,
                    grid,
                    lower_splits,
                    upper_splits,
                    &options.overlay,
                )
                .map_err(|e| (place, e.into()))?;
                let layer = triangulate_layer(overlay, upper.z - lower.z, options)
                    .map_err(|e| (place, e))?;
                let spec = LayerSpec {
                    z_lower: lower.z,
                    z_upper: upper.z,
                    lower_slice: top.then_some(k as u32),
                    upper_slice: (!top).then_some(k as u32),
                };
                strata_lift::lift_layer(
                    &spec,
                    &layer.overlay,
                    &layer.falling,
                    &layer.rising,
                    &strata_lift::LayerFields::default(),
                    lift_options,
                )
                .map_err(|e| (place, e.into()))
            }
        }
    };
    let (bottom, top) = rayon::join(|| cap(false), || cap(true));
    Ok([bottom?, top?])
}
