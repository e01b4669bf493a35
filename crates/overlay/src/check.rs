//! Executable contracts: checks of a normalised slice and of a layer overlay that the facade,
//! the torture suites and this crate's tests run on real output.
//!
//! Every verdict is exact: positions are compared bit for bit (they are grid points) and every
//! geometric predicate goes through [`strata_core::orient2d`].

use std::collections::{BTreeMap, BTreeSet};

use strata_core::{
    BoundaryVertex, ColouredPolygon, ContourPoint, DVec2, LayerOverlay, NormalisedSlice,
    SegmentRef, orient2d,
};

/// A position as a totally ordered key (positions are compared exactly).
type Pos = (u64, u64);

/// A piece of a contour: its segment, its ends in the contour's direction, and where it came from.
type Piece = (SegmentRef, DVec2, DVec2, PieceKind);

fn pos(p: DVec2) -> Pos {
    // Order-preserving map of f64 onto u64 (negative numbers reversed).
    let ordered = |x: f64| {
        let b = (x + 0.0).to_bits();
        if b >> 63 == 1 { !b } else { b | (1 << 63) }
    };
    (ordered(p.x), ordered(p.y))
}

/// A segment for the planarity sweep.
#[derive(Debug, Clone, Copy)]
struct Seg {
    a: DVec2,
    b: DVec2,
    /// Caller's label (which region set, polygon, ring, edge).
    label: (u8, usize, usize, usize),
}

/// How two segments meet.
enum Meeting {
    /// Not at all, or only at an endpoint of both.
    Fine,
    /// Same endpoints.
    Identical,
    /// Anything else (crossing, touching inside, overlapping).
    Bad(&'static str),
}

fn on_segment(p: DVec2, a: DVec2, b: DVec2) -> bool {
    orient2d(a, b, p) == 0.0
        && p.x >= a.x.min(b.x)
        && p.x <= a.x.max(b.x)
        && p.y >= a.y.min(b.y)
        && p.y <= a.y.max(b.y)
}

fn meeting(p: &Seg, q: &Seg) -> Meeting {
    if (p.a == q.a && p.b == q.b) || (p.a == q.b && p.b == q.a) {
        return Meeting::Identical;
    }
    let d1 = orient2d(q.a, q.b, p.a);
    let d2 = orient2d(q.a, q.b, p.b);
    let d3 = orient2d(p.a, p.b, q.a);
    let d4 = orient2d(p.a, p.b, q.b);
    if d1 == 0.0 && d2 == 0.0 {
        // Collinear: they may share one endpoint, nothing more.
        let inner = [p.a, p.b]
            .iter()
            .any(|&x| on_segment(x, q.a, q.b) && x != q.a && x != q.b)
            || [q.a, q.b]
                .iter()
                .any(|&x| on_segment(x, p.a, p.b) && x != p.a && x != p.b);
        return if inner {
            Meeting::Bad("overlapping collinear edges")
        } else {
            Meeting::Fine
        };
    }
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return Meeting::Bad("crossing edges");
    }
    let touches = |x: DVec2, s: &Seg| on_segment(x, s.a, s.b) && x != s.a && x != s.b;
    if touches(p.a, q) || touches(p.b, q) || touches(q.a, p) || touches(q.b, p) {
        return Meeting::Bad("a vertex touching the inside of an edge");
    }
    Meeting::Fine
}

/// Checks that the segments meet only at shared endpoints; `identical_ok` decides about pairs
/// with the same endpoints. A sweep over x; fine for test-sized inputs.
fn check_planar(segs: &[Seg], identical_ok: &dyn Fn(&Seg, &Seg) -> bool) -> Result<(), String> {
    let mut order: Vec<usize> = (0..segs.len()).collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (&segs[i], &segs[j]);
        a.a.x.min(a.b.x).total_cmp(&b.a.x.min(b.b.x))
    });
    let mut active: Vec<usize> = Vec::new();
    for &i in &order {
        let s = &segs[i];
        let (x0, y0, y1) = (s.a.x.min(s.b.x), s.a.y.min(s.b.y), s.a.y.max(s.b.y));
        active.retain(|&j| segs[j].a.x.max(segs[j].b.x) >= x0);
        for &j in &active {
            let t = &segs[j];
            if t.a.y.max(t.b.y) < y0 || t.a.y.min(t.b.y) > y1 {
                continue;
            }
            match meeting(s, t) {
                Meeting::Fine => {}
                Meeting::Identical if identical_ok(s, t) => {}
                Meeting::Identical => {
                    return Err(format!(
                        "edges {:?} and {:?} coincide ({} – {})",
                        s.label, t.label, s.a, s.b
                    ));
                }
                Meeting::Bad(what) => {
                    return Err(format!(
                        "{what}: {:?} ({} – {}) and {:?} ({} – {})",
                        s.label, s.a, s.b, t.label, t.a, t.b
                    ));
                }
            }
        }
        active.push(i);
    }
    Ok(())
}

/// Exact test: is `q` strictly inside the closed polygonal ring `ring` (q not on it)?
fn inside(ring: &[DVec2], q: DVec2) -> bool {
    let n = ring.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if (a.y > q.y) != (b.y > q.y) && (orient2d(a, b, q) > 0.0) == (b.y > a.y) {
            inside = !inside;
        }
    }
    inside
}

fn ring_is_simple(ring: &[DVec2]) -> Result<(), String> {
    let mut seen = BTreeSet::new();
    for (i, p) in ring.iter().enumerate() {
        if !seen.insert(pos(*p)) {
            return Err(format!(
                "vertex {i} at {p} repeats an earlier vertex of its ring"
            ));
        }
    }
    Ok(())
}

/// Checks that a normalised slice is a valid even-odd region as [`normalise_slice`] promises:
/// rings of at least three distinct, simple vertices; rings that meet only at shared vertices;
/// counter-clockwise rings exactly at even nesting depth (outer boundaries and islands) and
/// clockwise rings at odd depth (holes).
///
/// [`normalise_slice`]: crate::normalise_slice
pub fn check_normalised_slice(slice: &NormalisedSlice) -> Result<(), String> {
    let mut segs = Vec::new();
    for (r, ring) in slice.rings.iter().enumerate() {
        if ring.len() < 3 {
            return Err(format!("ring {r} has {} vertices", ring.len()));
        }
        ring_is_simple(ring).map_err(|e| format!("ring {r}: {e}"))?;
        for i in 0..ring.len() {
            segs.push(Seg {
                a: ring[i],
                b: ring[(i + 1) % ring.len()],
                label: (0, r, 0, i),
            });
        }
    }
    check_planar(&segs, &|_, _| false)?;
    for (r, ring) in slice.rings.iter().enumerate() {
        let probe = (ring[0] + ring[1]) * 0.5;
        let depth = slice
            .rings
            .iter()
            .enumerate()
            .filter(|&(o, other)| o != r && inside(other, probe))
            .count();
        let ccw = strata_core::signed_area2(ring) > 0.0;
        if ccw != (depth % 2 == 0) {
            return Err(format!(
                "ring {r} runs {} at nesting depth {depth}",
                if ccw {
                    "counter-clockwise"
                } else {
                    "clockwise"
                }
            ));
        }
    }
    Ok(())
}

/// Which part of the overlay a contour piece came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PieceKind {
    Region,
    Wall,
}

/// Where the pieces of one slice's contour were found.
struct SliceChains {
    /// Expected place of every point of the refined contour.
    places: BTreeMap<Pos, ContourPoint>,
    /// Interior cut points of each segment in order along it, with "both neighbouring pieces are
    /// walls".
    cuts: BTreeMap<SegmentRef, Vec<(DVec2, bool)>>,
}

/// Builds the chains of one slice from its pieces and checks they account for every segment
/// exactly once, in the contour's direction.
fn chains(name: &str, slice: &NormalisedSlice, pieces: Vec<Piece>) -> Result<SliceChains, String> {
    let mut first: BTreeMap<Pos, ContourPoint> = BTreeMap::new();
    for (r, ring) in slice.rings.iter().enumerate() {
        for (v, p) in ring.iter().enumerate() {
            first.entry(pos(*p)).or_insert(ContourPoint::Vertex {
                ring: r as u32,
                vertex: v as u32,
            });
        }
    }
    let mut by_segment: BTreeMap<SegmentRef, BTreeMap<Pos, (DVec2, PieceKind)>> = BTreeMap::new();
    for (segment, from, to, kind) in pieces {
        if segment.ring as usize >= slice.rings.len()
            || segment.segment as usize >= slice.rings[segment.ring as usize].len()
        {
            return Err(format!(
                "{name}: a piece names segment {segment:?}, which does not exist"
            ));
        }
        if by_segment
            .entry(segment)
            .or_default()
            .insert(pos(from), (to, kind))
            .is_some()
        {
            return Err(format!(
                "{name} segment {segment:?}: the piece starting at {from} is accounted for twice"
            ));
        }
    }
    let mut places = first.clone();
    let mut cuts = BTreeMap::new();
    for (r, ring) in slice.rings.iter().enumerate() {
        for v in 0..ring.len() {
            let segment = SegmentRef {
                ring: r as u32,
                segment: v as u32,
            };
            let (a, b) = (ring[v], ring[(v + 1) % ring.len()]);
            let mut pieces = by_segment.remove(&segment).unwrap_or_default();
            let mut at = a;
            let mut previous_kind = None;
            let mut interior = Vec::new();
            while at != b {
                let Some((to, kind)) = pieces.remove(&pos(at)) else {
                    return Err(format!(
                        "{name} segment {segment:?} ({a} – {b}): no piece starts at {at}"
                    ));
                };
                if let Some(previous) = previous_kind {
                    interior.push((at, previous == PieceKind::Wall && kind == PieceKind::Wall));
                }
                previous_kind = Some(kind);
                at = to;
            }
            if !pieces.is_empty() {
                return Err(format!(
                    "{name} segment {segment:?}: {} pieces lie off its chain",
                    pieces.len()
                ));
            }
            for &(p, _) in &interior {
                if let Some(vertex) = first.get(&pos(p)) {
                    return Err(format!(
                        "{name} segment {segment:?} is cut at {p}, which is vertex {vertex:?}"
                    ));
                }
                let place = ContourPoint::OnSegment(segment);
                if let Some(other) = places.insert(pos(p), place)
                    && other != place
                {
                    return Err(format!(
                        "{name}: {p} lies inside both {other:?} and {segment:?}"
                    ));
                }
            }
            if !interior.is_empty() {
                cuts.insert(segment, interior);
            }
        }
    }
    if let Some(segment) = by_segment.keys().next() {
        return Err(format!(
            "{name}: pieces name segment {segment:?} twice over"
        ));
    }
    Ok(SliceChains { places, cuts })
}

/// The pieces of both contours a layer's regions and walls account for, in the contour's
/// direction: `[lower, upper]`.
fn contour_pieces(overlay: &LayerOverlay) -> Result<[Vec<Piece>; 2], String> {
    let mut pieces: [Vec<Piece>; 2] = [Vec::new(), Vec::new()];
    for (set, polygons) in [(0usize, &overlay.falling), (1, &overlay.rising)] {
        for polygon in polygons {
            for ring in polygon.rings() {
                let n = ring.vertices.len();
                for (i, e) in ring.edges.iter().enumerate() {
                    let (a, b) = (
                        ring.vertices[i].position,
                        ring.vertices[(i + 1) % n].position,
                    );
                    let slot = e.colour.side() as usize;
                    // Along the contour exactly when the region lies inside that slice.
                    let along = (slot == 0) == (set == 0);
                    let (from, to) = if along { (a, b) } else { (b, a) };
                    pieces[slot].push((e.segment, from, to, PieceKind::Region));
                }
            }
        }
    }
    for wall in &overlay.walls {
        let (a, b) = (wall.start.position, wall.end.position);
        pieces[0].push((wall.lower, a, b, PieceKind::Wall));
        pieces[1].push((wall.upper, a, b, PieceKind::Wall));
        for end in [&wall.start, &wall.end] {
            if end.lower.is_none() || end.upper.is_none() {
                return Err(format!(
                    "wall end {} lacks a place on one contour",
                    end.position
                ));
            }
        }
    }
    Ok(pieces)
}

/// Both contours' chains, checked to account for every segment exactly once.
fn contour_chains(
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    overlay: &LayerOverlay,
) -> Result<[SliceChains; 2], String> {
    let [lower_pieces, upper_pieces] = contour_pieces(overlay)?;
    Ok([
        chains("lower", lower, lower_pieces)?,
        chains("upper", upper, upper_pieces)?,
    ])
}

/// The rings of both slices exactly as a layer cut them: every normalised vertex and, in order
/// along each segment, every point where a region edge or a wall piece of the layer ends on it —
/// the split points and the wall ends that are refined points of the other slice only (which
/// snapping may have pulled up to about a grid step off the segment). These are the contours the
/// layer's regions and walls really follow; e.g. `area(lower) − area(upper)` of them equals
/// `area(falling) − area(rising)` up to rounding. Fails like [`check_layer_overlay`] when the
/// pieces do not account for every segment.
pub fn cut_contours(
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    overlay: &LayerOverlay,
) -> Result<[Vec<Vec<DVec2>>; 2], String> {
    let found = contour_chains(lower, upper, overlay)?;
    let cut = |slice: &NormalisedSlice, chains: &SliceChains| {
        slice
            .rings
            .iter()
            .enumerate()
            .map(|(r, ring)| {
                let mut points = Vec::with_capacity(ring.len());
                for (v, p) in ring.iter().enumerate() {
                    points.push(*p);
                    let segment = SegmentRef {
                        ring: r as u32,
                        segment: v as u32,
                    };
                    if let Some(cuts) = chains.cuts.get(&segment) {
                        points.extend(cuts.iter().map(|(q, _)| *q));
                    }
                }
                points
            })
            .collect()
    };
    Ok([cut(lower, &found[0]), cut(upper, &found[1])])
}

/// Checks a layer overlay against its two normalised slices: the whole contract of
/// [`overlay_layer`](crate::overlay_layer) that can be decided from its output.
///
/// - every region has an outer ring (counter-clockwise) and holes (clockwise) of at least three
///   vertices, each ring simple, each hole inside its outer ring; no two region edges cross,
///   overlap or touch except at shared endpoints, and two edges coincide only as a falling and a
///   rising edge in opposite directions;
/// - the bookkeeping identity: the Blue edges of all regions and the walls' lower pieces cut every
///   lower segment into a chain from its start to its end, each piece used once and running in the
///   contour's direction (Blue edges of falling regions along it, of rising regions against it);
///   the same for the Red edges and walls on the upper contour;
/// - the cut points of a segment are exactly its entries in `*_splits` (in order along the
///   segment, each once) plus the wall-only points (both neighbouring pieces walls) that are
///   refined points of the other slice;
/// - every boundary vertex, wall end and junction carries exactly the places its position has on
///   each contour (the first occurrence for a normalised vertex, `OnSegment` inside a segment,
///   none off the contour); a region vertex inside a segment is one of its split points; walls
///   have both places at both ends;
/// - `junctions` are exactly the points with both places, sorted by position.
///
/// That the regions are the right ones (their areas equal the oracle's) is for the tests to check.
pub fn check_layer_overlay(
    lower: &NormalisedSlice,
    upper: &NormalisedSlice,
    overlay: &LayerOverlay,
) -> Result<(), String> {
    check_regions(overlay)?;
    let found = contour_chains(lower, upper, overlay)?;
    let names = ["lower", "upper"];

    // Split lists against the cuts.
    let splits = [&overlay.lower_splits, &overlay.upper_splits];
    let mut listed: [BTreeSet<(SegmentRef, Pos)>; 2] = [BTreeSet::new(), BTreeSet::new()];
    for slot in 0..2 {
        let mut expected = Vec::new();
        for (segment, cuts) in &found[slot].cuts {
            let listed_here: BTreeSet<Pos> = splits[slot]
                .iter()
                .filter(|s| s.segment == *segment)
                .map(|s| pos(s.position))
                .collect();
            for &(p, wall_only) in cuts {
                if listed_here.contains(&pos(p)) {
                    expected.push((*segment, p));
                } else if !wall_only {
                    return Err(format!(
                        "{} segment {segment:?}: a region edge ends at {p}, which is not in the splits",
                        names[slot]
                    ));
                }
            }
        }
        let given: Vec<(SegmentRef, DVec2)> = splits[slot]
            .iter()
            .map(|s| (s.segment, s.position))
            .collect();
        if given != expected {
            return Err(format!(
                "{} splits are not exactly the refined cut points in order: given {given:?}, cuts {expected:?}",
                names[slot]
            ));
        }
        listed[slot] = given.iter().map(|&(s, p)| (s, pos(p))).collect();
    }
    // A wall-only cut must be a refined point of the other slice.
    for slot in 0..2 {
        let other = 1 - slot;
        for cuts in found[slot].cuts.values() {
            for &(p, wall_only) in cuts {
                if !wall_only {
                    continue;
                }
                let refined = match found[other].places.get(&pos(p)) {
                    Some(ContourPoint::Vertex { .. }) => true,
                    Some(ContourPoint::OnSegment(s)) => listed[other].contains(&(*s, pos(p))),
                    None => false,
                };
                if !refined {
                    return Err(format!(
                        "walls are cut at {p}, a refined point of neither contour"
                    ));
                }
            }
        }
    }

    // Places of every vertex.
    let expected = |p: DVec2| {
        [
            found[0].places.get(&pos(p)).copied(),
            found[1].places.get(&pos(p)).copied(),
        ]
    };
    let check_vertex = |v: &BoundaryVertex, what: &str| -> Result<(), String> {
        let want = expected(v.position);
        if [v.lower, v.upper] != want {
            return Err(format!(
                "{what} at {}: places {:?} / {:?}, expected {:?} / {:?}",
                v.position, v.lower, v.upper, want[0], want[1]
            ));
        }
        Ok(())
    };
    for (set, polygons) in [("falling", &overlay.falling), ("rising", &overlay.rising)] {
        for polygon in polygons {
            for ring in polygon.rings() {
                for v in &ring.vertices {
                    check_vertex(v, set)?;
                    for (slot, place) in [v.lower, v.upper].iter().enumerate() {
                        if let Some(ContourPoint::OnSegment(s)) = place
                            && !listed[slot].contains(&(*s, pos(v.position)))
                        {
                            return Err(format!(
                                "{set} vertex {} lies inside {} segment {s:?} but does not split it",
                                v.position, names[slot]
                            ));
                        }
                    }
                }
            }
        }
    }
    for wall in &overlay.walls {
        check_vertex(&wall.start, "wall start")?;
        check_vertex(&wall.end, "wall end")?;
    }

    // Junctions: every point on both contours, sorted.
    let mut on_both: Vec<(Pos, [Option<ContourPoint>; 2])> = found[0]
        .places
        .iter()
        .filter_map(|(p, lower)| {
            found[1]
                .places
                .get(p)
                .map(|upper| (*p, [Some(*lower), Some(*upper)]))
        })
        .collect();
    on_both.sort_by_key(|(p, _)| *p);
    let given: Vec<(Pos, [Option<ContourPoint>; 2])> = overlay
        .junctions
        .iter()
        .map(|j| (pos(j.position), [j.lower, j.upper]))
        .collect();
    if given != on_both {
        return Err(format!(
            "junctions: {} given, {} points lie on both contours (or places/order differ)",
            given.len(),
            on_both.len()
        ));
    }
    Ok(())
}

/// Ring structure and planarity of all regions together.
fn check_regions(overlay: &LayerOverlay) -> Result<(), String> {
    let mut segs = Vec::new();
    for (set, name, polygons) in [
        (0u8, "falling", &overlay.falling),
        (1, "rising", &overlay.rising),
    ] {
        for (k, polygon) in polygons.iter().enumerate() {
            check_polygon(polygon).map_err(|e| format!("{name} region {k}: {e}"))?;
            for (r, ring) in polygon.rings().enumerate() {
                let n = ring.vertices.len();
                for i in 0..n {
                    segs.push(Seg {
                        a: ring.vertices[i].position,
                        b: ring.vertices[(i + 1) % n].position,
                        label: (set, k, r, i),
                    });
                }
            }
        }
    }
    // A piece shared with the solid on opposite sides bounds a falling and a rising region,
    // from opposite sides.
    check_planar(&segs, &|s, t| {
        s.label.0 != t.label.0 && s.a == t.b && s.b == t.a
    })
}

fn check_polygon(polygon: &ColouredPolygon) -> Result<(), String> {
    let mut rings: Vec<Vec<DVec2>> = Vec::new();
    for (r, ring) in polygon.rings().enumerate() {
        if ring.vertices.len() < 3 || ring.vertices.len() != ring.edges.len() {
            return Err(format!(
                "ring {r} has {} vertices and {} edges",
                ring.vertices.len(),
                ring.edges.len()
            ));
        }
        let positions = ring.positions();
        ring_is_simple(&positions).map_err(|e| format!("ring {r}: {e}"))?;
        let area = ring.signed_area2();
        if (r == 0) != (area > 0.0) || area == 0.0 {
            return Err(format!(
                "ring {r} has signed area {} ({})",
                area / 2.0,
                if r == 0 {
                    "outer rings run counter-clockwise"
                } else {
                    "holes run clockwise"
                }
            ));
        }
        rings.push(positions);
    }
    for (h, hole) in rings.iter().enumerate().skip(1) {
        if !inside(&rings[0], (hole[0] + hole[1]) * 0.5) {
            return Err(format!("hole {h} lies outside the outer ring"));
        }
        for (o, other) in rings.iter().enumerate().skip(1) {
            if o != h && inside(other, (hole[0] + hole[1]) * 0.5) {
                return Err(format!("hole {h} lies inside hole {o}"));
            }
        }
    }
    Ok(())
}
