//! Steps 2a, 2b and 2c of paper §2: T1 → T2, written directly as index arrays.
//!
//! Everything here is local to one T1 triangle: 2a puts one green midpoint on every internal
//! T1 edge (shared by the two triangles along it), 2b replaces each T1 triangle by a fixed
//! pattern over its corners and midpoints, and 2c only ever splits an edge that lies inside the
//! T1 triangle whose case-(ii) midline it repairs. No CDT is rebuilt and nothing is inserted into
//! spade.

use strata_core::{
    Colour, DVec2, RegionTriangle, RegionTriangulation, RegionVertex, StccStats, VertexColour,
    orient2d,
};

use crate::cdt::{EdgeKind, T1};
use crate::geometry::{angle_from_sin2, incentre, midpoint, min_angle_sin2};
use crate::{JunctionRule, StccError};

/// A case-(ii) midline that violates constraint 3, waiting for step 2c.
#[derive(Debug, Clone, Copy)]
struct IllegalMidline {
    /// The trapezoid piece that shares the midline (the triangle `t` of the paper).
    with_midline: u32,
    /// The other trapezoid piece: it shares the diagonal with `with_midline`.
    other: u32,
    /// The diagonal, the edge `e` of the paper that 2c splits.
    diagonal: [u32; 2],
}

/// Output under construction.
struct Builder {
    vertices: Vec<RegionVertex>,
    triangles: Vec<RegionTriangle>,
    /// Some Steiner point was not exactly representable: orientations need an exact re-check.
    inexact: bool,
}

fn green(position: DVec2) -> RegionVertex {
    RegionVertex {
        position,
        colour: VertexColour::Green,
        lower: None,
        upper: None,
    }
}

impl Builder {
    #[inline]
    fn position(&self, v: u32) -> DVec2 {
        self.vertices[v as usize].position
    }

    #[inline]
    fn colour(&self, v: u32) -> VertexColour {
        self.vertices[v as usize].colour
    }

    #[inline]
    fn push(&mut self, vertices: [u32; 3], boundary: [Option<Colour>; 3]) -> u32 {
        let index = self.triangles.len() as u32;
        self.triangles.push(RegionTriangle { vertices, boundary });
        index
    }

    fn push_green_midpoint(&mut self, a: u32, b: u32) -> u32 {
        let (m, exact) = midpoint(self.position(a), self.position(b));
        self.inexact |= !exact;
        let index = self.vertices.len() as u32;
        self.vertices.push(green(m));
        index
    }

    fn min_sin2(&self, tri: [u32; 3]) -> f64 {
        let [a, b, c] = tri.map(|v| self.position(v));
        min_angle_sin2(a, b, c)
    }

    /// Splits edge `from → to` of triangle `t` at vertex `d` (on that edge): `t` becomes
    /// `(from, d, opposite)` and `(d, to, opposite)` is appended. Boundary tags follow the edges.
    fn split_triangle_edge(&mut self, t: u32, from: u32, d: u32) {
        let tri = self.triangles[t as usize];
        let Some(i) = (0..3).find(|&i| tri.vertices[i] == from) else {
            return;
        };
        let [x, y, z] = [0, 1, 2].map(|k| tri.vertices[(i + k) % 3]);
        let [bxy, byz, bzx] = [0, 1, 2].map(|k| tri.boundary[(i + k) % 3]);
        self.triangles[t as usize] = RegionTriangle {
            vertices: [x, d, z],
            boundary: [bxy, None, bzx],
        };
        self.push([d, y, z], [bxy, byz, None]);
    }
}

/// T2 of a region from its T1 (paper §2 step 2).
pub(crate) fn repair(t1: &T1, rule: JunctionRule) -> Result<RegionTriangulation, StccError> {
    let boundary_count = t1.vertices.len();
    let midpoint_count = t1.internal_edges.len();
    let mut b = Builder {
        vertices: Vec::with_capacity(boundary_count + midpoint_count + midpoint_count / 8),
        triangles: Vec::with_capacity(t1.triangles.len() * 3 + 16),
        inexact: false,
    };
    b.vertices.extend_from_slice(&t1.vertices);

    // Step 2a. In T1 every vertex is a boundary vertex, hence not green, so every internal edge
    // violates constraint 2 and gets a green midpoint. Internal edge `j`'s midpoint is vertex
    // `boundary_count + j`.
    for &[p, q] in &t1.internal_edges {
        debug_assert!(
            b.colour(p) != VertexColour::Green && b.colour(q) != VertexColour::Green,
            "T1 has no green vertices"
        );
        b.push_green_midpoint(p, q);
    }
    let midpoint_of = |kind: EdgeKind| match kind {
        EdgeKind::Internal(j) => Some(boundary_count as u32 + j),
        EdgeKind::Boundary(_) => None,
    };

    // Step 2b, one T1 triangle at a time; case (ii) midlines that violate constraint 3 are
    // collected for 2c.
    let mut illegal: Vec<IllegalMidline> = Vec::new();
    let mut steiner_extra = 0usize;
    for (&tri, kinds) in t1.triangles.iter().zip(&t1.edges) {
        // `mids[i]` is Some exactly for the internal edges, so the `unwrap_or(0)`s below (on
        // edges the count says are internal) never take their default.
        let mids = kinds.map(midpoint_of);
        let tags = kinds.map(EdgeKind::boundary_colour);
        let illegal_edges = mids.iter().filter(|m| m.is_some()).count();
        match illegal_edges {
            0 => {
                if tags[0] == tags[1] && tags[1] == tags[2] {
                    // One colour: constraints 1–3 hold without a Steiner point.
                    b.push(tri, tags);
                } else {
                    // A whole region (or pinched lobe) that is one mixed triangle: the paper adds
                    // nothing, but its junction corners need an internal edge to a green vertex.
                    split_at_incentre(&mut b, tri, tags)?;
                    steiner_extra += 1;
                }
            }
            1 => {
                // (i) Join the midpoint of the illegal edge to the opposite vertex.
                let i = (0..3).find(|&i| mids[i].is_some()).unwrap_or(0);
                let m = mids[i].unwrap_or(0);
                let [v, w, o] = [0, 1, 2].map(|k| tri[(i + k) % 3]);
                b.push([v, m, o], [None, None, tags[(i + 2) % 3]]);
                b.push([m, w, o], [None, tags[(i + 1) % 3], None]);
            }
            2 => {
                // (ii) Rotate so that the legal (boundary) edge is v2 → v0 and v1 is the apex.
                let legal = (0..3).find(|&i| mids[i].is_none()).unwrap_or(0);
                let j = (legal + 1) % 3;
                let [v0, v1, v2] = [0, 1, 2].map(|k| tri[(j + k) % 3]);
                let (m0, m1) = (mids[j].unwrap_or(0), mids[(j + 1) % 3].unwrap_or(0));
                let base = tags[legal];
                b.push([m0, v1, m1], [None; 3]);
                // The trapezoid v0 m0 m1 v2, cut by the diagonal that maximises the smaller
                // angle (ties: v0–m1).
                let via_v0 = b.min_sin2([v0, m0, m1]).min(b.min_sin2([v0, m1, v2]));
                let via_v2 = b.min_sin2([v0, m0, v2]).min(b.min_sin2([m0, m1, v2]));
                let (with_midline, other, unshared, diagonal) = if via_v0 >= via_v2 {
                    let p = b.push([v0, m0, m1], [None; 3]);
                    let q = b.push([v0, m1, v2], [None, None, base]);
                    (p, q, v0, [v0, m1])
                } else {
                    let p = b.push([m0, m1, v2], [None; 3]);
                    let q = b.push([v0, m0, v2], [None, None, base]);
                    (p, q, v2, [m0, v2])
                };
                // The midline m0–m1 is green–green; its opposite vertices are v1 (corner) and
                // `unshared` (trapezoid piece).
                if rule.conflicts(b.colour(v1), b.colour(unshared)) {
                    illegal.push(IllegalMidline {
                        with_midline,
                        other,
                        diagonal,
                    });
                }
            }
            _ => {
                // (iii) The midpoint triangle; all three edges of the T1 triangle are internal.
                let [m0, m1, m2] = mids.map(|m| m.unwrap_or(0));
                let [v0, v1, v2] = tri;
                b.push([v0, m0, m2], [None; 3]);
                b.push([m0, v1, m1], [None; 3]);
                b.push([m2, m1, v2], [None; 3]);
                b.push([m0, m1, m2], [None; 3]);
            }
        }
    }

    // Step 2c. The worklist is every case-(ii) midline whose opposite vertices conflict; by the
    // argument below no other green–green edge of T2 can be illegal, and no repair creates one,
    // so the loop runs exactly `illegal.len()` (≤ number of T1 triangles) times and terminates.
    //
    // Green–green edges after 2b: 2a's half edges and (i)'s edges have a boundary endpoint; (iii)'s
    // midlines all border the all-green middle triangle, so they are legal; only (ii)'s midline
    // m0–m1 may be illegal. Repair: t = the trapezoid piece sharing the midline, e = its
    // diagonal (an edge of t other than the midline, strictly inside the T1 triangle, so never a
    // boundary edge — constraint 1), D = midpoint of e joined to the opposite vertices of both
    // pieces sharing e. Afterwards the midline borders the all-green triangle (m0, m1, D); the new
    // green–green edges D–m0 / D–m1 each border a triangle whose third vertex is green; and every
    // old edge whose opposite vertex changed now sees D, which is green. So the repaired edge is
    // legal, no new illegal edge appears, and the two pieces are touched by no other item.
    let steiner_repairs = illegal.len();
    for item in &illegal {
        let [p, q] = item.diagonal;
        let d = b.push_green_midpoint(p, q);
        // In each piece the diagonal runs one way; split it from its `from` end.
        for t in [item.with_midline, item.other] {
            let tri = b.triangles[t as usize].vertices;
            let from = (0..3)
                .find(|&i| {
                    let (x, y) = (tri[i], tri[(i + 1) % 3]);
                    (x == p && y == q) || (x == q && y == p)
                })
                .map(|i| tri[i]);
            if let Some(from) = from {
                b.split_triangle_edge(t, from, d);
            } else {
                return Err(StccError::Internal(
                    "2c: diagonal not found in its trapezoid piece".into(),
                ));
            }
        }
    }

    if b.inexact {
        // Some midpoint was rounded: make sure no triangle flipped or collapsed.
        for tri in &b.triangles {
            let [p, q, r] = tri.vertices.map(|v| b.position(v));
            if orient2d(p, q, r) <= 0.0 {
                let centre = (p + q + r) / 3.0;
                return Err(StccError::Precision { position: centre });
            }
        }
    }

    let min_sin2_t2 = b
        .triangles
        .iter()
        .map(|tri| b.min_sin2(tri.vertices))
        .fold(f64::INFINITY, f64::min);
    let stats = StccStats {
        alpha_t1: angle_from_sin2(t1.min_sin2),
        min_angle_t2: angle_from_sin2(min_sin2_t2),
        steiner_midpoints: midpoint_count,
        steiner_repairs,
        steiner_extra,
    };
    Ok(RegionTriangulation {
        vertices: b.vertices,
        triangles: b.triangles,
        stats,
    })
}

/// Splits an all-boundary triangle at its incentre (angles halved: the smallest new angle is
/// exactly half the triangle's smallest).
fn split_at_incentre(
    b: &mut Builder,
    tri: [u32; 3],
    tags: [Option<Colour>; 3],
) -> Result<(), StccError> {
    let [p, q, r] = tri.map(|v| b.position(v));
    let centre = incentre(p, q, r);
    if orient2d(p, q, centre) <= 0.0
        || orient2d(q, r, centre) <= 0.0
        || orient2d(r, p, centre) <= 0.0
    {
        return Err(StccError::Precision { position: centre });
    }
    let g = b.vertices.len() as u32;
    b.vertices.push(green(centre));
    let [v0, v1, v2] = tri;
    b.push([v0, v1, g], [tags[0], None, None]);
    b.push([v1, v2, g], [tags[1], None, None]);
    b.push([v2, v0, g], [tags[2], None, None]);
    Ok(())
}
