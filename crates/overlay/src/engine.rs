//! The glue to i_overlay's integer edge overlay: the per-edge provenance it carries through
//! splits and merges, the records of those splits and merges, and the turning of its output
//! shapes into polygons with simple rings.

use i_overlay::core::edge_data::{EdgeDataMerge, EdgeDataSplit, OverlayEdgeData};
use i_overlay::i_float::int::number::int::IntNumber;
use i_overlay::i_float::int::point::IntPoint;
use i_overlay::segm::boolean::ShapeCountBoolean;
use i_overlay::vector::edge::{DataVectorEdge, DataVectorShape};

use crate::OverlayError;
use crate::grid::{IPoint, KeyMap, key};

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
}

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
/// walk does not. `may_repeat` says which vertices can be repeated at all (only they are tracked).
pub(crate) fn simple_polygons(
    shapes: Vec<DataVectorShape<i32, Prov>>,
    may_repeat: &dyn Fn(u64) -> bool,
) -> Result<Vec<RawPolygon>, OverlayError> {
    let mut polygons = Vec::with_capacity(shapes.len());
    for shape in shapes {
        let mut outers: Vec<(Vec<RingEdge>, i128)> = Vec::new();
        let mut holes: Vec<Vec<RingEdge>> = Vec::new();
        for contour in shape {
            for cycle in simple_cycles(&contour, may_repeat) {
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
        }
        match outers.len() {
            0 if holes.is_empty() => {}
            0 => {
                return Err(OverlayError::Internal(
                    "the engine returned holes without an outer ring".into(),
                ));
            }
            1 => {
                let (outer, _) = outers.pop().unwrap_or_default();
                polygons.push(RawPolygon { outer, holes });
            }
            _ => polygons.extend(assign_holes(outers, holes)?),
        }
    }
    Ok(polygons)
}

/// Cuts a closed walk into simple cycles at its repeated vertices.
fn simple_cycles(
    contour: &[DataVectorEdge<i32, Prov>],
    may_repeat: &dyn Fn(u64) -> bool,
) -> Vec<Vec<RingEdge>> {
    let edges = contour.iter().map(|e| RingEdge {
        a: e.a,
        prov: e.data,
    });
    let mut stack: Vec<RingEdge> = Vec::with_capacity(contour.len());
    // Repeatable vertices currently on the stack: key → stack index of the edge leaving it.
    let mut seen: KeyMap<u64, usize> = KeyMap::default();
    let mut cycles = Vec::new();
    for edge in edges {
        let k = key(edge.a);
        if may_repeat(k) {
            if let Some(&at) = seen.get(&k) {
                let cycle = stack.split_off(at);
                for e in &cycle[1..] {
                    let ek = key(e.a);
                    if may_repeat(ek) {
                        seen.remove(&ek);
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

/// Assigns each hole to the smallest outer ring that contains it (the rare case of a shape that
/// split into several outer rings). A hole's first edge midpoint lies strictly inside its region's
/// closure and on no other ring, so the test is exact and unambiguous.
fn assign_holes(
    outers: Vec<(Vec<RingEdge>, i128)>,
    holes: Vec<Vec<RingEdge>>,
) -> Result<Vec<RawPolygon>, OverlayError> {
    let mut polygons: Vec<RawPolygon> = outers
        .iter()
        .map(|(outer, _)| RawPolygon {
            outer: outer.clone(),
            holes: Vec::new(),
        })
        .collect();
    for hole in holes {
        let (a, b) = (hole[0].a, hole[1 % hole.len()].a);
        let q = [
            i64::from(a.x) + i64::from(b.x),
            i64::from(a.y) + i64::from(b.y),
        ];
        let owner = outers
            .iter()
            .enumerate()
            .filter(|(_, (outer, _))| contains_doubled(outer, q))
            .min_by_key(|(_, (_, area))| *area)
            .map(|(i, _)| i)
            .ok_or_else(|| {
                OverlayError::Internal("a hole lies in none of its shape's outer rings".into())
            })?;
        polygons[owner].holes.push(hole);
    }
    Ok(polygons)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let polygons = simple_polygons(vec![vec![walk]], &|_| true).unwrap();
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
            })
            .collect();
        assert!(contains_doubled(&ring, [1, 1]));
        assert!(contains_doubled(&ring, [7, 7]));
        assert!(!contains_doubled(&ring, [9, 1]));
        assert!(!contains_doubled(&ring, [-1, 3]));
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
