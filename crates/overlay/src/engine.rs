//! The glue to i_overlay's integer edge overlay: the per-edge provenance it carries through
//! splits and merges, the records of those splits and merges, and the turning of its output
//! shapes into polygons with simple rings.

use i_overlay::core::edge_data::{EdgeDataMerge, EdgeDataSplit, OverlayEdgeData};
use i_overlay::core::edge_overlay::EdgeOverlay;
use i_overlay::core::solver::{Precision, Solver, Strategy};
use i_overlay::i_float::int::number::int::IntNumber;
use i_overlay::i_float::int::point::IntPoint;
use i_overlay::segm::boolean::ShapeCountBoolean;
use i_overlay::vector::edge::DataVectorShape;

use crate::OverlayError;
use crate::grid::{IPoint, KeyMap, key};

/// An edge overlay on one thread (the facade parallelises over layers), i_overlay's default
/// strategy and precision otherwise, keeping every output point.
pub(crate) fn edge_overlay(capacity: usize) -> EdgeOverlay<i32, Prov> {
    let mut overlay = EdgeOverlay::new(capacity);
    overlay.solver = Solver {
        strategy: Strategy::Auto,
        precision: Precision::HIGH,
        multithreading: None,
    };
    overlay
}

/// "No edge of this slice lies here."
pub(crate) const NO_TAG: u32 = u32::MAX;
/// Set when the slice's contour runs against the edge's direction.
const REVERSED: u32 = 1 << 31;
/// Largest number of input edges of one slice a tag can name.
pub(crate) const MAX_TAGGED_EDGES: usize = (REVERSED - 1) as usize;

/// The provenance of an overlay edge: for each slice (index 0: lower / subject, 1: upper / clip),
/// the input edge it is part of and whether that slice's contour runs along the edge's
/// direction, or [`NO_TAG`].
///
/// i_overlay keeps the data oriented with its edge (`reversed` when it flips an edge), copies it
/// to both halves of a split and combines it when two edges coincide, so every output edge names
/// its input edges exactly, without any geometric look-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Prov {
    pub(crate) tags: [u32; 2],
}

impl Prov {
    /// An edge of one slice, running along that slice's contour.
    pub(crate) fn of(slot: usize, edge: u32) -> Prov {
        let mut tags = [NO_TAG; 2];
        tags[slot] = edge;
        Prov { tags }
    }

    /// The input edge of slot `slot` and whether its contour runs along this edge.
    #[inline]
    pub(crate) fn tag(self, slot: usize) -> Option<(u32, bool)> {
        let t = self.tags[slot];
        (t != NO_TAG).then_some((t & !REVERSED, t & REVERSED == 0))
    }

    /// A tag for `edge`, `forward` when the contour runs along the edge.
    pub(crate) fn make_tag(edge: u32, forward: bool) -> u32 {
        if forward { edge } else { edge | REVERSED }
    }
}

#[inline]
fn flip(tag: u32) -> u32 {
    if tag == NO_TAG { tag } else { tag ^ REVERSED }
}

/// One split i_overlay made: the edge `a–b` (its current endpoints) carrying `prov` was cut at
/// `p`. Replaying a segment's records in order rebuilds exactly how it was cut.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SplitRecord {
    pub(crate) a: IPoint,
    pub(crate) p: IPoint,
    pub(crate) b: IPoint,
    pub(crate) prov: Prov,
}

/// Everything the overlay reported through the edge-data hooks, in the order it happened.
#[derive(Debug, Default)]
pub(crate) struct Records {
    pub(crate) splits: Vec<SplitRecord>,
    /// Pairs of coinciding edges that were merged into one.
    pub(crate) merges: Vec<(Prov, Prov)>,
}

fn int_point<I: IntNumber>(p: IntPoint<I>) -> IPoint {
    // The engine runs on i32 only (see `grid::COORD_LIMIT`), so the conversion is exact.
    IPoint::new(p.x.to_f64() as i32, p.y.to_f64() as i32)
}

impl OverlayEdgeData for Prov {
    type Store = Records;

    #[inline]
    fn reversed(self, _store: &mut Records) -> Self {
        Prov {
            tags: [flip(self.tags[0]), flip(self.tags[1])],
        }
    }

    #[inline]
    fn split<I: IntNumber>(self, ctx: EdgeDataSplit<I>, store: &mut Records) -> (Self, Self) {
        store.splits.push(SplitRecord {
            a: int_point(ctx.a),
            p: int_point(ctx.p),
            b: int_point(ctx.b),
            prov: self,
        });
        (self, self)
    }

    fn merge(ctx: EdgeDataMerge<ShapeCountBoolean, Self>, store: &mut Records) -> Self {
        store.merges.push((ctx.lhs_data, ctx.rhs_data));
        let pick = |slot: usize| {
            if ctx.lhs_data.tags[slot] != NO_TAG {
                ctx.lhs_data.tags[slot]
            } else {
                ctx.rhs_data.tags[slot]
            }
        };
        Prov {
            tags: [pick(0), pick(1)],
        }
    }
}

/// One edge of an output ring: it starts at `a` and ends where the next edge starts.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RingEdge {
    pub(crate) a: IPoint,
    pub(crate) prov: Prov,
    /// The caller's label of `a` ([`ORDINARY`] for a point that cannot repeat in a ring).
    pub(crate) special: u32,
}

/// The label of a vertex that occurs once in its ring (its node has one way in and one out).
pub(crate) const ORDINARY: u32 = u32::MAX;

/// A polygon from the engine: a counter-clockwise outer ring and clockwise holes, every ring
/// simple (no vertex repeated within it).
#[derive(Debug, Clone, Default)]
pub(crate) struct RawPolygon {
    pub(crate) outer: Vec<RingEdge>,
    pub(crate) holes: Vec<Vec<RingEdge>>,
}

/// Twice the signed area of a ring, exactly.
pub(crate) fn area2(ring: &[RingEdge]) -> i128 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let a = ring[i].a;
            let b = ring[(i + 1) % n].a;
            i128::from(a.x) * i128::from(b.y) - i128::from(a.y) * i128::from(b.x)
        })
        .sum()
}

/// Turns i_overlay's shapes into polygons with simple rings.
///
/// i_overlay returns a region whose hole touches its outer boundary as one outer ring that visits
/// the touching vertex twice. Such a ring is cut at every repeated vertex into simple cycles
/// (counter-clockwise ones are outer rings, clockwise ones holes); the cuts never cross because the
/// walk does not. `special` labels each vertex; only vertices not labelled [`ORDINARY`] can repeat.
pub(crate) fn simple_polygons(
    shapes: Vec<DataVectorShape<i32, Prov>>,
    special: &dyn Fn(IPoint) -> u32,
) -> Result<Vec<RawPolygon>, OverlayError> {
    let mut polygons = Vec::with_capacity(shapes.len());
    for shape in shapes {
        let mut cycles = Vec::new();
        for contour in shape {
            let ring: Vec<RingEdge> = contour
                .iter()
                .map(|e| RingEdge {
                    a: e.a,
                    prov: e.data,
                    special: special(e.a),
                })
                .collect();
            cycles.extend(simple_cycles(ring));
        }
        polygons.extend(assemble(cycles, usize::MAX)?.unwrap_or_default());
    }
    Ok(polygons)
}

/// Sorts simple cycles into outer rings (counter-clockwise) and holes (clockwise), each hole
/// with the smallest outer ring containing it. `None` when that would take more than `budget`
/// edge visits (many outer rings whose boxes overlap many holes).
pub(crate) fn assemble(
    cycles: Vec<Vec<RingEdge>>,
    budget: usize,
) -> Result<Option<Vec<RawPolygon>>, OverlayError> {
    let mut outers: Vec<(Vec<RingEdge>, i128)> = Vec::new();
    let mut holes: Vec<Vec<RingEdge>> = Vec::new();
    for cycle in cycles {
        let area = area2(&cycle);
        match area.signum() {
            1 => outers.push((cycle, area)),
            -1 => holes.push(cycle),
            _ => {
                return Err(OverlayError::Internal(
                    "the engine returned a ring of zero area".into(),
                ));
            }
        }
    }
    if outers.is_empty() && !holes.is_empty() {
        return Err(OverlayError::Internal(
            "the engine returned holes without an outer ring".into(),
        ));
    }
    if outers.len() == 1 {
        let (outer, _) = outers.pop().unwrap_or_default();
        return Ok(Some(vec![RawPolygon { outer, holes }]));
    }
    assign_holes(outers, holes, budget)
}

/// Cuts a closed walk into simple cycles at its repeated vertices.
fn simple_cycles(ring: Vec<RingEdge>) -> Vec<Vec<RingEdge>> {
    if ring.iter().all(|e| e.special == ORDINARY) {
        return vec![ring];
    }
    let mut stack: Vec<RingEdge> = Vec::with_capacity(ring.len());
    // Repeatable vertices currently on the stack: key → stack index of the edge leaving it.
    let mut seen: KeyMap<u64, usize> = KeyMap::default();
    let mut cycles = Vec::new();
    for edge in ring {
        if edge.special != ORDINARY {
            let k = key(edge.a);
            if let Some(&at) = seen.get(&k) {
                let cycle = stack.split_off(at);
                for e in &cycle[1..] {
                    if e.special != ORDINARY {
                        seen.remove(&key(e.a));
                    }
                }
                cycles.push(cycle);
            } else {
                seen.insert(k, stack.len());
            }
        }
        stack.push(edge);
    }
    if !stack.is_empty() {
        cycles.push(stack);
    }
    cycles
}

/// Links directed boundary edges (the region on their left, every node with as many edges in as
/// out) into simple closed rings. At a node with several ways out, a walk takes the first one
/// clockwise from the way it came in (it follows the boundary of one face), and walks that visit
/// a vertex twice are then cut there; `special` labels the vertices that may repeat.
pub(crate) fn link_rings(
    edges: &[(IPoint, IPoint, Prov)],
    special: &dyn Fn(IPoint) -> u32,
) -> Result<Vec<Vec<RingEdge>>, OverlayError> {
    let broken = || OverlayError::Internal("the boundary edges do not close into rings".into());
    const NONE: u32 = u32::MAX;
    // Edges by start point: the last edge inserted per point, then a chain through the others.
    let mut first: KeyMap<u64, u32> = KeyMap::default();
    first.reserve(edges.len());
    let mut same_start = vec![NONE; edges.len()];
    for (i, e) in edges.iter().enumerate() {
        if let Some(previous) = first.insert(key(e.0), i as u32) {
            same_start[i] = previous;
        }
    }
    let mut next = vec![NONE; edges.len()];
    let mut taken = vec![false; edges.len()];
    for (i, &(from, to, _)) in edges.iter().enumerate() {
        let head = *first.get(&key(to)).ok_or_else(broken)?;
        let chosen = if same_start[head as usize] == NONE {
            head
        } else {
            let back = (i128::from(from.x - to.x), i128::from(from.y - to.y));
            let direction = |j: u32| {
                let b = edges[j as usize].1;
                (i128::from(b.x - to.x), i128::from(b.y - to.y))
            };
            let mut best = head;
            let mut j = same_start[head as usize];
            while j != NONE {
                if ccw_from(back, direction(j), direction(best)).is_gt() {
                    best = j;
                }
                j = same_start[j as usize];
            }
            best
        };
        if std::mem::replace(&mut taken[chosen as usize], true) {
            return Err(broken());
        }
        next[i] = chosen;
    }
    let mut visited = vec![false; edges.len()];
    let mut rings = Vec::new();
    for start in 0..edges.len() {
        if visited[start] {
            continue;
        }
        let mut ring = Vec::new();
        let mut at = start;
        while !visited[at] {
            visited[at] = true;
            let (a, _, prov) = edges[at];
            ring.push(RingEdge {
                a,
                prov,
                special: special(a),
            });
            at = next[at] as usize;
        }
        if at != start {
            return Err(broken());
        }
        // Taking the tightest way out keeps two regions touching at a point apart, but walks a
        // hole touching its outer ring together with it: cut such walks.
        rings.extend(simple_cycles(ring));
    }
    Ok(rings)
}

/// Compares two directions by their counter-clockwise angle from `reference` (in `[0, 2π)`),
/// exactly.
fn ccw_from(reference: (i128, i128), d1: (i128, i128), d2: (i128, i128)) -> std::cmp::Ordering {
    let cross = |u: (i128, i128), v: (i128, i128)| u.0 * v.1 - u.1 * v.0;
    let dot = |u: (i128, i128), v: (i128, i128)| u.0 * v.0 + u.1 * v.1;
    // 0: the reference direction itself, 1: angle in (0, π), 2: exactly π, 3: in (π, 2π).
    let half = |d: (i128, i128)| match cross(reference, d).signum() {
        1 => 1,
        -1 => 3,
        _ if dot(reference, d) < 0 => 2,
        _ => 0,
    };
    let (h1, h2) = (half(d1), half(d2));
    h1.cmp(&h2).then_with(|| 0.cmp(&cross(d1, d2).signum()))
}

/// Exact point-in-ring test for the point `2·q` against a ring scaled by 2 (so that edge
/// midpoints are integer points): true when strictly inside.
fn contains_doubled(ring: &[RingEdge], q: [i64; 2]) -> bool {
    let n = ring.len();
    let mut inside = false;
    for i in 0..n {
        let a = [2 * i64::from(ring[i].a.x), 2 * i64::from(ring[i].a.y)];
        let b = [
            2 * i64::from(ring[(i + 1) % n].a.x),
            2 * i64::from(ring[(i + 1) % n].a.y),
        ];
        if (a[1] > q[1]) != (b[1] > q[1]) {
            // x of the crossing compared with q.x, exactly: sign of the orientation.
            let cross = i128::from(b[0] - a[0]) * i128::from(q[1] - a[1])
                - i128::from(b[1] - a[1]) * i128::from(q[0] - a[0]);
            let upward = b[1] > a[1];
            if (cross > 0) == upward {
                inside = !inside;
            }
        }
    }
    inside
}

/// Assigns each hole to the smallest outer ring that contains it (when a shape split into
/// several outer rings, or for rings linked without i_overlay). A hole's first edge midpoint
/// lies strictly inside its region's outer ring and on no other ring, so the test is exact and
/// unambiguous; bounding boxes skip most outer rings. `None` past `budget` edge visits.
fn assign_holes(
    outers: Vec<(Vec<RingEdge>, i128)>,
    holes: Vec<Vec<RingEdge>>,
    budget: usize,
) -> Result<Option<Vec<RawPolygon>>, OverlayError> {
    let boxes: Vec<[i32; 4]> = outers.iter().map(|(o, _)| bounding_box(o)).collect();
    let mut polygons: Vec<RawPolygon> = Vec::with_capacity(outers.len());
    let mut spent = 0usize;
    let mut owners = Vec::with_capacity(holes.len());
    for hole in &holes {
        let (a, b) = (hole[0].a, hole[1 % hole.len()].a);
        let q = [
            i64::from(a.x) + i64::from(b.x),
            i64::from(a.y) + i64::from(b.y),
        ];
        let mut owner: Option<(usize, i128)> = None;
        for (i, (outer, area)) in outers.iter().enumerate() {
            let [x0, y0, x1, y1] = boxes[i];
            let inside_box = 2 * i64::from(x0) < q[0]
                && q[0] < 2 * i64::from(x1)
                && 2 * i64::from(y0) < q[1]
                && q[1] < 2 * i64::from(y1);
            if !inside_box || owner.is_some_and(|(_, best)| best <= *area) {
                continue;
            }
            spent += outer.len();
            if spent > budget {
                return Ok(None);
            }
            if contains_doubled(outer, q) {
                owner = Some((i, *area));
            }
        }
        owners.push(owner.map(|(i, _)| i).ok_or_else(|| {
            OverlayError::Internal("a hole lies in none of the outer rings".into())
        })?);
    }
    for (outer, _) in outers {
        polygons.push(RawPolygon {
            outer,
            holes: Vec::new(),
        });
    }
    for (hole, owner) in holes.into_iter().zip(owners) {
        polygons[owner].holes.push(hole);
    }
    Ok(Some(polygons))
}

fn bounding_box(ring: &[RingEdge]) -> [i32; 4] {
    ring.iter().fold(
        [i32::MAX, i32::MAX, i32::MIN, i32::MIN],
        |[x0, y0, x1, y1], e| [x0.min(e.a.x), y0.min(e.a.y), x1.max(e.a.x), y1.max(e.a.y)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use i_overlay::vector::edge::DataVectorEdge;

    fn edges(points: &[[i32; 2]]) -> Vec<DataVectorEdge<i32, Prov>> {
        let n = points.len();
        (0..n)
            .map(|i| DataVectorEdge {
                a: IPoint::new(points[i][0], points[i][1]),
                b: IPoint::new(points[(i + 1) % n][0], points[(i + 1) % n][1]),
                fill: 0,
                data: Prov::of(0, i as u32),
            })
            .collect()
    }

    #[test]
    fn a_walk_touching_itself_becomes_outer_and_hole() {
        // Outer square with a triangular hole touching it at (0, 2), as one walk.
        let walk = edges(&[
            [0, 2],
            [0, 0],
            [4, 0],
            [4, 4],
            [0, 4],
            [0, 2],
            [2, 3],
            [2, 1],
        ]);
        let polygons = simple_polygons(vec![vec![walk]], &|_| 0).unwrap();
        assert_eq!(polygons.len(), 1);
        assert_eq!(polygons[0].outer.len(), 5);
        assert_eq!(polygons[0].holes.len(), 1);
        assert_eq!(polygons[0].holes[0].len(), 3);
        assert!(area2(&polygons[0].outer) > 0);
        assert!(area2(&polygons[0].holes[0]) < 0);
    }

    #[test]
    fn doubled_containment_is_exact() {
        let ring: Vec<RingEdge> = edges(&[[0, 0], [4, 0], [4, 4], [0, 4]])
            .iter()
            .map(|e| RingEdge {
                a: e.a,
                prov: e.data,
                special: ORDINARY,
            })
            .collect();
        assert!(contains_doubled(&ring, [1, 1]));
        assert!(contains_doubled(&ring, [7, 7]));
        assert!(!contains_doubled(&ring, [9, 1]));
        assert!(!contains_doubled(&ring, [-1, 3]));
    }

    #[test]
    fn linking_cuts_pinches_into_simple_rings() {
        // Two squares touching at (2, 2), given as unordered directed edges.
        let squares = [
            [[0, 0], [2, 0], [2, 2], [0, 2]],
            [[2, 2], [4, 2], [4, 4], [2, 4]],
        ];
        let mut directed = Vec::new();
        for sq in squares {
            for i in 0..4 {
                let (a, b) = (sq[i], sq[(i + 1) % 4]);
                directed.push((
                    IPoint::new(a[0], a[1]),
                    IPoint::new(b[0], b[1]),
                    Prov::of(0, 0),
                ));
            }
        }
        directed.reverse();
        let rings = link_rings(&directed, &|_| ORDINARY).unwrap();
        assert_eq!(rings.len(), 2);
        assert!(rings.iter().all(|r| r.len() == 4 && area2(r) == 8));
        let polygons = assemble(rings, usize::MAX).unwrap().unwrap();
        assert_eq!(polygons.len(), 2);
    }

    #[test]
    fn tags_flip_with_the_edge() {
        let p = Prov {
            tags: [Prov::make_tag(7, true), NO_TAG],
        };
        let mut store = Records::default();
        let r = p.reversed(&mut store);
        assert_eq!(r.tag(0), Some((7, false)));
        assert_eq!(r.tag(1), None);
        assert_eq!(r.reversed(&mut store), p);
    }
}
