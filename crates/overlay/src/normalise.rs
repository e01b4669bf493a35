//! Step 1: one slice onto the grid, as a valid even-odd region, with every repair reported.

use std::collections::BTreeSet;

use i_overlay::core::edge_overlay::InputEdge;
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay::ShapeType;
use i_overlay::core::overlay_rule::OverlayRule;
use strata_core::{Grid, NormalisedSlice, Repair, RepairKind, Slice};

use crate::engine::{
    MAX_TAGGED_EDGES, Prov, RawPolygon, Records, RingEdge, edge_overlay, simple_polygons,
};
use crate::grid::{GridMap, IPoint, KeyMap, key, near_segment};
use crate::{OverlayError, OverlayOptions};

/// Normalises one slice onto `grid` (step 1 of the pipeline).
///
/// Every point is snapped to the nearest grid point; consecutive points that land on the same grid
/// point are merged and zero-width spikes (a vertex where the ring turns straight back) are removed;
/// a ring left with fewer than three points vanishes. The remaining rings are overlaid with the
/// even-odd rule, which resolves self-intersections, overlapping and touching rings and nesting
/// (a ring inside a hole is an island), whatever the orientation in the file. Crossing points
/// become new vertices (snapped to the grid); every other surviving input vertex is kept, including
/// collinear ones. A segment that passes within two grid steps of another vertex of the slice is
/// routed through that vertex and the rings are overlaid again, so that no later overlay can snap
/// the contour into touching itself away from a vertex; so is the longer edge of a near-spike (two
/// edges of a vertex meeting at so small an angle that they stay within two grid steps of each
/// other far from it, the shorter one ending within 32 grid steps of the longer), routed
/// through the shorter edge's end, which removes the spike. Outer rings come out counter-clockwise
/// and holes clockwise, each ring simple and starting at its smallest vertex (by x, then y);
/// rings may touch each other at vertices.
///
/// Every change is reported in [`NormalisedSlice::repairs`], sorted by input ring.
pub fn normalise_slice(
    slice: &Slice,
    grid: &Grid,
    options: &OverlayOptions,
) -> Result<NormalisedSlice, OverlayError> {
    options.validate()?;
    let map = GridMap::new(grid)?;
    let mut repairs: BTreeSet<(usize, RepairKey)> = BTreeSet::new();
    let mut report = |key: RepairKey| {
        repairs.insert((key.ring(), key));
    };

    // Clean each ring on the grid.
    let mut kept: Vec<(usize, Vec<IPoint>)> = Vec::new();
    for (ring, r) in slice.rings.iter().enumerate() {
        let mut points = Vec::with_capacity(r.points.len());
        for (point, p) in r.points.iter().enumerate() {
            if !p.is_finite() {
                return Err(OverlayError::NonFinite {
                    slice: None,
                    z: slice.z,
                    ring,
                    point,
                });
            }
            let q = map.snap(*p).ok_or(OverlayError::OutsideGrid {
                z: slice.z,
                ring,
                point,
            })?;
            points.push(q);
        }
        let merged = merge_repeated(&mut points);
        if merged > 0 {
            report(RepairKey::Merged(ring, merged));
        }
        let spikes = remove_spikes(&mut points);
        if spikes > 0 {
            report(RepairKey::Spikes(ring, spikes));
        }
        if points.len() < 3 {
            report(RepairKey::Vanished(ring));
        } else {
            kept.push((ring, points));
        }
    }

    // The even-odd overlay of all rings; each edge is tagged with its index in `edge_ring`.
    let total: usize = kept.iter().map(|(_, p)| p.len()).sum();
    if total > MAX_TAGGED_EDGES {
        return Err(OverlayError::TooManyEdges { edges: total });
    }
    let mut edges: Vec<(IPoint, IPoint, usize)> = Vec::with_capacity(total);
    for (ring, points) in &kept {
        let n = points.len();
        edges.extend((0..n).map(|i| (points[i], points[(i + 1) % n], *ring)));
    }
    let (mut polygons, mut edge_ring, records) = even_odd(&edges)?;
    // The contacts between rings that the overlay found (touch routing below reports its own).
    let mut contacts: Vec<(u64, usize)> = kept
        .iter()
        .flat_map(|(ring, points)| points.iter().map(move |p| (key(*p), *ring)))
        .collect();
    let first_ring_of = |prov: Prov| prov.tag(0).map(|(edge, _)| edge_ring[edge as usize]);
    contacts.extend(
        records
            .splits
            .iter()
            .filter_map(|s| first_ring_of(s.prov).map(|ring| (key(s.p), ring))),
    );
    contacts.sort_unstable();
    let mut pairs: BTreeSet<(usize, usize)> = records
        .merges
        .iter()
        .filter_map(|(a, b)| Some(ordered(first_ring_of(*a)?, first_ring_of(*b)?)))
        .collect();
    for group in contacts.chunk_by(|a, b| a.0 == b.0) {
        for (i, a) in group.iter().enumerate() {
            for b in &group[i + 1..] {
                pairs.insert(ordered(a.1, b.1));
            }
        }
    }
    for (a, b) in pairs {
        report(if a == b {
            RepairKey::SelfIntersection(a)
        } else {
            RepairKey::Overlap(a, b)
        });
    }

    // A vertex a grid step or two from a segment of its own slice (a sliver, a contour that
    // nearly touches itself) may be snapped onto that segment when the layer overlay adds the
    // neighbouring slice's crossings, which would make the contour touch itself where it has no
    // vertex. Route such segments through the vertex here, once for every layer, and overlay
    // again: the touch becomes a pinch at a vertex (or the even-odd rule removes the sliver).
    for _ in 0..MAX_TOUCH_ROUNDS {
        let rings: Vec<&Vec<RingEdge>> = polygons
            .iter()
            .flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
            .collect();
        let points: Vec<Vec<IPoint>> = rings
            .iter()
            .map(|r| r.iter().map(|e| e.a).collect())
            .collect();
        let mut touches = near_touches(&points, TOUCH_REACH);
        touches.extend(near_spikes(&points));
        if touches.is_empty() {
            break;
        }
        // Every output edge comes from a tagged input edge; 0 is never used.
        let input_ring = |r: usize, i: usize| {
            rings[r][i]
                .prov
                .tag(0)
                .map_or(0, |(edge, _)| edge_ring[edge as usize])
        };
        let mut through: KeyMap<(u32, u32), Vec<(i128, IPoint)>> = KeyMap::default();
        for touch in &touches {
            let (a, b) = (
                input_ring(touch.vertex.0, touch.vertex.1),
                input_ring(touch.segment.0, touch.segment.1),
            );
            report(if a == b {
                RepairKey::SelfIntersection(a)
            } else {
                RepairKey::Overlap(a.min(b), a.max(b))
            });
            through
                .entry((touch.segment.0 as u32, touch.segment.1 as u32))
                .or_default()
                .push((touch.along, touch.point));
        }
        edges.clear();
        for (r, ring) in points.iter().enumerate() {
            let n = ring.len();
            for i in 0..n {
                let id = input_ring(r, i);
                let mut a = ring[i];
                if let Some(splits) = through.get_mut(&(r as u32, i as u32)) {
                    splits.sort_unstable_by_key(|&(along, p)| (along, key(p)));
                    splits.dedup_by_key(|&mut (_, p)| key(p));
                    for &(_, p) in splits.iter() {
                        edges.push((a, p, id));
                        a = p;
                    }
                }
                edges.push((a, ring[(i + 1) % n], id));
            }
        }
        if edges.len() > MAX_TAGGED_EDGES {
            return Err(OverlayError::TooManyEdges { edges: edges.len() });
        }
        (polygons, edge_ring, _) = even_odd(&edges)?;
    }

    // Which input ring each output edge came from, and the contacts between rings.
    let ring_of = |prov: Prov| prov.tag(0).map(|(edge, _)| edge_ring[edge as usize]);
    let mut surviving: BTreeSet<usize> = BTreeSet::new();
    let mut rings = Vec::new();
    for polygon in &polygons {
        for ring in std::iter::once(&polygon.outer).chain(&polygon.holes) {
            surviving.extend(ring.iter().filter_map(|e| ring_of(e.prov)));
            // Start each ring at its smallest (x, y) vertex: a canonical form for snapshots.
            let start = (0..ring.len()).min_by_key(|&i| key(ring[i].a)).unwrap_or(0);
            let (tail, head) = ring.split_at(start);
            rings.push(head.iter().chain(tail).map(|e| map.position(e.a)).collect());
        }
    }
    for (ring, _) in &kept {
        if !surviving.contains(ring) {
            report(RepairKey::Vanished(*ring));
        }
    }
    Ok(NormalisedSlice {
        z: slice.z,
        rings,
        repairs: repairs
            .into_iter()
            .map(|(_, key)| key.into_repair())
            .collect(),
    })
}

/// How many times normalisation routes segments through nearby vertices and overlays again.
const MAX_TOUCH_ROUNDS: usize = 4;
/// Distance, in grid steps, within which a vertex pulls a segment of its own slice through
/// itself: i_overlay's snap radius in its first three rounds (squared radius 1, 2, 4).
const TOUCH_REACH: i128 = 2;

/// Width, in grid steps, up to which a near-spike is closed: the layer's largest reach when it
/// routes a segment through a vertex after a snapping conflict (`REROUTE_REACH` doubled on each of
/// its retries).
const SPIKE_WIDTH: i128 = 32;
/// Distance from its tip, in grid steps, beyond which the two edges of a spike must not stay
/// within [`TOUCH_REACH`] of each other: the layer's largest reach around a conflict
/// (`CONFLICT_REACH` doubled on each retry), within which it can route the other slice through
/// the tip.
const SPIKE_REACH: i128 = 128;

/// The near-spikes of `rings`: a vertex whose two edges meet at so small an angle that they stay
/// within [`TOUCH_REACH`] of each other farther than [`SPIKE_REACH`] from it, while the shorter
/// edge's far end lies within [`SPIKE_WIDTH`] of the longer edge. A neighbouring slice crossing
/// both edges there would be rounded onto one grid point of both, far from any vertex the layer
/// could route it through; routing the longer edge through the shorter one's end instead makes the
/// spike's two sides coincide, and the even-odd rule removes it. Each as a [`Touch`] of that end
/// and the longer edge. The test is exact: with `w` the end's distance from the longer edge and
/// `l` the shorter edge's length, the edges are `TOUCH_REACH` apart at `TOUCH_REACH · l / w` from
/// the tip.
fn near_spikes(rings: &[Vec<IPoint>]) -> Vec<Touch> {
    let mut out = Vec::new();
    for (r, ring) in rings.iter().enumerate() {
        let n = ring.len();
        if n < 3 {
            continue;
        }
        for i in 0..n {
            let (before, after) = ((i + n - 1) % n, (i + 1) % n);
            let (a, p, b) = (ring[before], ring[i], ring[after]);
            let length2 = |u: IPoint, v: IPoint| {
                let (dx, dy) = (i128::from(u.x - v.x), i128::from(u.y - v.y));
                dx * dx + dy * dy
            };
            let (pa, pb) = (length2(p, a), length2(p, b));
            // The shorter edge's far end, and the longer edge as the segment (start, end, index).
            let (end, vertex, (s, e, segment), short2, long2) = if pa <= pb {
                (a, before, (p, b, i), pa, pb)
            } else {
                (b, after, (a, p, before), pb, pa)
            };
            let Some((along, off)) = near_segment(s, e, end, SPIKE_WIDTH) else {
                continue;
            };
            // w · SPIKE_REACH ≤ TOUCH_REACH · l, with w = |off| / √long2, squared.
            let lhs = off * off * SPIKE_REACH * SPIKE_REACH;
            let rhs = (TOUCH_REACH * TOUCH_REACH)
                .saturating_mul(short2)
                .saturating_mul(long2);
            if lhs <= rhs {
                out.push(Touch {
                    vertex: (r, vertex),
                    segment: (r, segment),
                    point: end,
                    along,
                });
            }
        }
    }
    out
}

/// The even-odd overlay of `edges` (each with its input ring): the simple polygons, the input
/// ring of each tag, and the overlay's records of splits and merges.
fn even_odd(
    edges: &[(IPoint, IPoint, usize)],
) -> Result<(Vec<RawPolygon>, Vec<usize>, Records), OverlayError> {
    let mut edge_ring: Vec<usize> = Vec::with_capacity(edges.len());
    let mut overlay = edge_overlay(edges.len());
    for &(a, b, ring) in edges {
        let tag = edge_ring.len() as u32;
        edge_ring.push(ring);
        overlay.add_edge(
            InputEdge {
                a,
                b,
                data: Prov::of(0, tag),
            },
            ShapeType::Subject,
        );
    }
    let shapes = if edges.is_empty() {
        Vec::new()
    } else {
        overlay.build_vector_shapes(OverlayRule::Subject, FillRule::EvenOdd)
    };
    let records = overlay.into_data_store();
    Ok((simple_polygons(shapes, &|_| 0)?, edge_ring, records))
}

/// A vertex within reach of a segment of the same slice that does not end at it.
struct Touch {
    /// (ring, index) of the vertex.
    vertex: (usize, usize),
    /// (ring, index of its first vertex) of the segment.
    segment: (usize, usize),
    point: IPoint,
    /// Where along the segment (the dot product with its direction), to order several.
    along: i128,
}

/// Every vertex of `rings` within `reach` grid steps of a segment of `rings` that it is not an
/// end of, with its projection strictly inside the segment. Candidates come from a uniform
/// bucket grid of vertices, visited along each segment; the test itself is exact.
fn near_touches(rings: &[Vec<IPoint>], reach: i128) -> Vec<Touch> {
    let segments = || {
        rings.iter().enumerate().flat_map(|(r, ring)| {
            (0..ring.len()).map(move |i| (r, i, ring[i], ring[(i + 1) % ring.len()]))
        })
    };
    let count: usize = rings.iter().map(Vec::len).sum();
    if count == 0 {
        return Vec::new();
    }
    let length = |a: IPoint, b: IPoint| {
        (f64::from(b.x) - f64::from(a.x)).hypot(f64::from(b.y) - f64::from(a.y))
    };
    let total: f64 = segments().map(|(_, _, a, b)| length(a, b)).sum();
    // About one segment length per bucket; at least four reaches, so that a point within reach
    // of a sample lies in the sample's bucket or a neighbour.
    let cell = (total / count as f64).max(4.0 * reach as f64).ceil();
    let bucket = |x: f64, y: f64| ((x / cell).floor() as i64, (y / cell).floor() as i64);
    let mut buckets: KeyMap<(i64, i64), Vec<(usize, usize)>> = KeyMap::default();
    for (r, ring) in rings.iter().enumerate() {
        for (i, p) in ring.iter().enumerate() {
            buckets
                .entry(bucket(f64::from(p.x), f64::from(p.y)))
                .or_default()
                .push((r, i));
        }
    }
    let mut touches = Vec::new();
    let mut candidates: Vec<(usize, usize)> = Vec::new();
    let reach_f = reach as f64;
    for (r, i, a, b) in segments() {
        candidates.clear();
        let (ax, ay, bx, by) = (
            f64::from(a.x),
            f64::from(a.y),
            f64::from(b.x),
            f64::from(b.y),
        );
        // The buckets under the segment's bounding box grown by the reach hold every vertex
        // within reach. A short segment (most: a bucket is about one mean segment long) covers
        // a few distinct buckets, so nothing is found twice; a long one is walked in samples
        // instead, whose 3 × 3 neighbourhoods overlap, so its candidates are deduplicated.
        let (lo_x, lo_y) = bucket(ax.min(bx) - reach_f, ay.min(by) - reach_f);
        let (hi_x, hi_y) = bucket(ax.max(bx) + reach_f, ay.max(by) + reach_f);
        if (hi_x - lo_x + 1) * (hi_y - lo_y + 1) <= 9 {
            for cx in lo_x..=hi_x {
                for cy in lo_y..=hi_y {
                    if let Some(found) = buckets.get(&(cx, cy)) {
                        candidates.extend_from_slice(found);
                    }
                }
            }
        } else {
            let samples = (length(a, b) / cell).ceil() as usize + 1;
            for k in 0..=samples {
                let t = k as f64 / samples as f64;
                let (cx, cy) = bucket(ax + t * (bx - ax), ay + t * (by - ay));
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        if let Some(found) = buckets.get(&(cx + dx, cy + dy)) {
                            candidates.extend_from_slice(found);
                        }
                    }
                }
            }
            candidates.sort_unstable();
            candidates.dedup();
        }
        for &(vr, vi) in &candidates {
            let v = rings[vr][vi];
            if let Some((along, _)) = near_segment(a, b, v, reach) {
                touches.push(Touch {
                    vertex: (vr, vi),
                    segment: (r, i),
                    point: v,
                    along,
                });
            }
        }
    }
    touches
}

fn ordered(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// A repair; repairs are reported sorted by ring, then in this order of kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum RepairKey {
    Merged(usize, usize),
    Spikes(usize, usize),
    SelfIntersection(usize),
    Overlap(usize, usize),
    Vanished(usize),
}

impl RepairKey {
    fn ring(self) -> usize {
        match self {
            RepairKey::Merged(r, _)
            | RepairKey::Spikes(r, _)
            | RepairKey::SelfIntersection(r)
            | RepairKey::Overlap(r, _)
            | RepairKey::Vanished(r) => r,
        }
    }

    fn into_repair(self) -> Repair {
        let kind = match self {
            RepairKey::Merged(_, removed) => RepairKind::MergedRepeatedPoints { removed },
            RepairKey::Spikes(_, removed) => RepairKind::RemovedSpikes { removed },
            RepairKey::SelfIntersection(_) => RepairKind::ResolvedSelfIntersection,
            RepairKey::Overlap(_, other) => RepairKind::ResolvedRingOverlap { other },
            RepairKey::Vanished(_) => RepairKind::Vanished,
        };
        Repair {
            ring: Some(self.ring()),
            kind,
        }
    }
}

/// Removes consecutive equal points (also across the closing edge); returns how many.
fn merge_repeated(points: &mut Vec<IPoint>) -> usize {
    let before = points.len();
    points.dedup();
    while points.len() > 1 && points.first() == points.last() {
        points.pop();
    }
    before - points.len()
}

/// True when `p` is the tip of a zero-width spike: `a → p → b` runs along one line and turns back.
fn is_spike(a: IPoint, p: IPoint, b: IPoint) -> bool {
    let (ux, uy) = (i128::from(p.x - a.x), i128::from(p.y - a.y));
    let (vx, vy) = (i128::from(b.x - p.x), i128::from(b.y - p.y));
    ux * vy - uy * vx == 0 && ux * vx + uy * vy < 0
}

/// Removes zero-width spikes, repeatedly (removing one can expose another, or make two points
/// equal, which is merged too); returns how many points were removed. Linear time.
fn remove_spikes(points: &mut Vec<IPoint>) -> usize {
    let before = points.len();
    let mut out: Vec<IPoint> = Vec::with_capacity(before);
    for &p in points.iter() {
        out.push(p);
        loop {
            let n = out.len();
            if n >= 2 && out[n - 1] == out[n - 2] {
                out.pop();
            } else if n >= 3 && is_spike(out[n - 3], out[n - 2], out[n - 1]) {
                out.remove(n - 2);
            } else {
                break;
            }
        }
    }
    // Close the ring: spikes may sit at the seam, at either end.
    let mut start = 0;
    loop {
        let n = out.len() - start;
        if n < 3 {
            break;
        }
        let (first, second) = (out[start], out[start + 1]);
        let (last, before_last) = (out[out.len() - 1], out[out.len() - 2]);
        if last == first || is_spike(before_last, last, first) {
            out.pop();
        } else if is_spike(last, first, second) {
            start += 1;
        } else {
            break;
        }
    }
    out.drain(..start);
    if out.len() < 3 {
        out.clear();
    }
    *points = out;
    before - points.len()
}

/// Which input ring each ring of `normalised` (the normalisation of `input` on `grid`) comes
/// from: the input ring most of its vertices were snapped from (the first such ring on a tie),
/// or `None` for a ring none of whose vertices is an input vertex (one the even-odd rule made
/// of crossings alone). So a user's contour number names the normalised rings it became.
pub fn ring_sources(
    input: &Slice,
    normalised: &NormalisedSlice,
    grid: &Grid,
) -> Vec<Option<usize>> {
    let Ok(map) = GridMap::new(grid) else {
        return vec![None; normalised.rings.len()];
    };
    let mut from: std::collections::HashMap<(u64, u64), usize> = Default::default();
    for (r, ring) in input.rings.iter().enumerate() {
        for &p in &ring.points {
            if let Some(q) = map.snap(p) {
                let at = map.position(q);
                from.entry(((at.x + 0.0).to_bits(), (at.y + 0.0).to_bits()))
                    .or_insert(r);
            }
        }
    }
    normalised
        .rings
        .iter()
        .map(|ring| {
            let mut counts: std::collections::BTreeMap<usize, usize> = Default::default();
            for p in ring {
                if let Some(&r) = from.get(&((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits())) {
                    *counts.entry(r).or_default() += 1;
                }
            }
            counts
                .iter()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
                .map(|(&r, _)| r)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(p: &[[i32; 2]]) -> Vec<IPoint> {
        p.iter().map(|q| IPoint::new(q[0], q[1])).collect()
    }

    #[test]
    fn spikes_are_removed_also_at_the_seam() {
        let mut ring = pts(&[[5, 0], [0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]);
        // (0,0) → (4,0) turns back from (5,0): the ring starts on a spike.
        let removed = remove_spikes(&mut ring);
        assert_eq!(ring, pts(&[[4, 0], [4, 4], [0, 4], [0, 0]]));
        assert_eq!(removed, 2);

        let mut collinear = pts(&[[0, 0], [1, 0], [2, 0], [2, 2], [0, 2]]);
        assert_eq!(remove_spikes(&mut collinear), 0);
        assert_eq!(collinear.len(), 5);

        let mut flat = pts(&[[0, 0], [1, 1], [3, 3], [2, 2]]);
        remove_spikes(&mut flat);
        assert!(flat.is_empty());
    }

    #[test]
    fn repeated_points_merge_across_the_seam() {
        let mut ring = pts(&[[0, 0], [0, 0], [1, 0], [1, 1], [0, 0]]);
        assert_eq!(merge_repeated(&mut ring), 2);
        assert_eq!(ring, pts(&[[0, 0], [1, 0], [1, 1]]));
    }
}
