//! T1: spade's constrained Delaunay triangulation of one region, restricted to the region's
//! inside, as plain index arrays.

use spade::handles::{FixedVertexHandle, OUTER_FACE};
use spade::{ConstrainedDelaunayTriangulation, InsertionError, Point2, Triangulation};
use strata_core::{
    Colour, ColouredPolygon, DVec2, RegionTriangle, RegionTriangulation, RegionVertex, StccStats,
    VertexColour,
};

use crate::StccError;
use crate::geometry::{angle_from_sin2, min_angle_sin2};

/// What lies along one edge of a T1 triangle: an internal edge with its number, or a boundary
/// edge with its colour. Packed in a `u32` (T1 has one per triangle corner, millions of them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct EdgeKind(u32);

const KIND_BLUE: u32 = u32::MAX - 1;
const KIND_RED: u32 = u32::MAX;

impl EdgeKind {
    /// Internal edge number `id` (< 2^31, see `MAX_BOUNDARY_VERTICES`).
    pub(crate) fn internal(id: u32) -> Self {
        EdgeKind(id)
    }

    /// A boundary edge of the given colour.
    pub(crate) fn boundary(colour: Colour) -> Self {
        EdgeKind(match colour {
            Colour::Blue => KIND_BLUE,
            Colour::Red => KIND_RED,
        })
    }

    /// The internal edge number, for an internal edge.
    pub(crate) fn internal_id(self) -> Option<u32> {
        (self.0 < KIND_BLUE).then_some(self.0)
    }

    /// The colour, for a boundary edge.
    pub(crate) fn boundary_colour(self) -> Option<Colour> {
        match self.0 {
            KIND_BLUE => Some(Colour::Blue),
            KIND_RED => Some(Colour::Red),
            _ => None,
        }
    }
}

/// T1 of one region: its triangles inside the region (counter-clockwise), what lies along each
/// triangle edge, and the coloured boundary vertices.
#[derive(Debug, Clone, Default)]
pub(crate) struct T1 {
    /// The distinct boundary positions in order of first occurrence, coloured.
    pub vertices: Vec<RegionVertex>,
    /// Their positions again, densely packed for the hot loops.
    pub positions: Vec<DVec2>,
    /// Triangles: vertex indices, counter-clockwise.
    pub triangles: Vec<[u32; 3]>,
    /// `edges[t][i]` lies along `triangles[t][i] → triangles[t][(i + 1) % 3]`.
    pub edges: Vec<[EdgeKind; 3]>,
    /// The endpoints of every internal edge, by internal edge number.
    pub internal_edges: Vec<[u32; 2]>,
    /// sin² of the smallest angle of T1 (see `geometry::min_angle_sin2`).
    pub min_sin2: f64,
}

impl T1 {
    /// T1 itself as a region triangulation (no Steiner points).
    pub(crate) fn into_plain(self) -> RegionTriangulation {
        let alpha = angle_from_sin2(self.min_sin2);
        let triangles = self
            .triangles
            .iter()
            .zip(&self.edges)
            .map(|(&vertices, edges)| RegionTriangle {
                vertices,
                boundary: edges.map(EdgeKind::boundary_colour),
            })
            .collect();
        RegionTriangulation {
            vertices: self.vertices,
            triangles,
            stats: StccStats {
                alpha_t1: alpha,
                min_angle_t2: alpha,
                ..StccStats::default()
            },
        }
    }
}

/// The largest region accepted. T1 of n boundary vertices has at most 2n internal edges and T2
/// at most 4n vertices; internal edge numbers must stay below 2^31 (see `EDGE_BOUNDARY`). 2^29
/// keeps every number and index comfortably in a `u32`.
pub(crate) const MAX_BOUNDARY_VERTICES: usize = 1 << 29;

const BLUE_BIT: u8 = 1;
const RED_BIT: u8 = 2;

fn colour_bit(colour: Colour) -> u8 {
    match colour {
        Colour::Blue => BLUE_BIT,
        Colour::Red => RED_BIT,
    }
}

fn check_rings(region: &ColouredPolygon) -> Result<usize, StccError> {
    let mut total = 0usize;
    for (r, ring) in region.rings().enumerate() {
        let n = ring.vertices.len();
        if ring.edges.len() != n {
            return Err(StccError::EdgeCountMismatch {
                ring: r,
                vertices: n,
                edges: ring.edges.len(),
            });
        }
        if n < 3 {
            return Err(StccError::TooFewVertices { ring: r, count: n });
        }
        for (i, v) in ring.vertices.iter().enumerate() {
            let p = v.position;
            for value in [p.x, p.y] {
                if let Err(e) = spade::validate_coordinate(value) {
                    return Err(StccError::InvalidCoordinate {
                        ring: r,
                        vertex: i,
                        position: p,
                        reason: match e {
                            InsertionError::NAN => "not a number",
                            InsertionError::TooLarge => "too large for exact predicates",
                            InsertionError::TooSmall => "too close to zero for exact predicates",
                        },
                    });
                }
            }
            if p == ring.vertices[(i + 1) % n].position {
                return Err(StccError::ZeroLengthEdge {
                    ring: r,
                    vertex: i,
                    position: p,
                });
            }
        }
        total += n;
    }
    if total > MAX_BOUNDARY_VERTICES {
        return Err(StccError::TooManyVertices { count: total });
    }
    Ok(total)
}

/// For every boundary occurrence (outer ring then holes), the index of its position among the
/// distinct positions in order of first occurrence; and the number of distinct positions.
///
/// This is the order spade's bulk loader keeps (it drops later duplicates and shifts the rest
/// down), so the result also maps occurrences to spade's vertex handles.
pub(crate) fn distinct_ids(positions: &[DVec2]) -> (Vec<u32>, usize) {
    // `+ 0.0` turns -0.0 into +0.0: spade (and `==`) treat them as one position.
    let key = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(positions[i as usize]), i));
    let mut representative = vec![0u32; positions.len()];
    let mut group_start = 0usize;
    for k in 0..order.len() {
        if key(positions[order[k] as usize]) != key(positions[order[group_start] as usize]) {
            group_start = k;
        }
        representative[order[k] as usize] = order[group_start];
    }
    let mut ids = vec![0u32; positions.len()];
    let mut count = 0u32;
    for i in 0..positions.len() {
        let rep = representative[i] as usize;
        if rep == i {
            ids[i] = count;
            count += 1;
        } else {
            ids[i] = ids[rep];
        }
    }
    (ids, count as usize)
}

/// The endpoints of boundary edge number `k` (counting over the outer ring, then the holes).
fn boundary_edge_positions(region: &ColouredPolygon, mut k: usize) -> [DVec2; 2] {
    for ring in region.rings() {
        let n = ring.vertices.len();
        if k < n {
            return [
                ring.vertices[k].position,
                ring.vertices[(k + 1) % n].position,
            ];
        }
        k -= n;
    }
    [DVec2::ZERO; 2]
}

// Per undirected CDT edge, one `u32`: `EDGE_UNNUMBERED` for an internal edge not met yet, its
// internal edge number (< 2^31) once met, or `EDGE_BOUNDARY` plus the bits below for a boundary
// edge. One array instead of several keeps the flood fill's random accesses down.
const EDGE_UNNUMBERED: u32 = u32::MAX;
const EDGE_BOUNDARY: u32 = 1 << 31;
/// The boundary edge's colour bits (`BLUE_BIT`, `RED_BIT`).
const EDGE_COLOUR: u32 = (BLUE_BIT | RED_BIT) as u32;
/// The boundary runs along the edge's odd half-edge (else its even one).
const EDGE_ODD: u32 = 4;

/// One inner face of spade's triangulation, copied out in a sequential pass.
#[derive(Debug, Clone, Copy, Default)]
struct FaceRecord {
    /// Vertex indices, counter-clockwise.
    corners: [u32; 3],
    /// Half-edge `i` runs from `corners[i]` to `corners[(i + 1) % 3]`.
    half_edges: [u32; 3],
    /// The face across half-edge `i` (spade's `OUTER_FACE`: the outer face).
    neighbours: [u32; 3],
    /// The flood fill has reached this face (kept in the record: the check then loads the
    /// record the fill will read next anyway).
    visited: bool,
}

fn positions_of(
    edge: spade::handles::DirectedEdgeHandle<'_, Point2<f64>, (), spade::CdtEdge<()>, ()>,
) -> [DVec2; 2] {
    edge.positions().map(|p| DVec2::new(p.x, p.y))
}

/// Builds T1 of `region`.
///
/// One bulk load; then one pass over spade's edges to find every boundary edge, and one flood
/// fill over the faces inside the region (never across a constraint edge), seeded from the
/// faces left of the boundary edges. The flood fails if it reaches the outer face or a face
/// right of a boundary edge, so what it marks is exactly the even-odd inside (faces alternate
/// inside/outside across every constraint edge, and the outer face is outside) — the parity
/// labelling, without visiting the faces outside.
pub(crate) fn build(region: &ColouredPolygon) -> Result<T1, StccError> {
    let total = check_rings(region)?;

    let mut points: Vec<Point2<f64>> = Vec::with_capacity(total);
    let mut constraint_edges: Vec<[usize; 2]> = Vec::with_capacity(total);
    for ring in region.rings() {
        let start = points.len();
        let n = ring.vertices.len();
        for (i, v) in ring.vertices.iter().enumerate() {
            points.push(Point2::new(v.position.x, v.position.y));
            constraint_edges.push([start + i, start + (i + 1) % n]);
        }
    }

    let mut conflicts: Vec<[usize; 2]> = Vec::new();
    let cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(points, constraint_edges, |e| {
            conflicts.push(e)
        })
        // Coordinates were validated above, so spade has nothing left to reject; keep the
        // conversion anyway rather than unwrap.
        .map_err(|_| StccError::DegenerateRegion)?;
    let vertex_position = |id: usize| {
        let p = cdt.vertex(FixedVertexHandle::from_index(id)).position();
        DVec2::new(p.x, p.y)
    };
    if let Some(&[a, b]) = conflicts.first() {
        return Err(StccError::CrossingBoundary {
            first: [vertex_position(a), vertex_position(b)],
            second: None,
        });
    }
    if cdt.num_inner_faces() == 0 {
        return Err(StccError::DegenerateRegion);
    }

    // Occurrence → distinct vertex id. Without repeated positions spade kept every vertex in
    // input order; otherwise compute the same first-occurrence numbering.
    let distinct = cdt.num_vertices();
    let ids: Vec<u32> = if distinct == total {
        (0..total as u32).collect()
    } else {
        let positions: Vec<DVec2> = region
            .rings()
            .flat_map(|r| r.vertices.iter().map(|v| v.position))
            .collect();
        let (ids, count) = distinct_ids(&positions);
        if count != distinct {
            return Err(StccError::Internal(format!(
                "spade kept {distinct} distinct vertices, expected {count}"
            )));
        }
        ids
    };

    // Boundary vertices: first occurrence's contour places (later occurrences fill gaps), and
    // the colours of all incident boundary edges. Also, per occurrence, its edge's end vertex.
    let mut vertices: Vec<RegionVertex> = Vec::with_capacity(distinct);
    let mut positions: Vec<DVec2> = Vec::with_capacity(distinct);
    let mut colour_bits = vec![0u8; distinct];
    let mut edge_end: Vec<u32> = Vec::with_capacity(total);
    let mut edge_colour_bit: Vec<u8> = Vec::with_capacity(total);
    let mut occurrence = 0usize;
    for ring in region.rings() {
        let n = ring.vertices.len();
        for (i, v) in ring.vertices.iter().enumerate() {
            let id = ids[occurrence + i] as usize;
            if id == vertices.len() {
                vertices.push(RegionVertex {
                    position: v.position,
                    colour: VertexColour::Green, // set below
                    lower: v.lower,
                    upper: v.upper,
                });
                positions.push(v.position);
            } else {
                let known = &mut vertices[id];
                known.lower = known.lower.or(v.lower);
                known.upper = known.upper.or(v.upper);
            }
            let end = ids[occurrence + (i + 1) % n];
            let bit = colour_bit(ring.edges[i].colour);
            colour_bits[id] |= bit;
            colour_bits[end as usize] |= bit;
            edge_end.push(end);
            edge_colour_bit.push(bit);
        }
        occurrence += n;
    }
    for (v, &bits) in vertices.iter_mut().zip(&colour_bits) {
        v.colour = match bits {
            BLUE_BIT => VertexColour::Blue,
            RED_BIT => VertexColour::Red,
            _ => VertexColour::Junction,
        };
    }

    // Occurrences by start vertex (counting sort), to match spade's constraint edges to them.
    let mut first_out = vec![0u32; distinct + 1];
    for &id in &ids {
        first_out[id as usize + 1] += 1;
    }
    for k in 0..distinct {
        first_out[k + 1] += first_out[k];
    }
    let mut out_occurrences = vec![0u32; total];
    let mut cursor = first_out.clone();
    for (occ, &id) in ids.iter().enumerate() {
        out_occurrences[cursor[id as usize] as usize] = occ as u32;
        cursor[id as usize] += 1;
    }
    drop(cursor);

    // One sequential pass over spade's edges. (1) Every constraint edge must be exactly one
    // boundary edge. (2) Every inner face gets a compact record of its corners, half-edges and
    // neighbours, read from the half-edges' own entries: the flood fill below then never walks
    // spade's scattered structure. A face's half-edges are slotted by the smallest index among
    // them (slot 0), its successor (slot 1) and its predecessor (slot 2) — which each half-edge
    // can tell from its own `next` and `prev` — so the record comes out counter-clockwise.
    let outer = OUTER_FACE.index();
    let mut edge_info = vec![EDGE_UNNUMBERED; cdt.num_undirected_edges()];
    let mut faces = vec![FaceRecord::default(); cdt.num_all_faces()];
    let mut occurrence_matched = vec![false; total];
    let mut seed_faces: Vec<u32> = vec![0; total];
    let mut matched = 0usize;
    for edge in cdt.undirected_edges() {
        let d = edge.as_directed();
        for h in [d, d.rev()] {
            let f = h.face().fix().index();
            if f == outer {
                continue;
            }
            let (index, next, prev) = (
                h.fix().index() as u32,
                h.next().fix().index() as u32,
                h.prev().fix().index() as u32,
            );
            let smallest = index.min(next).min(prev);
            let slot = if index == smallest {
                0
            } else if prev == smallest {
                1
            } else {
                2
            };
            let record = &mut faces[f];
            record.corners[slot] = h.from().fix().index() as u32;
            record.half_edges[slot] = index;
            record.neighbours[slot] = h.rev().face().fix().index() as u32;
        }
        if !edge.is_constraint_edge() {
            continue;
        }
        let (u, v) = (d.from().fix().index(), d.to().fix().index());
        let find = |from: usize, to: usize| {
            let range = first_out[from] as usize..first_out[from + 1] as usize;
            out_occurrences[range].iter().copied().find(|&occ| {
                edge_end[occ as usize] as usize == to && !occurrence_matched[occ as usize]
            })
        };
        let (occ, half) = if let Some(occ) = find(u, v) {
            (occ, d)
        } else if let Some(occ) = find(v, u) {
            (occ, d.rev())
        } else {
            // A constraint piece that is no boundary edge: spade split a boundary edge at a
            // vertex lying on it.
            return Err(StccError::VertexOnBoundaryEdge {
                edge: positions_of(d),
            });
        };
        let fixed = half.fix();
        occurrence_matched[occ as usize] = true;
        seed_faces[occ as usize] = half.face().fix().index() as u32;
        edge_info[fixed.as_undirected().index()] = EDGE_BOUNDARY
            | u32::from(edge_colour_bit[occ as usize])
            | if fixed.index() & 1 == 1 { EDGE_ODD } else { 0 };
        matched += 1;
    }
    if matched != total {
        let occ = occurrence_matched.iter().position(|&m| !m).unwrap_or(0);
        let edge = boundary_edge_positions(region, occ);
        // Another occurrence with the same endpoints took the CDT edge: a repeated edge.
        // Otherwise the edge is missing because spade split it at a vertex.
        let (a, b) = (ids[occ], edge_end[occ]);
        let same = |x: u32, y: u32| {
            out_occurrences[first_out[x as usize] as usize..first_out[x as usize + 1] as usize]
                .iter()
                .any(|&o| o as usize != occ && edge_end[o as usize] == y)
        };
        return Err(if same(a, b) || same(b, a) {
            StccError::DuplicateBoundaryEdge { edge }
        } else {
            StccError::VertexOnBoundaryEdge { edge }
        });
    }
    drop(out_occurrences);
    drop(first_out);

    // The flood fill. Triangles come out in flood order, internal edges are numbered when first
    // met.
    faces[outer].visited = true; // never enter the outer face
    let mut stack: Vec<u32> = Vec::new();
    let mut internal_edges: Vec<[u32; 2]> = Vec::with_capacity(total);
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(total);
    let mut edges: Vec<[EdgeKind; 3]> = Vec::with_capacity(total);
    let mut min_sin2 = f64::INFINITY;
    for (seed_occurrence, &seed) in seed_faces.iter().enumerate() {
        let wrong_orientation = || StccError::WrongOrientation {
            edge: boundary_edge_positions(region, seed_occurrence),
        };
        if seed as usize == outer {
            return Err(wrong_orientation());
        }
        if faces[seed as usize].visited {
            continue;
        }
        faces[seed as usize].visited = true;
        stack.push(seed);
        while let Some(f) = stack.pop() {
            let record = faces[f as usize];
            let tri = record.corners;
            let mut kinds = [EdgeKind::internal(0); 3];
            for i in 0..3 {
                let half = record.half_edges[i];
                let u = (half >> 1) as usize;
                let info = edge_info[u];
                kinds[i] = if info != EDGE_UNNUMBERED && info & EDGE_BOUNDARY != 0 {
                    // A boundary edge: this face must lie on its left.
                    if (info & EDGE_ODD != 0) != (half & 1 == 1) {
                        let (a, b) = (tri[i] as usize, tri[(i + 1) % 3] as usize);
                        return Err(StccError::WrongOrientation {
                            edge: [positions[b], positions[a]],
                        });
                    }
                    EdgeKind::boundary(if info & EDGE_COLOUR == u32::from(BLUE_BIT) {
                        Colour::Blue
                    } else {
                        Colour::Red
                    })
                } else {
                    let g = record.neighbours[i] as usize;
                    if g == outer {
                        // Reached the outer face without crossing the boundary.
                        return Err(wrong_orientation());
                    }
                    if !faces[g].visited {
                        faces[g].visited = true;
                        stack.push(g as u32);
                    }
                    if info == EDGE_UNNUMBERED {
                        edge_info[u] = internal_edges.len() as u32;
                        internal_edges.push([tri[i], tri[(i + 1) % 3]]);
                        EdgeKind::internal(edge_info[u])
                    } else {
                        EdgeKind::internal(info)
                    }
                };
            }
            let [a, b, c] = tri.map(|v| positions[v as usize]);
            min_sin2 = min_sin2.min(min_angle_sin2(a, b, c));
            triangles.push(tri);
            edges.push(kinds);
        }
    }
    if triangles.is_empty() {
        return Err(StccError::DegenerateRegion);
    }
    Ok(T1 {
        vertices,
        positions,
        triangles,
        edges,
        internal_edges,
        min_sin2,
    })
}
