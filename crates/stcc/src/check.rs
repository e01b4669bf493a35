//! Executable checks of a region triangulation against its region: the STCC constraints 1–3 of
//! paper §2, exact tiling, the vertex contract with lift, and the junction fans lift needs.
//!
//! Every topological verdict is exact: edges are compared by vertex index and orientation is
//! decided by `strata_core::orient2d`. Only the redundant area comparison is floating point, with
//! its tolerance in [`TilingTolerance`].
//!
//! Why the exact checks prove tiling: if every triangle is counter-clockwise, every internal edge
//! is used once in each direction and every boundary edge once in the boundary's direction, then
//! the triangles' boundary (as a 2-chain) is the region's boundary; so at any point off the edges
//! the number of triangles covering it equals the boundary's winding number there — 1 inside the
//! region, 0 outside. No overlaps, no gaps.

use strata_core::{Colour, ColouredPolygon, DVec2, RegionTriangulation, VertexColour, orient2d};
use thiserror::Error;

use crate::JunctionRule;
use crate::cdt::distinct_ids;
use crate::geometry::CompensatedSum;

/// Tolerance of the (redundant) area comparison in [`tiles_region`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TilingTolerance {
    /// Allowed relative difference between the triangles' total area and the region's area, on
    /// top of the rounding bound of the two floating-point sums (which only matters for very thin
    /// triangles, where each area is the small difference of large products).
    pub relative_area: f64,
}

impl Default for TilingTolerance {
    fn default() -> Self {
        TilingTolerance {
            relative_area: 1e-12,
        }
    }
}

/// A way in which a triangulation fails its region or a constraint.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Violation {
    /// The first vertices are not the region's distinct boundary positions in order of first
    /// occurrence.
    #[error("vertex {index} should be boundary position {expected:?}, found {found:?}")]
    BoundaryVertex {
        /// Vertex index.
        index: usize,
        /// The boundary position expected there.
        expected: DVec2,
        /// What is there (None: too few vertices).
        found: Option<DVec2>,
    },
    /// A vertex has the wrong colour.
    #[error("vertex {index} is {found:?}, should be {expected:?}")]
    VertexColour {
        /// Vertex index.
        index: usize,
        /// The colour the region implies.
        expected: VertexColour,
        /// The colour found.
        found: VertexColour,
    },
    /// A vertex's contour places differ from the boundary vertex's (or a Steiner point has one).
    #[error("vertex {index} has the wrong lower/upper contour place")]
    ContourPlace {
        /// Vertex index.
        index: usize,
    },
    /// A triangle refers to a vertex that does not exist, or twice to the same vertex.
    #[error("triangle {triangle} has a bad vertex index")]
    BadIndex {
        /// Triangle index.
        triangle: usize,
    },
    /// A triangle is clockwise or degenerate (decided exactly).
    #[error("triangle {triangle} is not counter-clockwise (or has zero area)")]
    NotCounterClockwise {
        /// Triangle index.
        triangle: usize,
    },
    /// An edge is used the wrong number of times or in the wrong directions.
    #[error("edge {edge:?} ({kind}) is used {forward}× forward and {backward}× backward")]
    EdgeUse {
        /// The edge as (from, to) vertex indices; for a boundary edge in the boundary's direction.
        edge: [u32; 2],
        /// "boundary" or "internal".
        kind: &'static str,
        /// Uses in the direction `edge[0] → edge[1]`.
        forward: usize,
        /// Uses in the opposite direction.
        backward: usize,
    },
    /// A triangle's boundary tag does not match the region.
    #[error("triangle {triangle}, edge {edge}: boundary tag {found:?}, should be {expected:?}")]
    BoundaryTag {
        /// Triangle index.
        triangle: usize,
        /// Local edge index.
        edge: usize,
        /// The region's colour of that edge (None: internal).
        expected: Option<Colour>,
        /// The tag found.
        found: Option<Colour>,
    },
    /// The triangles' total area differs from the region's.
    #[error("triangles cover area {triangles}, the region has {region}")]
    Area {
        /// Sum of the triangle areas.
        triangles: f64,
        /// Area of the region.
        region: f64,
    },
    /// A vertex is used by no triangle.
    #[error("vertex {index} is used by no triangle")]
    UnusedVertex {
        /// Vertex index.
        index: usize,
    },
    /// Constraint 1: a Steiner point is not strictly inside the region.
    #[error("constraint 1: Steiner point {index} is not strictly inside the region")]
    Constraint1 {
        /// Vertex index.
        index: usize,
    },
    /// Constraint 2: an internal edge without a green endpoint.
    #[error("constraint 2: internal edge {edge:?} has no green endpoint")]
    Constraint2 {
        /// The edge.
        edge: [u32; 2],
    },
    /// Constraint 3: a green–green edge whose opposite vertices are both red or both blue.
    #[error("constraint 3: green edge {edge:?} has opposite vertices {opposite:?} of one colour")]
    Constraint3 {
        /// The green–green edge.
        edge: [u32; 2],
        /// Its two opposite vertices.
        opposite: [u32; 2],
    },
    /// A boundary corner where a blue and a red edge meet has no internal edge to a green vertex
    /// between them (lift needs one for the junction's vertical triangle).
    #[error("junction corner at vertex {vertex} has no internal edge to a green vertex")]
    JunctionFan {
        /// The corner's vertex index.
        vertex: u32,
    },
}

/// What every check needs: the boundary as vertex indices, and the triangles' directed edges.
struct Context<'a> {
    tri: &'a RegionTriangulation,
    /// Number of distinct boundary positions (= index of the first Steiner point).
    boundary_count: usize,
    /// Boundary occurrences as vertex indices, ring by ring: `(ring start, ids)`.
    rings: Vec<Vec<u32>>,
    /// Colours of the ring edges, parallel to `rings`.
    ring_colours: Vec<Vec<Colour>>,
    /// Boundary edges `(from, to)` sorted, with colour.
    boundary_edges: Vec<(u64, Colour)>,
    /// Triangle edges: key `from << 32 | to`, triangle, local edge; sorted by key.
    directed: Vec<(u64, u32, u8)>,
}

#[inline]
fn key(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

#[inline]
fn unkey(k: u64) -> [u32; 2] {
    [(k >> 32) as u32, k as u32]
}

impl<'a> Context<'a> {
    fn new(region: &ColouredPolygon, tri: &'a RegionTriangulation) -> Result<Self, Violation> {
        let positions: Vec<DVec2> = region
            .rings()
            .flat_map(|r| r.vertices.iter().map(|v| v.position))
            .collect();
        let (ids, boundary_count) = distinct_ids(&positions);
        let mut seen = vec![false; boundary_count];
        for (occurrence, &id) in ids.iter().enumerate() {
            let id = id as usize;
            if !seen[id] {
                seen[id] = true;
                let expected = positions[occurrence];
                let found = tri.vertices.get(id).map(|v| v.position);
                if found != Some(expected) {
                    return Err(Violation::BoundaryVertex {
                        index: id,
                        expected,
                        found,
                    });
                }
            }
        }
        let mut rings = Vec::new();
        let mut ring_colours = Vec::new();
        let mut boundary_edges = Vec::with_capacity(ids.len());
        let mut start = 0;
        for ring in region.rings() {
            let n = ring.vertices.len();
            let ring_ids = ids[start..start + n].to_vec();
            for i in 0..n {
                let colour = ring.edges.get(i).map_or(Colour::Blue, |e| e.colour);
                boundary_edges.push((key(ring_ids[i], ring_ids[(i + 1) % n]), colour));
            }
            ring_colours.push(ring.edges.iter().map(|e| e.colour).collect());
            rings.push(ring_ids);
            start += n;
        }
        boundary_edges.sort_unstable_by_key(|&(k, _)| k);

        let vertex_count = tri.vertices.len();
        let mut directed = Vec::with_capacity(tri.triangles.len() * 3);
        for (t, triangle) in tri.triangles.iter().enumerate() {
            let [a, b, c] = triangle.vertices;
            if [a, b, c].iter().any(|&v| v as usize >= vertex_count) || a == b || b == c || a == c {
                return Err(Violation::BadIndex { triangle: t });
            }
            for i in 0..3 {
                let (p, q) = (triangle.vertices[i], triangle.vertices[(i + 1) % 3]);
                directed.push((key(p, q), t as u32, i as u8));
            }
        }
        directed.sort_unstable();
        Ok(Context {
            tri,
            boundary_count,
            rings,
            ring_colours,
            boundary_edges,
            directed,
        })
    }

    fn boundary_colour(&self, from: u32, to: u32) -> Option<Colour> {
        let k = key(from, to);
        self.boundary_edges
            .binary_search_by_key(&k, |&(k, _)| k)
            .ok()
            .map(|i| self.boundary_edges[i].1)
    }

    fn is_boundary_edge(&self, a: u32, b: u32) -> bool {
        self.boundary_colour(a, b).is_some() || self.boundary_colour(b, a).is_some()
    }

    /// Uses of the directed edge `from → to`: the range in `directed`.
    fn uses(&self, from: u32, to: u32) -> &[(u64, u32, u8)] {
        let k = key(from, to);
        let lo = self.directed.partition_point(|&(x, _, _)| x < k);
        let hi = self.directed.partition_point(|&(x, _, _)| x <= k);
        &self.directed[lo..hi]
    }

    /// The triangle using `from → to` and the vertex opposite that edge in it.
    fn triangle_on(&self, from: u32, to: u32) -> Option<(u32, u32)> {
        let &(_, t, i) = self.uses(from, to).first()?;
        let opposite = self.tri.triangles[t as usize].vertices[(i as usize + 2) % 3];
        Some((t, opposite))
    }

    fn colour(&self, v: u32) -> VertexColour {
        self.tri.vertices[v as usize].colour
    }

    fn vertex_colours(&self, region: &ColouredPolygon) -> Result<(), Violation> {
        let mut bits = vec![0u8; self.boundary_count];
        let mut lower = vec![None; self.boundary_count];
        let mut upper = vec![None; self.boundary_count];
        for ((ids, colours), ring) in self
            .rings
            .iter()
            .zip(&self.ring_colours)
            .zip(region.rings())
        {
            let n = ids.len();
            for i in 0..n {
                let bit = if colours[i] == Colour::Blue { 1 } else { 2 };
                bits[ids[i] as usize] |= bit;
                bits[ids[(i + 1) % n] as usize] |= bit;
                let v = &ring.vertices[i];
                let id = ids[i] as usize;
                lower[id] = lower[id].or(v.lower);
                upper[id] = upper[id].or(v.upper);
            }
        }
        for (index, v) in self.tri.vertices.iter().enumerate() {
            let (expected, places) = if index < self.boundary_count {
                let colour = match bits[index] {
                    1 => VertexColour::Blue,
                    2 => VertexColour::Red,
                    _ => VertexColour::Junction,
                };
                (colour, (lower[index], upper[index]))
            } else {
                (VertexColour::Green, (None, None))
            };
            if v.colour != expected {
                return Err(Violation::VertexColour {
                    index,
                    expected,
                    found: v.colour,
                });
            }
            if (v.lower, v.upper) != places {
                return Err(Violation::ContourPlace { index });
            }
        }
        Ok(())
    }

    fn tiles(
        &self,
        region: &ColouredPolygon,
        tolerance: &TilingTolerance,
    ) -> Result<(), Violation> {
        let position = |v: u32| self.tri.vertices[v as usize].position;
        let mut used = vec![false; self.tri.vertices.len()];
        let mut area = CompensatedSum::default();
        let mut rounding = 0.0;
        for (t, triangle) in self.tri.triangles.iter().enumerate() {
            let [a, b, c] = triangle.vertices.map(position);
            if orient2d(a, b, c) <= 0.0 {
                return Err(Violation::NotCounterClockwise { triangle: t });
            }
            let (ab, ac) = (b - a, c - a);
            area.add(ab.perp_dot(ac) / 2.0);
            rounding += ab.length() * ac.length();
            for (i, &v) in triangle.vertices.iter().enumerate() {
                used[v as usize] = true;
                let w = triangle.vertices[(i + 1) % 3];
                let expected = self.boundary_colour(v, w);
                if triangle.boundary[i] != expected {
                    return Err(Violation::BoundaryTag {
                        triangle: t,
                        edge: i,
                        expected,
                        found: triangle.boundary[i],
                    });
                }
            }
        }
        if let Some(index) = used.iter().position(|&u| !u) {
            return Err(Violation::UnusedVertex { index });
        }
        // Edge uses, one undirected edge at a time.
        for &(k, _, _) in &self.directed {
            let [a, b] = unkey(k);
            if a > b && !self.uses(b, a).is_empty() {
                continue; // counted from the other direction
            }
            let (forward, backward) = (self.uses(a, b).len(), self.uses(b, a).len());
            if self.boundary_colour(a, b).is_some() {
                if (forward, backward) != (1, 0) {
                    return Err(Violation::EdgeUse {
                        edge: [a, b],
                        kind: "boundary",
                        forward,
                        backward,
                    });
                }
            } else if self.boundary_colour(b, a).is_some() {
                return Err(Violation::EdgeUse {
                    edge: [b, a],
                    kind: "boundary",
                    forward: backward,
                    backward: forward,
                });
            } else if (forward, backward) != (1, 1) {
                return Err(Violation::EdgeUse {
                    edge: [a, b],
                    kind: "internal",
                    forward,
                    backward,
                });
            }
        }
        for &(k, _) in &self.boundary_edges {
            let [a, b] = unkey(k);
            if self.uses(a, b).len() != 1 {
                return Err(Violation::EdgeUse {
                    edge: [a, b],
                    kind: "boundary",
                    forward: self.uses(a, b).len(),
                    backward: self.uses(b, a).len(),
                });
            }
        }
        // The area, redundant with the exact checks above but cheap.
        let mut region_area = CompensatedSum::default();
        let mut region_rounding = 0.0;
        for ring in region.rings() {
            let Some(origin) = ring.vertices.first().map(|v| v.position) else {
                continue;
            };
            let n = ring.vertices.len();
            for i in 1..n.saturating_sub(1) {
                let p = ring.vertices[i].position - origin;
                let q = ring.vertices[i + 1].position - origin;
                region_area.add(p.perp_dot(q) / 2.0);
                region_rounding += p.length() * q.length();
            }
        }
        let (triangles, region_area) = (area.value(), region_area.value());
        // Each product term carries a few roundings (differences, products, sum).
        let rounding_bound = 8.0 * f64::EPSILON * (rounding + region_rounding);
        if (triangles - region_area).abs()
            > tolerance.relative_area * region_area.abs() + rounding_bound
        {
            return Err(Violation::Area {
                triangles,
                region: region_area,
            });
        }
        Ok(())
    }

    fn constraint_1(&self) -> Result<(), Violation> {
        let mut boundary_keys: Vec<(u64, u64)> = self.tri.vertices[..self.boundary_count]
            .iter()
            .map(|v| position_key(v.position))
            .collect();
        boundary_keys.sort_unstable();
        for (index, v) in self
            .tri
            .vertices
            .iter()
            .enumerate()
            .skip(self.boundary_count)
        {
            // Not at a boundary position ...
            if boundary_keys
                .binary_search(&position_key(v.position))
                .is_ok()
            {
                return Err(Violation::Constraint1 { index });
            }
            // ... and with a closed fan: every edge at it is used in both directions. With the
            // tiling this places it strictly inside (a point on a boundary edge would be covered
            // twice near that edge).
            let lo = self
                .directed
                .partition_point(|&(k, _, _)| k < key(index as u32, 0));
            let hi = self
                .directed
                .partition_point(|&(k, _, _)| k < key(index as u32 + 1, 0));
            if lo == hi {
                return Err(Violation::UnusedVertex { index });
            }
            for &(k, _, _) in &self.directed[lo..hi] {
                let [a, b] = unkey(k);
                if self.uses(b, a).is_empty() {
                    return Err(Violation::Constraint1 { index });
                }
            }
        }
        Ok(())
    }

    fn constraint_2(&self) -> Result<(), Violation> {
        for &(k, _, _) in &self.directed {
            let [a, b] = unkey(k);
            if a < b
                && self.colour(a) != VertexColour::Green
                && self.colour(b) != VertexColour::Green
                && !self.is_boundary_edge(a, b)
            {
                return Err(Violation::Constraint2 { edge: [a, b] });
            }
        }
        Ok(())
    }

    fn constraint_3(&self, rule: JunctionRule) -> Result<(), Violation> {
        for &(k, t, i) in &self.directed {
            let [a, b] = unkey(k);
            if a > b
                || self.colour(a) != VertexColour::Green
                || self.colour(b) != VertexColour::Green
            {
                continue;
            }
            let p = self.tri.triangles[t as usize].vertices[(i as usize + 2) % 3];
            let Some((_, q)) = self.triangle_on(b, a) else {
                continue; // a green edge on one triangle only: the tiling check reports it
            };
            if rule.conflicts(self.colour(p), self.colour(q)) {
                return Err(Violation::Constraint3 {
                    edge: [a, b],
                    opposite: [p, q],
                });
            }
        }
        Ok(())
    }

    fn junction_fans(&self) -> Result<(), Violation> {
        // A wedge of the region at a boundary vertex v runs counter-clockwise from an outgoing
        // boundary edge v → w to the next incoming one x → v. (At a pinch the two edges of a
        // wedge need not be consecutive in a ring, so walk the triangles rather than the rings.)
        for &(k, out_colour) in &self.boundary_edges {
            let [v, w] = unkey(k);
            let mut from = w;
            let mut green = false;
            let mut closed = false;
            for _ in 0..=self.tri.triangles.len() {
                let Some((_, x)) = self.triangle_on(v, from) else {
                    break;
                };
                if self.colour(x) == VertexColour::Green {
                    green = true;
                }
                if let Some(in_colour) = self.boundary_colour(x, v) {
                    closed = true;
                    if in_colour != out_colour && !green {
                        return Err(Violation::JunctionFan { vertex: v });
                    }
                    break;
                }
                from = x;
            }
            if !closed {
                // The fan does not close: the tiling check says why.
                return Err(Violation::JunctionFan { vertex: v });
            }
        }
        Ok(())
    }
}

fn position_key(p: DVec2) -> (u64, u64) {
    ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits())
}

/// The vertex contract with lift: the first vertices are the region's distinct boundary
/// positions in order of first occurrence, coloured Blue / Red / Junction by their incident
/// boundary edges and carrying the boundary vertex's contour places (first occurrence first);
/// every other vertex is a Green Steiner point without contour places.
pub fn vertex_colours(
    region: &ColouredPolygon,
    tri: &RegionTriangulation,
) -> Result<(), Violation> {
    Context::new(region, tri)?.vertex_colours(region)
}

/// The triangles tile the region exactly: every triangle counter-clockwise and non-degenerate
/// (exact), every boundary edge used exactly once and in its direction, every internal edge once
/// in each direction, boundary tags matching the region, every vertex used, and the total area
/// equal to the region's (to `tolerance`).
pub fn tiles_region(
    region: &ColouredPolygon,
    tri: &RegionTriangulation,
    tolerance: &TilingTolerance,
) -> Result<(), Violation> {
    Context::new(region, tri)?.tiles(region, tolerance)
}

/// Constraint 1: every Steiner point (green vertex) lies strictly inside the region. Checked as:
/// not at a boundary position, and every edge at it is used by two triangles. Together with
/// [`tiles_region`] this is exactly strict interiority.
pub fn constraint_1(region: &ColouredPolygon, tri: &RegionTriangulation) -> Result<(), Violation> {
    Context::new(region, tri)?.constraint_1()
}

/// Constraint 2: every internal edge (one that is not a boundary edge of the region) has at
/// least one green endpoint.
pub fn constraint_2(region: &ColouredPolygon, tri: &RegionTriangulation) -> Result<(), Violation> {
    Context::new(region, tri)?.constraint_2()
}

/// Constraint 3: for every edge with two green endpoints shared by two triangles, the two
/// unshared vertices are not both red or both blue (junctions count as `rule` says).
pub fn constraint_3(
    region: &ColouredPolygon,
    tri: &RegionTriangulation,
    rule: JunctionRule,
) -> Result<(), Violation> {
    Context::new(region, tri)?.constraint_3(rule)
}

/// In every wedge of the region at a boundary vertex that is bounded by a blue and a red boundary
/// edge, some internal edge from the vertex to a green vertex lies between the two (lift hangs
/// the junction's vertical triangle on it).
pub fn junction_fans(region: &ColouredPolygon, tri: &RegionTriangulation) -> Result<(), Violation> {
    Context::new(region, tri)?.junction_fans()
}

/// Every check above on an STCC result (T2), sharing the preparation.
pub fn check_all(
    region: &ColouredPolygon,
    tri: &RegionTriangulation,
    rule: JunctionRule,
) -> Result<(), Violation> {
    let context = Context::new(region, tri)?;
    context.vertex_colours(region)?;
    context.tiles(region, &TilingTolerance::default())?;
    context.constraint_1()?;
    context.constraint_2()?;
    context.constraint_3(rule)?;
    context.junction_fans()
}

/// The checks that apply to a plain triangulation (T1, no Steiner points): the vertex contract,
/// no Steiner points at all, and exact tiling.
pub fn check_plain(region: &ColouredPolygon, tri: &RegionTriangulation) -> Result<(), Violation> {
    let context = Context::new(region, tri)?;
    if tri.vertices.len() > context.boundary_count {
        return Err(Violation::Constraint1 {
            index: context.boundary_count,
        });
    }
    context.vertex_colours(region)?;
    context.tiles(region, &TilingTolerance::default())
}
