//! T1: spade's constrained Delaunay triangulation of one region, restricted to the region's
//! inside, as plain index arrays.

use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, InsertionError, Point2, Triangulation};
use strata_core::{
    Colour, ColouredPolygon, DVec2, RegionTriangle, RegionTriangulation, RegionVertex, StccStats,
    VertexColour,
};

use crate::StccError;
use crate::geometry::{angle_from_sin2, min_angle_sin2};

/// What lies along one edge of a T1 triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum EdgeKind {
    /// An internal edge, numbered `0..T1::internal_edges.len()`.
    Internal(u32),
    /// A boundary edge of the region, with its colour.
    Boundary(Colour),
}

impl EdgeKind {
    pub(crate) fn boundary_colour(self) -> Option<Colour> {
        match self {
            EdgeKind::Internal(_) => None,
            EdgeKind::Boundary(colour) => Some(colour),
        }
    }
}

/// T1 of one region: its triangles inside the region (counter-clockwise), what lies along each
/// triangle edge, and the coloured boundary vertices.
#[derive(Debug, Clone, Default)]
pub(crate) struct T1 {
    /// The distinct boundary positions in order of first occurrence, coloured.
    pub vertices: Vec<RegionVertex>,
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
    if total >= u32::MAX as usize {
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

/// Builds T1 of `region`.
pub(crate) fn build(region: &ColouredPolygon) -> Result<T1, StccError> {
    let total = check_rings(region)?;

    let mut points: Vec<Point2<f64>> = Vec::with_capacity(total);
    let mut occurrence_positions: Vec<DVec2> = Vec::with_capacity(total);
    let mut constraint_edges: Vec<[usize; 2]> = Vec::with_capacity(total);
    for ring in region.rings() {
        let start = points.len();
        let n = ring.vertices.len();
        for (i, v) in ring.vertices.iter().enumerate() {
            points.push(Point2::new(v.position.x, v.position.y));
            occurrence_positions.push(v.position);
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

    if cdt.num_inner_faces() == 0 {
        return Err(StccError::DegenerateRegion);
    }
    let distinct = cdt.num_vertices();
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

    // Occurrence → distinct vertex id. Without repeated positions spade kept every vertex in
    // input order; otherwise compute the same first-occurrence numbering.
    let ids: Vec<u32> = if distinct == total {
        (0..total as u32).collect()
    } else {
        let (ids, count) = distinct_ids(&occurrence_positions);
        if count != distinct {
            return Err(StccError::Internal(format!(
                "spade kept {distinct} distinct vertices, expected {count}"
            )));
        }
        ids
    };

    // Boundary vertices: first occurrence's contour places (later occurrences fill gaps), and
    // the colours of all incident boundary edges.
    let mut vertices: Vec<RegionVertex> = Vec::with_capacity(distinct);
    let mut colour_bits = vec![0u8; distinct];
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
            } else {
                let known = &mut vertices[id];
                known.lower = known.lower.or(v.lower);
                known.upper = known.upper.or(v.upper);
            }
            let bit = colour_bit(ring.edges[i].colour);
            colour_bits[id] |= bit;
            colour_bits[ids[occurrence + (i + 1) % n] as usize] |= bit;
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

    // Faces: their directed edges, and the face left of every directed edge (0 = outer face).
    let num_faces = cdt.num_all_faces();
    let mut face_edges = vec![[0u32; 3]; num_faces];
    let mut face_vertices = vec![[0u32; 3]; num_faces];
    let mut edge_face = vec![0u32; cdt.num_directed_edges()];
    for face in cdt.inner_faces() {
        let f = face.fix().index();
        let edges = face.adjacent_edges();
        for (i, e) in edges.iter().enumerate() {
            let d = e.fix().index();
            face_edges[f][i] = d as u32;
            face_vertices[f][i] = e.from().fix().index() as u32;
            edge_face[d] = f as u32;
        }
    }

    // Colour of every undirected edge that is a boundary edge (0: not a boundary edge), and the
    // directed edge of every boundary edge (region on its left).
    let mut edge_colour = vec![0u8; cdt.num_undirected_edges()];
    let mut boundary_directed: Vec<u32> = Vec::with_capacity(total);
    let mut occurrence = 0usize;
    for ring in region.rings() {
        let n = ring.vertices.len();
        for i in 0..n {
            let a = ids[occurrence + i] as usize;
            let b = ids[occurrence + (i + 1) % n] as usize;
            let edge = [
                ring.vertices[i].position,
                ring.vertices[(i + 1) % n].position,
            ];
            let handle = cdt
                .get_edge_from_neighbors(
                    FixedVertexHandle::from_index(a),
                    FixedVertexHandle::from_index(b),
                )
                .filter(|e| e.as_undirected().is_constraint_edge())
                .ok_or(StccError::VertexOnBoundaryEdge { edge })?;
            let d = handle.fix().index();
            let slot = &mut edge_colour[d >> 1];
            if *slot != 0 {
                return Err(StccError::DuplicateBoundaryEdge { edge });
            }
            *slot = colour_bit(ring.edges[i].colour);
            boundary_directed.push(d as u32);
        }
        occurrence += n;
    }
    if cdt.num_constraints() != total {
        // Every boundary edge was found as its own constraint edge and none twice, so spade can
        // only hold more constraints if it split one at a vertex — whose lookup failed above.
        return Err(StccError::Internal(format!(
            "spade holds {} constraint edges for {total} boundary edges",
            cdt.num_constraints()
        )));
    }

    // Inside by parity: flood fill from the outer face, flipping at every constraint edge.
    // Rings do not cross, so every vertex has an even number of constraint edges and the parity
    // is well defined.
    let mut inside = vec![false; num_faces];
    let mut visited = vec![false; num_faces];
    let mut stack: Vec<u32> = Vec::new();
    visited[0] = true;
    for e in cdt.convex_hull() {
        // One side of a hull edge is the outer face, the other an inner face.
        let d = e.fix().index();
        let f = (edge_face[d] + edge_face[d ^ 1]) as usize;
        if f != 0 && !visited[f] {
            visited[f] = true;
            inside[f] = edge_colour[d >> 1] != 0;
            stack.push(f as u32);
        }
    }
    while let Some(f) = stack.pop() {
        let f = f as usize;
        for &d in &face_edges[f] {
            let d = d as usize;
            let g = edge_face[d ^ 1] as usize;
            if !visited[g] {
                visited[g] = true;
                inside[g] = inside[f] ^ (edge_colour[d >> 1] != 0);
                stack.push(g as u32);
            }
        }
    }
    // Cross-check with orientation: every boundary edge has the region on its left.
    for (k, &d) in boundary_directed.iter().enumerate() {
        let d = d as usize;
        if !inside[edge_face[d] as usize] || inside[edge_face[d ^ 1] as usize] {
            return Err(StccError::WrongOrientation {
                edge: boundary_edge_positions(region, k),
            });
        }
    }

    // T1's triangles, with internal edges numbered in order of first encounter.
    let mut internal_id = vec![u32::MAX; cdt.num_undirected_edges()];
    let mut internal_edges: Vec<[u32; 2]> = Vec::with_capacity(total);
    let inside_count = inside.iter().filter(|&&x| x).count();
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(inside_count);
    let mut edges: Vec<[EdgeKind; 3]> = Vec::with_capacity(inside_count);
    let mut min_sin2 = f64::INFINITY;
    for f in 1..num_faces {
        if !inside[f] {
            continue;
        }
        let tri = face_vertices[f];
        let mut kinds = [EdgeKind::Internal(0); 3];
        for i in 0..3 {
            let u = (face_edges[f][i] >> 1) as usize;
            kinds[i] = match edge_colour[u] {
                BLUE_BIT => EdgeKind::Boundary(Colour::Blue),
                RED_BIT => EdgeKind::Boundary(Colour::Red),
                _ => {
                    if internal_id[u] == u32::MAX {
                        internal_id[u] = internal_edges.len() as u32;
                        internal_edges.push([tri[i], tri[(i + 1) % 3]]);
                    }
                    EdgeKind::Internal(internal_id[u])
                }
            };
        }
        let [a, b, c] = tri.map(|v| vertices[v as usize].position);
        min_sin2 = min_sin2.min(min_angle_sin2(a, b, c));
        triangles.push(tri);
        edges.push(kinds);
    }
    if triangles.is_empty() {
        return Err(StccError::DegenerateRegion);
    }
    Ok(T1 {
        vertices,
        triangles,
        edges,
        internal_edges,
        min_sin2,
    })
}
