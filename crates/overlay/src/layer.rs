//! Step 2: the overlay of one layer — falling and rising regions, walls, junctions and splits.

use i_overlay::core::edge_overlay::InputEdge;
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay::ShapeType;
use i_overlay::core::overlay_rule::OverlayRule;
use strata_core::{
    BoundaryEdge, BoundaryVertex, Colour, ColouredPolygon, ColouredRing, ContourPoint, DVec2, Grid,
    LayerOverlay, NormalisedSlice, SegmentRef, Side, SplitPoint, WallPiece,
};

use crate::engine::{
    MAX_TAGGED_EDGES, ORDINARY, Prov, RawPolygon, Records, RingEdge, assemble, edge_overlay,
    link_rings, simple_polygons,
};
use crate::grid::{GridMap, IPoint, KeyMap, key, near_segment, point_of_key};
use crate::{OverlayError, OverlayOptions, SliceProblem, SplitProblem};

const SIDES: [Side; 2] = [Side::Lower, Side::Upper];
const LOWER: usize = 0;
const UPPER: usize = 1;

/// Overlays one layer (step 2 of the pipeline): `lower` is the slice below (Blue), `upper` the
/// slice above (Red), both normalised on `grid`.
///
/// `lower_extra_splits` and `upper_extra_splits` are points at which the neighbouring layers split
/// this layer's contours (grid points, possibly a grid step or so off their segment); they are
/// inserted as vertices into their segments (in order of their exact projection onto the segment)
/// before overlaying, and returned again in the splits. Extras equal to an endpoint of their
/// segment, and repeated extras, are ignored.
///
/// See the crate documentation for what each part of the result means and the invariants
/// [`check_layer_overlay`](crate::check_layer_overlay) verifies.
pub fn overlay_layer(
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    grid: &Grid,
    lower_extra_splits: &[SplitPoint],
    upper_extra_splits: &[SplitPoint],
    options: &OverlayOptions,
) -> Result<LayerOverlay, OverlayError> {
    options.validate()?;
    let map = GridMap::new(grid)?;
    let mut extras = [lower_extra_splits.to_vec(), upper_extra_splits.to_vec()];
    let mut attempts = 0;
    loop {
        let sides = [
            Prepared::new(Side::Lower, lower, &extras[LOWER], &map)?,
            Prepared::new(Side::Upper, upper, &extras[UPPER], &map)?,
        ];
        let conflict = match attempt(&sides, &map) {
            Ok(overlay) => return Ok(overlay),
            Err(Failure::Error(e)) => return Err(e),
            Err(Failure::Conflict(conflict)) => conflict,
        };
        // Each retry reaches twice as far: i_overlay's snap radius grows with its iterations.
        // When nothing is within reach, the next reach is tried on the same conflict.
        let added = loop {
            let added = route_through_vertices(&sides, &conflict, 1 << attempts, &map);
            attempts += 1;
            if !added.is_empty() || attempts > MAX_REROUTES {
                break added;
            }
        };
        if added.is_empty() {
            return Err(OverlayError::SnapConflict {
                side: SIDES[conflict.slot],
                position: map.position(conflict.positions[0]),
            });
        }
        for (slot, split) in added {
            extras[slot].push(split);
        }
    }
}

/// How many times a layer is re-run after routing segments through nearby vertices.
const MAX_REROUTES: u32 = 4;

/// Why an attempt failed.
enum Failure {
    Error(OverlayError),
    Conflict(Conflict),
}

/// Snapping made the contour of `slot` touch itself near `positions` (never empty).
struct Conflict {
    slot: usize,
    positions: Vec<IPoint>,
    /// Per slot, the normalised segments (flat indices) involved: the pieces of `slot`'s contour
    /// that were brought together, and the other slice's segments cut at `positions`.
    segments: [Vec<u32>; 2],
}

impl Conflict {
    /// The conflict of `slot` at `positions` between its `segments`, with the segments of the
    /// other slice that the overlay cut at one of `positions`.
    fn new(
        sides: &[Prepared; 2],
        records: &Records,
        slot: usize,
        positions: Vec<IPoint>,
        mut segments: Vec<u32>,
    ) -> Self {
        let other = 1 - slot;
        let mut crossing: Vec<u32> = records
            .splits
            .iter()
            .filter(|r| positions.contains(&r.p))
            .filter_map(|r| r.prov.tag(other))
            .map(|(t, _)| sides[other].subedges[t as usize].segment)
            .collect();
        for list in [&mut segments, &mut crossing] {
            list.sort_unstable();
            list.dedup();
        }
        let mut both = [Vec::new(), Vec::new()];
        both[slot] = segments;
        both[other] = crossing;
        Conflict {
            slot,
            positions,
            segments: both,
        }
    }
}

impl From<OverlayError> for Failure {
    fn from(e: OverlayError) -> Self {
        Failure::Error(e)
    }
}

/// Distance (in grid steps, at the first retry) within which a vertex near a snapping conflict
/// pulls the other slice's segments through itself.
const REROUTE_REACH: i128 = 2;
/// Distance (in grid steps, at the first retry) from a conflict within which vertices count.
const CONFLICT_REACH: i128 = 8;

/// The repair of a snapping conflict. When a segment of one slice passes within a grid step or
/// two of a vertex of the other (typically the rounded crossing of two segments, and a segment of
/// the other slice through the exact crossing), rounding its crossings can pull two pieces of the
/// vertex's own contour onto one grid point. Routing the passing segment exactly through the
/// vertex (an extra split, reported like any other) makes those crossings exact.
///
/// The vertices considered are those near the conflict's positions and the ends (and extra
/// splits) of the segments involved: where two pieces of a contour meet at a vertex at a very
/// small angle (a sliver's tip, a shallow rounded crossing), a segment of the other slice passing
/// within a grid step of that vertex crosses both pieces far from it — about a grid step divided
/// by the angle — and that is where their rounded crossings coincide. Returns the new extra
/// splits, each as (slot, split).
fn route_through_vertices(
    sides: &[Prepared; 2],
    conflict: &Conflict,
    scale: i128,
    map: &GridMap,
) -> Vec<(usize, SplitPoint)> {
    let (conflict_reach, reroute_reach) = (CONFLICT_REACH * scale, REROUTE_REACH * scale);
    let near = |p: IPoint, q: IPoint, reach: i128| {
        let (dx, dy) = (i128::from(p.x - q.x), i128::from(p.y - q.y));
        dx * dx + dy * dy <= reach * reach
    };
    let positions = &conflict.positions;
    let mut added = Vec::new();
    for (slot, side) in sides.iter().enumerate() {
        let involved = &conflict.segments[slot];
        let mut vertices: Vec<IPoint> = side
            .points
            .iter()
            .chain(side.extras.iter().map(|(_, p)| p))
            .filter(|v| positions.iter().any(|c| near(**v, *c, conflict_reach)))
            .copied()
            .collect();
        for &s in involved {
            vertices.push(side.points[s as usize]);
            vertices.push(side.points[side.next(s) as usize]);
            vertices.extend(
                side.extras
                    .iter()
                    .filter(|(es, _)| *es == s)
                    .map(|(_, p)| *p),
            );
        }
        vertices.sort_unstable_by_key(|v| key(*v));
        vertices.dedup();
        let other = &sides[1 - slot];
        for &v in &vertices {
            for e in &other.subedges {
                // A vertex exactly on the segment already splits it at a crossing.
                if let Some((_, off)) = near_segment(e.a, e.b, v, reroute_reach)
                    && off != 0
                {
                    let split = SplitPoint {
                        segment: other.segment_ref(e.segment),
                        position: map.position(v),
                    };
                    let known = other.extras.iter().any(|&(s, p)| s == e.segment && p == v);
                    if !known && !added.contains(&(1 - slot, split)) {
                        added.push((1 - slot, split));
                    }
                }
            }
        }
    }
    added
}

/// One run of the layer overlay on prepared slices.
fn attempt(sides: &[Prepared; 2], map: &GridMap) -> Result<LayerOverlay, Failure> {
    // The full overlay: cuts every segment, extracts the falling regions.
    let total = sides[LOWER].subedges.len() + sides[UPPER].subedges.len();
    let mut overlay = edge_overlay(total);
    for (slot, side) in sides.iter().enumerate() {
        let shape_type = [ShapeType::Subject, ShapeType::Clip][slot];
        for (t, e) in side.subedges.iter().enumerate() {
            overlay.add_edge(
                InputEdge {
                    a: e.a,
                    b: e.b,
                    data: Prov::of(slot, t as u32),
                },
                shape_type,
            );
        }
    }
    let falling_shapes = if total == 0 {
        Vec::new()
    } else {
        overlay.build_vector_shapes(OverlayRule::Difference, FillRule::EvenOdd)
    };
    let records = overlay.into_data_store();
    for (a, b) in &records.merges {
        for slot in [LOWER, UPPER] {
            if let (Some((t1, _)), Some((t2, _))) = (a.tag(slot), b.tag(slot)) {
                // Two pieces of one contour coincide: somewhere on both subedges.
                let side = &sides[slot];
                let segments = vec![
                    side.subedges[t1 as usize].segment,
                    side.subedges[t2 as usize].segment,
                ];
                let positions = common_points(side, &records, slot, t1, t2);
                return Err(Failure::Conflict(Conflict::new(
                    sides, &records, slot, positions, segments,
                )));
            }
        }
    }

    let chains = [
        Chains::build(&sides[LOWER], LOWER, &records)?,
        Chains::build(&sides[UPPER], UPPER, &records)?,
    ];
    let table = Table::build(sides, &records)?;
    // Only points on both contours and pinches can repeat within a region's boundary walk; they
    // are labelled by their table entry (or PINCH), everything else is ORDINARY.
    let pinches = !sides[LOWER].pinches.is_empty() || !sides[UPPER].pinches.is_empty();
    let special = |p: IPoint| {
        if let Some(i) = table.position(p) {
            return i;
        }
        let k = key(p);
        if pinches && sides.iter().any(|s| s.pinches.contains_key(&k)) {
            PINCH
        } else {
            ORDINARY
        }
    };
    let mut builder = Builder {
        sides,
        chains: &chains,
        table: &table,
        map,
        state: [
            vec![PieceState::Unused; chains[LOWER].piece_count()],
            vec![PieceState::Unused; chains[UPPER].piece_count()],
        ],
        shared_opposite: Vec::new(),
        split_keys: [KeyMap::default(), KeyMap::default()],
    };

    // A cut inside a segment of both slices that is an extra of neither is a crossing (even if
    // the pieces on either side then coincide and become walls): it splits both.
    for entry in &table.entries {
        if entry.extra == [false, false]
            && entry
                .places
                .iter()
                .all(|p| matches!(p, Some(ContourPoint::OnSegment(_))))
        {
            for keys in &mut builder.split_keys {
                keys.insert(key(entry.point), ());
            }
        }
    }

    let falling_raw = simple_polygons(falling_shapes, &special)?;
    for polygon in &falling_raw {
        for ring in std::iter::once(&polygon.outer).chain(&polygon.holes) {
            builder.mark_falling(ring)?;
        }
    }
    let falling = builder.colour_polygons(&falling_raw, LOWER)?;

    let (rising_edges, walls) = builder.classify_rest()?;
    let rising_raw = rising_polygons(rising_edges, &special)?;
    let rising = builder.colour_polygons(&rising_raw, UPPER)?;

    let lower_splits = builder.splits(LOWER);
    let upper_splits = builder.splits(UPPER);
    let junctions = table
        .entries
        .iter()
        .filter(|e| e.places.iter().all(Option::is_some))
        .map(|e| table.vertex(e, map))
        .collect();
    Ok(LayerOverlay {
        falling,
        rising,
        walls,
        junctions,
        lower_splits,
        upper_splits,
        shift: DVec2::ZERO,
        moved_upper: Vec::new(),
    })
}

/// Where two subedges of one slice may coincide: the points at which either was cut, and the
/// endpoints they share.
fn common_points(side: &Prepared, records: &Records, slot: usize, t1: u32, t2: u32) -> Vec<IPoint> {
    let (e1, e2) = (side.subedges[t1 as usize], side.subedges[t2 as usize]);
    let mut points: Vec<IPoint> = [e1.a, e1.b]
        .into_iter()
        .filter(|p| *p == e2.a || *p == e2.b)
        .collect();
    points.extend(records.splits.iter().filter_map(|r| {
        let (t, _) = r.prov.tag(slot)?;
        (t == t1 || t == t2).then_some(r.p)
    }));
    if points.is_empty() {
        points.push(e1.a);
    }
    points
}

/// Links the rising pieces (already cut) into rings and sorts them into polygons. When hole
/// assignment by bounding boxes would be expensive (many outer rings overlapping many holes),
/// i_overlay's own sweep does it instead (a second, small overlay that splits nothing).
fn rising_polygons(
    edges: Vec<(IPoint, IPoint, Prov)>,
    special: &dyn Fn(IPoint) -> u32,
) -> Result<Vec<RawPolygon>, OverlayError> {
    let budget = HOLE_BUDGET_PER_EDGE * edges.len() + 1024;
    rising_polygons_within(edges, special, budget)
}

fn rising_polygons_within(
    edges: Vec<(IPoint, IPoint, Prov)>,
    special: &dyn Fn(IPoint) -> u32,
    budget: usize,
) -> Result<Vec<RawPolygon>, OverlayError> {
    if edges.is_empty() {
        return Ok(Vec::new());
    }
    let rings = link_rings(&edges, special)?;
    if let Some(polygons) = assemble(rings, budget)? {
        return Ok(polygons);
    }
    let mut overlay = edge_overlay(edges.len());
    for (a, b, data) in edges {
        overlay.add_edge(InputEdge { a, b, data }, ShapeType::Subject);
    }
    let shapes = overlay.build_vector_shapes(OverlayRule::Subject, FillRule::EvenOdd);
    let records = overlay.into_data_store();
    if !records.splits.is_empty() || !records.merges.is_empty() {
        return Err(OverlayError::Internal(
            "the rising pieces were cut or merged again".into(),
        ));
    }
    simple_polygons(shapes, special)
}

/// Edge visits per rising edge that hole assignment by bounding boxes may spend before the
/// sweep takes over.
const HOLE_BUDGET_PER_EDGE: usize = 8;

/// Label of a pinch vertex that is not in the junction table.
const PINCH: u32 = u32::MAX - 1;

/// One input edge of the overlay: a piece of a normalised segment between two consecutive
/// points of (vertices ∪ extra splits), in the contour's direction.
#[derive(Debug, Clone, Copy)]
struct Subedge {
    a: IPoint,
    b: IPoint,
    /// Flat index of the normalised segment (= flat index of its start vertex).
    segment: u32,
}

/// A normalised slice in grid integers, with the look-ups the overlay needs.
struct Prepared<'a> {
    side: Side,
    slice: &'a NormalisedSlice,
    /// All vertices, ring after ring.
    points: Vec<IPoint>,
    /// Flat index of each ring's first vertex, and the total at the end.
    ring_start: Vec<u32>,
    /// Every vertex position → the flat index of its first occurrence.
    first: KeyMap<u64, u32>,
    /// Positions that occur more than once (pinches) → first occurrence.
    pinches: KeyMap<u64, u32>,
    subedges: Vec<Subedge>,
    /// First subedge of each segment, and the total at the end.
    segment_subedges: Vec<u32>,
    /// The extra splits in use, as `(segment, point)`, in order along each segment.
    extras: Vec<(u32, IPoint)>,
}

impl<'a> Prepared<'a> {
    fn new(
        side: Side,
        slice: &'a NormalisedSlice,
        extras: &[SplitPoint],
        map: &GridMap,
    ) -> Result<Self, OverlayError> {
        let invalid = |ring: usize, vertex: usize, problem| OverlayError::InvalidSlice {
            side,
            z: slice.z,
            ring,
            vertex,
            problem,
        };
        let mut points = Vec::with_capacity(slice.vertex_count());
        let mut ring_start = Vec::with_capacity(slice.rings.len() + 1);
        for (r, ring) in slice.rings.iter().enumerate() {
            if ring.len() < 3 {
                return Err(invalid(r, 0, SliceProblem::TooFewVertices));
            }
            ring_start.push(points.len() as u32);
            for (v, p) in ring.iter().enumerate() {
                let q = map
                    .exact(*p)
                    .ok_or_else(|| invalid(r, v, SliceProblem::NotOnGrid))?;
                points.push(q);
            }
            let first = ring_start[r] as usize;
            let this = &points[first..];
            for v in 0..this.len() {
                if this[v] == this[(v + 1) % this.len()] {
                    return Err(invalid(r, v, SliceProblem::RepeatedVertex));
                }
            }
        }
        if points.len() > MAX_TAGGED_EDGES {
            return Err(OverlayError::TooManyEdges {
                edges: points.len(),
            });
        }
        ring_start.push(points.len() as u32);

        let mut first: KeyMap<u64, u32> = KeyMap::default();
        first.reserve(points.len());
        let mut pinches = KeyMap::default();
        for (i, p) in points.iter().enumerate() {
            let k = key(*p);
            if let Some(&earlier) = first.get(&k) {
                pinches.entry(k).or_insert(earlier);
            } else {
                first.insert(k, i as u32);
            }
        }

        let mut prepared = Prepared {
            side,
            slice,
            points,
            ring_start,
            first,
            pinches,
            subedges: Vec::new(),
            segment_subedges: Vec::new(),
            extras: Vec::new(),
        };
        prepared.insert_extras(extras, map)?;
        Ok(prepared)
    }

    /// Validates the extra splits, orders them along their segments and builds the subedges.
    fn insert_extras(&mut self, extras: &[SplitPoint], map: &GridMap) -> Result<(), OverlayError> {
        let mut located: Vec<(u32, i128, u64, IPoint)> = Vec::with_capacity(extras.len());
        for (index, split) in extras.iter().enumerate() {
            let invalid = |problem| OverlayError::InvalidSplit {
                side: self.side,
                index,
                problem,
            };
            let SegmentRef { ring, segment } = split.segment;
            let ring_len = self.slice.rings.get(ring as usize).map_or(0, Vec::len);
            if segment as usize >= ring_len {
                return Err(invalid(SplitProblem::UnknownSegment));
            }
            let p = map
                .exact(split.position)
                .ok_or_else(|| invalid(SplitProblem::NotOnGrid))?;
            let s = self.ring_start[ring as usize] + segment;
            let (a, b) = (self.points[s as usize], self.points[self.next(s) as usize]);
            if p == a || p == b {
                continue;
            }
            let along = i128::from(p.x - a.x) * i128::from(b.x - a.x)
                + i128::from(p.y - a.y) * i128::from(b.y - a.y);
            located.push((s, along, key(p), p));
        }
        located.sort_unstable_by_key(|&(s, along, k, _)| (s, along, k));
        located.dedup_by_key(|&mut (s, _, k, _)| (s, k));
        self.extras = located.iter().map(|&(s, _, _, p)| (s, p)).collect();

        let n = self.points.len();
        if n + self.extras.len() > MAX_TAGGED_EDGES {
            return Err(OverlayError::TooManyEdges {
                edges: n + self.extras.len(),
            });
        }
        self.subedges = Vec::with_capacity(n + self.extras.len());
        self.segment_subedges = Vec::with_capacity(n + 1);
        let mut extra = self.extras.iter().peekable();
        for s in 0..n as u32 {
            self.segment_subedges.push(self.subedges.len() as u32);
            let mut a = self.points[s as usize];
            while let Some(&(_, p)) = extra.next_if(|(es, _)| *es == s) {
                self.subedges.push(Subedge {
                    a,
                    b: p,
                    segment: s,
                });
                a = p;
            }
            let b = self.points[self.next(s) as usize];
            self.subedges.push(Subedge { a, b, segment: s });
        }
        self.segment_subedges.push(self.subedges.len() as u32);
        Ok(())
    }

    /// The flat index of the vertex after `flat` in its ring.
    #[inline]
    fn next(&self, flat: u32) -> u32 {
        let r = self.ring_of(flat);
        if flat + 1 == self.ring_start[r + 1] {
            self.ring_start[r]
        } else {
            flat + 1
        }
    }

    #[inline]
    fn ring_of(&self, flat: u32) -> usize {
        self.ring_start.partition_point(|&start| start <= flat) - 1
    }

    /// The first occurrence of the vertex at flat index `flat`.
    #[inline]
    fn canonical(&self, flat: u32) -> u32 {
        if self.pinches.is_empty() {
            return flat;
        }
        self.pinches
            .get(&key(self.points[flat as usize]))
            .copied()
            .unwrap_or(flat)
    }

    /// The vertex (first occurrence) at key `k`, if any.
    #[inline]
    fn vertex_at(&self, k: u64) -> Option<u32> {
        self.first.get(&k).copied()
    }

    fn vertex_point(&self, flat: u32) -> ContourPoint {
        let flat = self.canonical(flat);
        let r = self.ring_of(flat);
        ContourPoint::Vertex {
            ring: r as u32,
            vertex: flat - self.ring_start[r],
        }
    }

    fn segment_ref(&self, flat: u32) -> SegmentRef {
        let r = self.ring_of(flat);
        SegmentRef {
            ring: r as u32,
            segment: flat - self.ring_start[r],
        }
    }

    /// The place of `p`, an endpoint of the segment of subedge `t` that is not in the table (so a
    /// normalised vertex).
    fn endpoint_place(&self, t: u32, p: IPoint) -> Result<ContourPoint, OverlayError> {
        let s = self.subedges[t as usize].segment;
        if self.points[s as usize] == p {
            Ok(self.vertex_point(s))
        } else {
            let next = self.next(s);
            if self.points[next as usize] == p {
                Ok(self.vertex_point(next))
            } else {
                Err(OverlayError::Internal(format!(
                    "{:?} point ({}, {}) lies inside a segment but was never recorded as a cut",
                    self.side, p.x, p.y
                )))
            }
        }
    }
}

/// How each subedge was cut: the points strictly inside it, in order from its start.
struct Chains {
    interior: Vec<IPoint>,
    /// Offset of each subedge's interior points, and the total at the end.
    start: Vec<u32>,
    /// `(subedge, key)` → position among that subedge's interior points.
    index: KeyMap<(u32, u64), u32>,
    ends: Vec<(IPoint, IPoint)>,
}

impl Chains {
    /// Replays the split records of `slot` in the order they happened.
    fn build(side: &Prepared, slot: usize, records: &Records) -> Result<Self, OverlayError> {
        let mut cuts: Vec<(u32, usize)> = records
            .splits
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.prov.tag(slot).map(|(t, _)| (t, i)))
            .collect();
        cuts.sort_by_key(|&(t, _)| t); // stable: keeps the order of the records
        let mut chains = Chains {
            interior: Vec::with_capacity(cuts.len()),
            start: Vec::with_capacity(side.subedges.len() + 1),
            index: KeyMap::default(),
            ends: side.subedges.iter().map(|e| (e.a, e.b)).collect(),
        };
        let mut groups = cuts.chunk_by(|a, b| a.0 == b.0).peekable();
        for (t, edge) in side.subedges.iter().enumerate() {
            chains.start.push(chains.interior.len() as u32);
            let Some(group) = groups.next_if(|g| g[0].0 == t as u32) else {
                continue;
            };
            let before = chains.interior.len();
            replay(
                edge.a,
                edge.b,
                group.iter().map(|&(_, i)| &records.splits[i]),
                &mut chains.interior,
            )?;
            for (j, p) in chains.interior[before..].iter().enumerate() {
                chains.index.insert((t as u32, key(*p)), j as u32);
            }
        }
        chains.start.push(chains.interior.len() as u32);
        Ok(chains)
    }

    fn piece_count(&self) -> usize {
        self.interior.len() + self.ends.len()
    }

    /// Id of the first piece of subedge `t`; its pieces are consecutive.
    #[inline]
    fn base(&self, t: u32) -> usize {
        self.start[t as usize] as usize + t as usize
    }

    /// Number of pieces of subedge `t`.
    #[inline]
    fn pieces(&self, t: u32) -> usize {
        (self.start[t as usize + 1] - self.start[t as usize]) as usize + 1
    }

    /// Point `i` of subedge `t`'s chain: 0 is its start, `pieces(t)` its end.
    #[inline]
    fn point(&self, t: u32, i: usize) -> IPoint {
        if i == 0 {
            self.ends[t as usize].0
        } else if i == self.pieces(t) {
            self.ends[t as usize].1
        } else {
            self.interior[self.start[t as usize] as usize + i - 1]
        }
    }

    /// The piece of subedge `t` running (in the contour's direction) from `from` to `to`.
    fn piece(&self, t: u32, from: IPoint, to: IPoint) -> Result<usize, OverlayError> {
        let i = if from == self.ends[t as usize].0 {
            0
        } else {
            match self.index.get(&(t, key(from))) {
                Some(&j) => j as usize + 1,
                None => {
                    return Err(OverlayError::Internal(
                        "an output edge starts at no cut of its segment".into(),
                    ));
                }
            }
        };
        if i >= self.pieces(t) || self.point(t, i + 1) != to {
            return Err(OverlayError::Internal(
                "an output edge is not a piece of its segment".into(),
            ));
        }
        Ok(self.base(t) + i)
    }
}

/// Rebuilds the cut points of the edge `start–end` from its split records (each cuts one current
/// piece `a–b` at `p`), appending them to `out` in order from `start`.
fn replay<'r>(
    start: IPoint,
    end: IPoint,
    records: impl ExactSizeIterator<Item = &'r crate::engine::SplitRecord>,
    out: &mut Vec<IPoint>,
) -> Result<(), OverlayError> {
    if records.len() <= SMALL_CHAIN {
        replay_with(start, end, records, out, &mut SmallAdjacency(Vec::new()))
    } else {
        replay_with(start, end, records, out, &mut KeyMap::default())
    }
}

/// Most segments are cut once or twice: a linear list beats a hash map there.
const SMALL_CHAIN: usize = 16;

/// Neighbours of each point of a chain (`NONE` for an end's missing one).
trait Adjacency {
    fn put(&mut self, k: u64, neighbours: [u64; 2]) -> bool;
    fn neighbours_mut(&mut self, k: u64) -> Option<&mut [u64; 2]>;
}

struct SmallAdjacency(Vec<(u64, [u64; 2])>);

impl Adjacency for SmallAdjacency {
    fn put(&mut self, k: u64, neighbours: [u64; 2]) -> bool {
        if self.0.iter().any(|(x, _)| *x == k) {
            return false;
        }
        self.0.push((k, neighbours));
        true
    }

    fn neighbours_mut(&mut self, k: u64) -> Option<&mut [u64; 2]> {
        self.0.iter_mut().find(|(x, _)| *x == k).map(|(_, n)| n)
    }
}

impl Adjacency for KeyMap<u64, [u64; 2]> {
    fn put(&mut self, k: u64, neighbours: [u64; 2]) -> bool {
        self.insert(k, neighbours).is_none()
    }

    fn neighbours_mut(&mut self, k: u64) -> Option<&mut [u64; 2]> {
        self.get_mut(&k)
    }
}

fn replay_with<'r>(
    start: IPoint,
    end: IPoint,
    records: impl Iterator<Item = &'r crate::engine::SplitRecord>,
    out: &mut Vec<IPoint>,
    neighbours: &mut impl Adjacency,
) -> Result<(), OverlayError> {
    const NONE: u64 = u64::MAX;
    let broken = || OverlayError::Internal("the split records do not chain".into());
    let (ks, ke) = (key(start), key(end));
    neighbours.put(ks, [ke, NONE]);
    neighbours.put(ke, [ks, NONE]);
    let mut count = 0usize;
    for r in records {
        let (ka, kp, kb) = (key(r.a), key(r.p), key(r.b));
        for (from, to) in [(ka, kb), (kb, ka)] {
            let slots = neighbours.neighbours_mut(from).ok_or_else(broken)?;
            let slot = slots.iter_mut().find(|n| **n == to).ok_or_else(broken)?;
            *slot = kp;
        }
        if !neighbours.put(kp, [ka, kb]) {
            return Err(broken());
        }
        count += 1;
    }
    let (mut previous, mut current) = (ks, neighbours.neighbours_mut(ks).ok_or_else(broken)?[0]);
    for _ in 0..count {
        if current == ke {
            break;
        }
        out.push(point_of_key(current));
        let [n0, n1] = *neighbours.neighbours_mut(current).ok_or_else(broken)?;
        let next = if n0 == previous { n1 } else { n0 };
        (previous, current) = (current, next);
    }
    if current != ke {
        return Err(broken());
    }
    Ok(())
}

/// A point on both contours (or an extra split), with its place on each.
struct TableEntry {
    point: IPoint,
    places: [Option<ContourPoint>; 2],
    /// Whether the point is an extra split of each slice.
    extra: [bool; 2],
}

/// Every point where the two contours meet, and every extra split: the only boundary points
/// whose places cannot be read off the tags of their own edges.
struct Table {
    /// Sorted by position.
    entries: Vec<TableEntry>,
    index: KeyMap<u64, u32>,
}

impl Table {
    fn build(sides: &[Prepared; 2], records: &Records) -> Result<Self, Failure> {
        const COINCIDENT: u32 = u32::MAX;
        const EXTRA: u8 = 4;
        // (key, slot, segment) claims: "this point is inside that segment of that slot".
        let mut claims: Vec<(u64, u8, u32)> = Vec::new();
        for r in &records.splits {
            for (slot, side) in sides.iter().enumerate() {
                if let Some((t, _)) = r.prov.tag(slot) {
                    claims.push((key(r.p), slot as u8, side.subedges[t as usize].segment));
                }
            }
        }
        // Extras claim their segment too, marked by the high slot bit.
        for (slot, side) in sides.iter().enumerate() {
            claims.extend(
                side.extras
                    .iter()
                    .map(|&(s, p)| (key(p), slot as u8 | EXTRA, s)),
            );
        }
        // Vertices of both slices at the same point.
        let (small, large) = if sides[LOWER].first.len() <= sides[UPPER].first.len() {
            (&sides[LOWER].first, &sides[UPPER].first)
        } else {
            (&sides[UPPER].first, &sides[LOWER].first)
        };
        claims.extend(
            small
                .keys()
                .filter(|k| large.contains_key(k))
                .map(|&k| (k, 2, COINCIDENT)),
        );
        claims.sort_unstable();
        claims.dedup();

        let mut entries = Vec::new();
        let mut index = KeyMap::default();
        for group in claims.chunk_by(|x, y| x.0 == y.0) {
            let k = group[0].0;
            let point = point_of_key(k);
            let mut places = [None, None];
            let mut extra = [false, false];
            for (slot, side) in sides.iter().enumerate() {
                extra[slot] = group.iter().any(|c| c.1 == slot as u8 | EXTRA);
                let mut segments: Vec<u32> = group
                    .iter()
                    .filter(|c| c.1 & !EXTRA == slot as u8)
                    .map(|c| c.2)
                    .collect();
                segments.sort_unstable();
                segments.dedup();
                let vertex = side.vertex_at(k);
                let conflict = || {
                    let mut involved = segments.clone();
                    involved.extend(vertex);
                    Failure::Conflict(Conflict::new(sides, records, slot, vec![point], involved))
                };
                let mut inside = segments.iter().copied();
                places[slot] = match (vertex, inside.next()) {
                    (Some(_), Some(_)) => return Err(conflict()),
                    (Some(flat), None) => Some(side.vertex_point(flat)),
                    (None, Some(s)) => {
                        if inside.next().is_some() {
                            return Err(conflict());
                        }
                        Some(ContourPoint::OnSegment(side.segment_ref(s)))
                    }
                    (None, None) => None,
                };
            }
            index.insert(k, entries.len() as u32);
            entries.push(TableEntry {
                point,
                places,
                extra,
            });
        }
        Ok(Table { entries, index })
    }

    #[inline]
    fn get(&self, p: IPoint) -> Option<&TableEntry> {
        self.position(p).map(|i| &self.entries[i as usize])
    }

    /// Index of the entry at `p`.
    #[inline]
    fn position(&self, p: IPoint) -> Option<u32> {
        if self.entries.is_empty() {
            return None;
        }
        self.index.get(&key(p)).copied()
    }

    fn vertex(&self, entry: &TableEntry, map: &GridMap) -> BoundaryVertex {
        BoundaryVertex {
            position: map.position(entry.point),
            lower: entry.places[LOWER],
            upper: entry.places[UPPER],
        }
    }
}

/// What the falling output said about a contour piece.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PieceState {
    /// Not an edge of a falling region.
    Unused,
    /// An edge of a falling region, lying on this slice only.
    Falling,
    /// An edge of a falling region lying on both slices (solid on opposite sides).
    SharedOpposite,
}

struct Builder<'a> {
    sides: &'a [Prepared<'a>; 2],
    chains: &'a [Chains; 2],
    table: &'a Table,
    map: &'a GridMap,
    state: [Vec<PieceState>; 2],
    /// Upper pieces shared (opposite sides) with a lower subedge: they also bound a rising region.
    shared_opposite: Vec<(u32, usize, u32)>,
    /// Points at which region vertices split a segment, per slot.
    split_keys: [KeyMap<u64, ()>; 2],
}

impl Builder<'_> {
    /// Records which pieces a falling ring uses.
    fn mark_falling(&mut self, ring: &[RingEdge]) -> Result<(), OverlayError> {
        let n = ring.len();
        for i in 0..n {
            let (a, b, prov) = (ring[i].a, ring[(i + 1) % n].a, ring[i].prov);
            let both = prov.tag(LOWER).is_some() && prov.tag(UPPER).is_some();
            for slot in [LOWER, UPPER] {
                let Some((t, forward)) = prov.tag(slot) else {
                    continue;
                };
                let (from, to) = if forward { (a, b) } else { (b, a) };
                let piece = self.chains[slot].piece(t, from, to)?;
                if self.state[slot][piece] != PieceState::Unused {
                    return Err(OverlayError::Internal(
                        "a contour piece bounds two falling regions".into(),
                    ));
                }
                self.state[slot][piece] = if both {
                    PieceState::SharedOpposite
                } else {
                    PieceState::Falling
                };
                if both && slot == UPPER {
                    let (lower_t, _) = prov.tag(LOWER).unwrap_or_default();
                    self.shared_opposite.push((t, piece, lower_t));
                }
            }
        }
        Ok(())
    }

    /// Classifies the pieces the falling regions did not use: the rising edges (as directed
    /// edges with provenance) and the walls.
    #[allow(clippy::type_complexity)]
    fn classify_rest(&self) -> Result<(Vec<(IPoint, IPoint, Prov)>, Vec<WallPiece>), OverlayError> {
        let on_both = |p: IPoint| {
            self.table
                .get(p)
                .is_some_and(|e| e.places.iter().all(Option::is_some))
        };
        // Unused upper pieces that could be shared: (start, end) → (subedge, piece).
        let mut candidates: KeyMap<(u64, u64), (u32, usize)> = KeyMap::default();
        let unused = |slot: usize| {
            let chains = &self.chains[slot];
            let state = &self.state[slot];
            (0..self.sides[slot].subedges.len() as u32).flat_map(move |t| {
                (0..chains.pieces(t)).filter_map(move |i| {
                    let piece = chains.base(t) + i;
                    (state[piece] == PieceState::Unused)
                        .then(|| (t, piece, chains.point(t, i), chains.point(t, i + 1)))
                })
            })
        };
        for (t, piece, a, b) in unused(UPPER) {
            if on_both(a) && on_both(b) {
                candidates.insert((key(a), key(b)), (t, piece));
            }
        }
        let mut rising = Vec::new();
        let mut walls = Vec::new();
        let mut upper_in_wall = vec![false; self.chains[UPPER].piece_count()];
        for (t, _, a, b) in unused(LOWER) {
            if on_both(a) && on_both(b) {
                if let Some((upper_t, upper_piece)) = candidates.remove(&(key(a), key(b))) {
                    upper_in_wall[upper_piece] = true;
                    walls.push(self.wall(t, upper_t, a, b)?);
                    continue;
                }
                if candidates.contains_key(&(key(b), key(a))) {
                    return Err(OverlayError::Internal(
                        "a piece shared with the solid on opposite sides bounds no falling region"
                            .into(),
                    ));
                }
            }
            // Inside the upper region: a Blue edge of a rising region, against the lower contour.
            rising.push((b, a, Prov::of(LOWER, Prov::make_tag(t, false))));
        }
        for (t, piece, a, b) in unused(UPPER) {
            if !upper_in_wall[piece] {
                // Outside the lower region: a Red edge of a rising region, along the upper contour.
                rising.push((a, b, Prov::of(UPPER, t)));
            }
        }
        for &(t, piece, lower_t) in &self.shared_opposite {
            let i = piece - self.chains[UPPER].base(t);
            let (a, b) = (
                self.chains[UPPER].point(t, i),
                self.chains[UPPER].point(t, i + 1),
            );
            rising.push((
                a,
                b,
                Prov {
                    tags: [Prov::make_tag(lower_t, false), t],
                },
            ));
        }
        Ok((rising, walls))
    }

    fn wall(
        &self,
        lower_t: u32,
        upper_t: u32,
        start: IPoint,
        end: IPoint,
    ) -> Result<WallPiece, OverlayError> {
        let vertex = |p: IPoint| {
            self.table
                .get(p)
                .map(|e| self.table.vertex(e, self.map))
                .ok_or_else(|| OverlayError::Internal("a wall ends off the junction table".into()))
        };
        Ok(WallPiece {
            start: vertex(start)?,
            end: vertex(end)?,
            lower: self.segment_of(LOWER, lower_t),
            upper: self.segment_of(UPPER, upper_t),
        })
    }

    fn segment_of(&self, slot: usize, t: u32) -> SegmentRef {
        let side = &self.sides[slot];
        side.segment_ref(side.subedges[t as usize].segment)
    }

    /// Converts engine polygons into coloured polygons; an edge on both contours takes the colour
    /// of slot `prefer` (the slice the regions lie inside).
    fn colour_polygons(
        &mut self,
        raw: &[RawPolygon],
        prefer: usize,
    ) -> Result<Vec<ColouredPolygon>, OverlayError> {
        raw.iter()
            .map(|polygon| {
                Ok(ColouredPolygon {
                    outer: self.colour_ring(&polygon.outer, prefer)?,
                    holes: polygon
                        .holes
                        .iter()
                        .map(|h| self.colour_ring(h, prefer))
                        .collect::<Result<_, _>>()?,
                })
            })
            .collect()
    }

    fn colour_ring(
        &mut self,
        ring: &[RingEdge],
        prefer: usize,
    ) -> Result<ColouredRing, OverlayError> {
        let n = ring.len();
        let mut vertices = Vec::with_capacity(n);
        let mut edges = Vec::with_capacity(n);
        for i in 0..n {
            let (previous, this) = (ring[(i + n - 1) % n], ring[i]);
            let p = this.a;
            let places = match self.table.entries.get(this.special as usize) {
                Some(entry) => {
                    for slot in [LOWER, UPPER] {
                        if let Some(ContourPoint::OnSegment(_)) = entry.places[slot] {
                            self.split_keys[slot].insert(key(p), ());
                        }
                    }
                    entry.places
                }
                None => {
                    let mut places = [None, None];
                    for (slot, place) in places.iter_mut().enumerate() {
                        if let Some((t, _)) = this.prov.tag(slot).or(previous.prov.tag(slot)) {
                            *place = Some(self.sides[slot].endpoint_place(t, p)?);
                        }
                    }
                    places
                }
            };
            vertices.push(BoundaryVertex {
                position: self.map.position(p),
                lower: places[LOWER],
                upper: places[UPPER],
            });
            let slot = if this.prov.tag(prefer).is_some() {
                prefer
            } else {
                1 - prefer
            };
            let (t, _) = this
                .prov
                .tag(slot)
                .ok_or_else(|| OverlayError::Internal("an output edge has no provenance".into()))?;
            edges.push(BoundaryEdge {
                colour: Colour::of_side(SIDES[slot]),
                segment: self.segment_of(slot, t),
            });
        }
        Ok(ColouredRing { vertices, edges })
    }

    /// The split points of `slot`, in order along each segment: the extras and the points where
    /// a region vertex lies inside a segment.
    fn splits(&self, slot: usize) -> Vec<SplitPoint> {
        let side = &self.sides[slot];
        let chains = &self.chains[slot];
        let keys = &self.split_keys[slot];
        let mut out = Vec::with_capacity(keys.len() + side.extras.len());
        let segments = side.segment_subedges.len() - 1;
        for s in 0..segments {
            let (first, last) = (side.segment_subedges[s], side.segment_subedges[s + 1]);
            let trivial = last == first + 1 && chains.pieces(first) == 1;
            if trivial {
                continue;
            }
            let segment = side.segment_ref(s as u32);
            for t in first..last {
                let pieces = chains.pieces(t);
                for i in 1..pieces {
                    let p = chains.point(t, i);
                    if keys.contains_key(&key(p)) {
                        out.push(SplitPoint {
                            segment,
                            position: self.map.position(p),
                        });
                    }
                }
                if t + 1 < last {
                    // The end of a subedge inside its segment is an extra split.
                    out.push(SplitPoint {
                        segment,
                        position: self.map.position(chains.point(t, pieces)),
                    });
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::area2;

    /// Both ways of sorting rising rings into polygons agree: bounding boxes and exact
    /// containment, and i_overlay's sweep (the fallback past the budget).
    #[test]
    fn hole_assignment_paths_agree() {
        let ring = |points: &[[i32; 2]], ccw: bool| {
            let mut p: Vec<IPoint> = points.iter().map(|q| IPoint::new(q[0], q[1])).collect();
            if !ccw {
                p.reverse();
            }
            (0..p.len())
                .map(|i| (p[i], p[(i + 1) % p.len()], Prov::of(UPPER, i as u32)))
                .collect::<Vec<_>>()
        };
        let square = |x: i32, y: i32, s: i32| [[x, y], [x + s, y], [x + s, y + s], [x, y + s]];
        // Two squares side by side, each with a hole, one hole holding an island.
        let mut edges = Vec::new();
        edges.extend(ring(&square(0, 0, 10), true));
        edges.extend(ring(&square(2, 2, 6), false));
        edges.extend(ring(&square(4, 4, 2), true));
        edges.extend(ring(&square(20, 0, 10), true));
        edges.extend(ring(&square(21, 1, 2), false));
        let summary = |polygons: Vec<RawPolygon>| {
            let mut out: Vec<(i128, Vec<i128>)> = polygons
                .iter()
                .map(|p| {
                    let mut holes: Vec<i128> = p.holes.iter().map(|h| area2(h)).collect();
                    holes.sort_unstable();
                    (area2(&p.outer), holes)
                })
                .collect();
            out.sort_unstable();
            out
        };
        let fast = rising_polygons_within(edges.clone(), &|_| ORDINARY, usize::MAX).unwrap();
        let sweep = rising_polygons_within(edges, &|_| ORDINARY, 0).unwrap();
        let expected = vec![(8, vec![]), (200, vec![-72]), (200, vec![-8])];
        assert_eq!(summary(fast), expected);
        assert_eq!(summary(sweep), expected);
    }
}
