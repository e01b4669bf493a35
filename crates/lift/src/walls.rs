//! Vertical wall strips where both slices share a contour run with the solid on the same side.

use std::collections::{HashMap, HashSet};

use glam::DVec2;
use strata_core::{BoundaryVertex, ContourPoint, LayerOverlay, SplitPoint, WallPiece};

use crate::{LayerSpec, LiftError, PatchBuilder};

fn bits(p: DVec2) -> (u64, u64) {
    ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits())
}

/// A point of a wall run and on which refined contours it lies.
#[derive(Debug, Clone, Copy)]
struct RunPoint {
    vertex: BoundaryVertex,
    on_lower: bool,
    on_upper: bool,
}

/// Builds the wall triangles of one layer.
///
/// Wall pieces are chained into runs (end of one piece = start of the next). Along a run the
/// lower and upper contours coincide, but each has its own refined points (vertices and split
/// points); a point of both is *common*. Between consecutive common points the strip is
/// triangulated as a zipper in run order, so every lower contour piece gets exactly one wall
/// triangle below it and every upper piece one above it, and neighbouring strips share the
/// vertical edge at their common point.
pub(crate) fn lift_walls(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    overlay: &LayerOverlay,
    row_height: f64,
) -> Result<(), LiftError> {
    if overlay.walls.is_empty() {
        return Ok(());
    }
    let (Some(lower_slice), Some(upper_slice)) = (spec.lower_slice, spec.upper_slice) else {
        return Err(LiftError::WallOnEmptySlice);
    };
    let split_set = |splits: &[SplitPoint]| -> HashSet<(u64, u64)> {
        splits.iter().map(|s| bits(s.position)).collect()
    };
    let lower_splits = split_set(&overlay.lower_splits);
    let upper_splits = split_set(&overlay.upper_splits);
    let on = |place: Option<ContourPoint>, splits: &HashSet<(u64, u64)>, p: DVec2| match place {
        Some(ContourPoint::Vertex { .. }) => true,
        Some(ContourPoint::OnSegment(_)) => splits.contains(&bits(p)),
        None => false,
    };
    let classify = |v: &BoundaryVertex| RunPoint {
        vertex: *v,
        on_lower: on(v.lower, &lower_splits, v.position),
        on_upper: on(v.upper, &upper_splits, v.position),
    };
    let runs = chain_runs(&overlay.walls, classify)?;
    let columns = row_columns(builder, spec, (overlay, &runs), row_height);
    for run in &runs {
        zip_run(builder, spec, (lower_slice, upper_slice), run, &columns)?;
    }
    Ok(())
}

/// The Steiner points that cut the vertical edges of closed walls into rows, by the common
/// point at the foot of the edge (from the bottom up, without the edge's ends).
///
/// A wall whose runs close into a loop (the two slices' contours coincide along a whole ring,
/// in the layer's aligned frame: a tube that runs straight through the slices, or tilted and
/// aligned) stands between contours whose edges may be far shorter than the wall is tall (an
/// oblique tube's rung is a slice spacing over the cosine of its tilt): its plain zipper is a
/// band of needles. Every vertical edge of such a loop is cut into the same number of rows,
/// enough that a row is at most `row_height` times as tall as the loop's median contour edge
/// (at most [`MAX_WALL_ROWS`]), and each run is zipped row by row. Only loops are cut: an edge
/// at the end of an open wall is shared with a roof or a junction's vertical triangle, which
/// would have to be cut at the same points, and so is an edge of a loop where another contour
/// touches it (a region of the layer has a vertex there): such loops are left whole too. The
/// rows' points divide each edge evenly in the aligned frame and are sheared back like every
/// Steiner point, so the wall stays vertical in that frame (an upper vertex the aligned overlay
/// holds on a lower one is on the edge's line there).
fn row_columns(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    (overlay, runs): (&LayerOverlay, &[Vec<RunPoint>]),
    row_height: f64,
) -> HashMap<(u64, u64), Vec<u32>> {
    let mut columns = HashMap::new();
    if row_height <= 0.0 {
        return columns;
    }
    let key = |p: &RunPoint| bits(p.vertex.position);
    let mut starting: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
    let mut ending: HashMap<(u64, u64), usize> = HashMap::new();
    for (i, run) in runs.iter().enumerate() {
        starting.entry(key(&run[0])).or_default().push(i);
        *ending.entry(key(&run[run.len() - 1])).or_default() += 1;
    }
    let shift = builder.upper_shift;
    let dz = spec.z_upper - spec.z_lower;
    let rung = shift.extend(dz).length();
    let mut visited = vec![false; runs.len()];
    let mut region_points: Option<HashSet<(u64, u64)>> = None;
    for first in 0..runs.len() {
        if visited[first] {
            continue;
        }
        // Follow the runs end to start; a loop is a walk back to the first run through common
        // points where exactly one run starts and one ends.
        let mut walk = vec![first];
        let closed = loop {
            let here = *walk.last().unwrap_or(&first);
            visited[here] = true;
            let end = key(&runs[here][runs[here].len() - 1]);
            let (Some(next), Some(1)) = (starting.get(&end), ending.get(&end)) else {
                break false;
            };
            let [next] = next[..] else { break false };
            if next == first {
                break true;
            }
            if visited[next] {
                break false;
            }
            walk.push(next);
        };
        if !closed {
            continue;
        }
        // A region of the layer with a vertex on the loop (another contour touching the
        // wall's there) holds that vertical edge too, in a junction's vertical triangle: the
        // loop is left whole.
        let touched = region_points.get_or_insert_with(|| {
            overlay
                .falling
                .iter()
                .chain(&overlay.rising)
                .flat_map(|region| region.rings())
                .flat_map(|ring| ring.vertices.iter().map(|v| bits(v.position)))
                .collect::<HashSet<_>>()
        });
        if walk.iter().any(|&r| touched.contains(&key(&runs[r][0]))) {
            continue;
        }
        let mut edges: Vec<f64> = walk
            .iter()
            .flat_map(|&r| runs[r].windows(2))
            .map(|w| w[0].vertex.position.distance(w[1].vertex.position))
            .filter(|&e| e > 0.0)
            .collect();
        if edges.is_empty() {
            continue;
        }
        let middle = edges.len() / 2;
        let (_, &mut median, _) = edges.select_nth_unstable_by(middle, f64::total_cmp);
        let rows = (rung / (row_height * median)).ceil();
        let rows = if rows.is_finite() {
            (rows as usize).clamp(1, MAX_WALL_ROWS)
        } else {
            1
        };
        if rows == 1 {
            continue;
        }
        for &r in &walk {
            // On the edge's line in the aligned frame, sheared like every Steiner point: an
            // upper vertex the aligned overlay holds on this lower one lies on that line there
            // (its place in space, where the input has it, is off it by the hold).
            let foot = runs[r][0].vertex.position;
            let points = (1..rows)
                .map(|m| {
                    let t = m as f64 / rows as f64;
                    builder.steiner_vertex((foot + t * shift).extend(spec.z_lower + t * dz))
                })
                .collect();
            columns.insert(key(&runs[r][0]), points);
        }
    }
    columns
}

/// The most rows a closed wall is cut into: contours whose edges are far shorter than the slice
/// spacing keep some needles rather than a wall of unbounded size.
const MAX_WALL_ROWS: usize = 8;

/// The triangles between two rows of a wall, both listed in run order with the solid to their
/// left, `lower` below `upper`: a zipper that advances on the row whose next diagonal is
/// shorter in space, each triangle facing out of the solid like the plain wall's.
fn zip_rows(builder: &mut PatchBuilder, lower: &[u32], upper: &[u32]) {
    let at = |b: &PatchBuilder, v: u32| b.patch.vertices[v as usize].position;
    let (mut a, mut b) = (0, 0);
    while a + 1 < lower.len() || b + 1 < upper.len() {
        let advance_lower = match (a + 1 < lower.len(), b + 1 < upper.len()) {
            (true, true) => {
                let across_lower = at(builder, lower[a + 1]).distance(at(builder, upper[b]));
                let across_upper = at(builder, lower[a]).distance(at(builder, upper[b + 1]));
                across_lower <= across_upper
            }
            (can_lower, _) => can_lower,
        };
        if advance_lower {
            builder
                .patch
                .triangles
                .push([lower[a], lower[a + 1], upper[b]]);
            a += 1;
        } else {
            builder
                .patch
                .triangles
                .push([lower[a], upper[b + 1], upper[b]]);
            b += 1;
        }
    }
}

/// Chains pieces into runs from one common point (a point of both refined contours) to the next.
/// Runs are only chained through points of one contour, where no two pieces can start (a point
/// where the region touches itself is a vertex of both contours, hence common), so every run is
/// simple; at common points runs simply end, which also handles pinches where several pieces
/// meet.
fn chain_runs(
    pieces: &[WallPiece],
    classify: impl Fn(&BoundaryVertex) -> RunPoint,
) -> Result<Vec<Vec<RunPoint>>, LiftError> {
    let is_common = |p: &RunPoint| p.on_lower && p.on_upper;
    let mut by_start: HashMap<(u64, u64), usize> = HashMap::new();
    for (i, piece) in pieces.iter().enumerate() {
        let start = classify(&piece.start);
        if !is_common(&start) && by_start.insert(bits(piece.start.position), i).is_some() {
            return Err(LiftError::WallBranches {
                x: piece.start.position.x,
                y: piece.start.position.y,
            });
        }
    }
    let mut used = vec![false; pieces.len()];
    let mut runs = Vec::new();
    for first in 0..pieces.len() {
        let start = classify(&pieces[first].start);
        if !is_common(&start) {
            continue;
        }
        let mut run = vec![start];
        let mut i = first;
        loop {
            used[i] = true;
            let end = classify(&pieces[i].end);
            run.push(end);
            if is_common(&end) {
                break;
            }
            match by_start.get(&bits(pieces[i].end.position)) {
                Some(&next) if !used[next] => i = next,
                _ => {
                    return Err(LiftError::WallEndNotShared {
                        x: pieces[i].end.position.x,
                        y: pieces[i].end.position.y,
                    });
                }
            }
        }
        runs.push(run);
    }
    if let Some(i) = used.iter().position(|&u| !u) {
        // A closed loop of pieces with no common point: the contours would coincide along a
        // whole ring without sharing a single refined point, which cannot happen for rings
        // with corners.
        return Err(LiftError::WallEndNotShared {
            x: pieces[i].start.position.x,
            y: pieces[i].start.position.y,
        });
    }
    Ok(runs)
}

fn zip_run(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    (lower_slice, upper_slice): (u32, u32),
    sequence: &[RunPoint],
    columns: &HashMap<(u64, u64), Vec<u32>>,
) -> Result<(), LiftError> {
    let not_shared = |p: &RunPoint| LiftError::WallEndNotShared {
        x: p.vertex.position.x,
        y: p.vertex.position.y,
    };
    // `on_lower` / `on_upper` are only true when the place on that contour is set, so the
    // `None` arm is unreachable; it reports the point rather than panicking.
    let bottom_vertex = |b: &mut PatchBuilder, p: &RunPoint| match p.vertex.lower {
        Some(place) => Ok(b.contour_vertex(lower_slice, spec.z_lower, place, p.vertex.position)),
        None => Err(not_shared(p)),
    };
    let top_vertex = |b: &mut PatchBuilder, p: &RunPoint| match p.vertex.upper {
        Some(place) => {
            let at = b.upper_world(p.vertex.upper, p.vertex.position);
            Ok(b.contour_vertex(upper_slice, spec.z_upper, place, at))
        }
        None => Err(not_shared(p)),
    };
    let before = builder.patch.triangles.len();
    let (first, last) = (&sequence[0], &sequence[sequence.len() - 1]);
    if let (Some(left), Some(right)) = (
        columns.get(&bits(first.vertex.position)),
        columns.get(&bits(last.vertex.position)),
    ) {
        // A run of a wall cut into rows: its lower contour points, the rows' two points on
        // its end edges, its upper contour points, zipped row by row.
        let mut rows: Vec<Vec<u32>> = Vec::with_capacity(left.len() + 2);
        let mut bottom = Vec::new();
        let mut top = Vec::new();
        for p in sequence {
            if p.on_lower {
                bottom.push(bottom_vertex(builder, p)?);
            }
            if p.on_upper {
                top.push(top_vertex(builder, p)?);
            }
        }
        rows.push(bottom);
        rows.extend(left.iter().zip(right).map(|(&l, &r)| vec![l, r]));
        rows.push(top);
        for pair in rows.windows(2) {
            zip_rows(builder, &pair[0], &pair[1]);
        }
        builder.patch.quality.wall_triangles += builder.patch.triangles.len() - before;
        return Ok(());
    }
    let mut cb = bottom_vertex(builder, first)?;
    let mut ct = top_vertex(builder, first)?;
    for p in &sequence[1..] {
        // Solid to the left of the run: (bottom, next bottom, top) and (bottom, next top, top)
        // face to the right, out of the solid.
        if p.on_lower {
            let nb = bottom_vertex(builder, p)?;
            builder.patch.triangles.push([cb, nb, ct]);
            cb = nb;
        }
        if p.on_upper {
            let nt = top_vertex(builder, p)?;
            builder.patch.triangles.push([cb, nt, ct]);
            ct = nt;
        }
    }
    builder.patch.quality.wall_triangles += builder.patch.triangles.len() - before;
    Ok(())
}
