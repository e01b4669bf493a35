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
    /// The vertex positions again, densely packed for the hot loop.
    positions: Vec<DVec2>,
    triangles: Vec<RegionTriangle>,
    /// sin² of the smallest angle over the triangles of T2 so far.
    min_sin2: f64,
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
        self.positions[v as usize]
    }

    #[inline]
    fn colour(&self, v: u32) -> VertexColour {
        self.vertices[v as usize].colour
    }

    #[inline]
    fn sin2(&self, tri: [u32; 3]) -> f64 {
        let [a, b, c] = tri.map(|v| self.position(v));
        min_angle_sin2(a, b, c)
    }

    /// Appends a triangle of T2 whose smallest angle has sine² `sin2`.
    #[inline]
    fn push(&mut self, vertices: [u32; 3], boundary: [Option<Colour>; 3], sin2: f64) -> u32 {
        let index = self.triangles.len() as u32;
        self.triangles.push(RegionTriangle { vertices, boundary });
        self.min_sin2 = self.min_sin2.min(sin2);
        index
    }

    /// Appends a triangle of T2, measuring it.
    #[inline]
    fn push_measured(&mut self, vertices: [u32; 3], boundary: [Option<Colour>; 3]) -> u32 {
        let sin2 = self.sin2(vertices);
        self.push(vertices, boundary, sin2)
    }

    fn push_green(&mut self, position: DVec2) -> u32 {
        let index = self.vertices.len() as u32;
        self.vertices.push(green(position));
        self.positions.push(position);
        index
    }

    fn push_green_midpoint(&mut self, a: u32, b: u32) -> u32 {
        let (m, exact) = midpoint(self.position(a), self.position(b));
        self.inexact |= !exact;
        self.push_green(m)
    }

    /// Splits edge `from → to` of triangle `t` at vertex `d` (on that edge): `t` becomes
    /// `(from, d, opposite)` and `(d, to, opposite)` is appended. Boundary tags follow the edges.
    /// Returns false when `t` has no edge starting at `from`.
    fn split_triangle_edge(&mut self, t: u32, from: u32, d: u32) -> bool {
        let tri = self.triangles[t as usize];
        let Some(i) = (0..3).find(|&i| tri.vertices[i] == from) else {
            return false;
        };
        let [x, y, z] = [0, 1, 2].map(|k| tri.vertices[(i + k) % 3]);
        let [bxy, byz, bzx] = [0, 1, 2].map(|k| tri.boundary[(i + k) % 3]);
        let first = [x, d, z];
        let sin2 = self.sin2(first);
        self.min_sin2 = self.min_sin2.min(sin2);
        self.triangles[t as usize] = RegionTriangle {
            vertices: first,
            boundary: [bxy, None, bzx],
        };
        self.push_measured([d, y, z], [bxy, byz, None]);
        true
    }
}

/// T2 of a region from its T1 (paper §2 step 2).
pub(crate) fn repair(t1: T1, rule: JunctionRule) -> Result<RegionTriangulation, StccError> {
    let T1 {
        mut vertices,
        mut positions,
        triangles,
        edges,
        internal_edges,
        min_sin2: t1_min_sin2,
    } = t1;
    let boundary_count = vertices.len();
    let midpoint_count = internal_edges.len();
    // Exact sizes: 2a adds one vertex per internal edge; 2b makes 1–4 triangles per T1 triangle
    // (3 with an incentre); 2c adds one vertex and two triangles per case-(ii) triangle at most.
    let (mut max_triangles, mut max_extra_vertices) = (0usize, 0usize);
    for kinds in &edges {
        let internal = kinds.iter().filter(|k| k.internal_id().is_some()).count();
        max_triangles += [3, 2, 5, 4][internal];
        max_extra_vertices += usize::from(internal == 0 || internal == 2);
    }
    // The boundary vertices stay where they are; the Steiner points are appended.
    vertices.reserve_exact(midpoint_count + max_extra_vertices);
    positions.reserve_exact(midpoint_count + max_extra_vertices);
    let mut b = Builder {
        vertices,
        positions,
        triangles: Vec::with_capacity(max_triangles),
        min_sin2: f64::INFINITY,
        inexact: false,
    };

    // Step 2a. In T1 every vertex is a boundary vertex, hence not green, so every internal edge
    // violates constraint 2 and gets a green midpoint. Internal edge `j`'s midpoint is vertex
    // `boundary_count + j`.
    for &[p, q] in &internal_edges {
        debug_assert!(
            b.colour(p) != VertexColour::Green && b.colour(q) != VertexColour::Green,
            "T1 has no green vertices"
        );
        b.push_green_midpoint(p, q);
    }
    let midpoint_of = |kind: EdgeKind| kind.internal_id().map(|j| boundary_count as u32 + j);

    // Step 2b, one T1 triangle at a time; case (ii) midlines that violate constraint 3 are
    // collected for 2c.
    let mut illegal: Vec<IllegalMidline> = Vec::new();
    let mut steiner_extra = 0usize;
    for (&tri, kinds) in triangles.iter().zip(&edges) {
        // `mids[i]` is Some exactly for the internal edges, so the `unwrap_or(0)`s below (on
        // edges the count says are internal) never take their default.
        let mids = kinds.map(midpoint_of);
        let tags = kinds.map(EdgeKind::boundary_colour);
        let illegal_edges = mids.iter().filter(|m| m.is_some()).count();
        match illegal_edges {
            0 => {
                // A whole region (or pinched lobe) that is one triangle. The paper adds nothing.
                // Mixed colours: its junction corners need an internal edge to a green vertex.
                // One colour: constraints 1–3 would hold as it is, but the lifted triangle would
                // lie flat in the slice plane, while every larger region bounded by one slice
                // rises to a tent; a green point makes it close the same way.
                split_at_incentre(&mut b, tri, tags)?;
                steiner_extra += 1;
            }
            1 => {
                // (i) Join the midpoint of the illegal edge to the opposite vertex.
                let i = (0..3).find(|&i| mids[i].is_some()).unwrap_or(0);
                let m = mids[i].unwrap_or(0);
                let [v, w, o] = [0, 1, 2].map(|k| tri[(i + k) % 3]);
                b.push_measured([v, m, o], [None, None, tags[(i + 2) % 3]]);
                b.push_measured([m, w, o], [None, tags[(i + 1) % 3], None]);
            }
            2 => {
                // (ii) Rotate so that the legal (boundary) edge is v2 → v0 and v1 is the apex.
                let legal = (0..3).find(|&i| mids[i].is_none()).unwrap_or(0);
                let j = (legal + 1) % 3;
                let [v0, v1, v2] = [0, 1, 2].map(|k| tri[(j + k) % 3]);
                let (m0, m1) = (mids[j].unwrap_or(0), mids[(j + 1) % 3].unwrap_or(0));
                let base = tags[legal];
                // The corner triangle is similar to the T1 triangle.
                b.push_measured([m0, v1, m1], [None; 3]);
                // The trapezoid v0 m0 m1 v2, cut by the diagonal that maximises the smaller
                // angle (ties: v0–m1).
                let (a0, a1) = (b.sin2([v0, m0, m1]), b.sin2([v0, m1, v2]));
                let (c0, c1) = (b.sin2([v0, m0, v2]), b.sin2([m0, m1, v2]));
                let via_v0 = a0.min(a1) >= c0.min(c1);
                let (pieces, sin2s, unshared, diagonal) = if via_v0 {
                    ([[v0, m0, m1], [v0, m1, v2]], [a0, a1], v0, [v0, m1])
                } else {
                    ([[m0, m1, v2], [v0, m0, v2]], [c1, c0], v2, [m0, v2])
                };
                // The midline m0–m1 is green–green; its opposite vertices are v1 (corner) and
                // `unshared` (the trapezoid piece `pieces[0]`). If they conflict, 2c replaces both
                // pieces, so only measure them when they stay.
                let conflict = rule.conflicts(b.colour(v1), b.colour(unshared));
                let sin2s = if conflict { [f64::INFINITY; 2] } else { sin2s };
                let with_midline = b.push(pieces[0], [None; 3], sin2s[0]);
                let other = b.push(pieces[1], [None, None, base], sin2s[1]);
                if conflict {
                    illegal.push(IllegalMidline {
                        with_midline,
                        other,
                        diagonal,
                    });
                }
            }
            _ => {
                // (iii) The midpoint triangle; all three edges of the T1 triangle are internal.
                // All four pieces are similar to the T1 triangle.
                let [m0, m1, m2] = mids.map(|m| m.unwrap_or(0));
                let [v0, v1, v2] = tri;
                let sin2 = b.sin2([m0, m1, m2]);
                b.push([v0, m0, m2], [None; 3], sin2);
                b.push([m0, v1, m1], [None; 3], sin2);
                b.push([m2, m1, v2], [None; 3], sin2);
                b.push([m0, m1, m2], [None; 3], sin2);
            }
        }
    }
    // Step 2c. The worklist is every case-(ii) midline whose opposite vertices conflict; by the
    // argument below no other green–green edge of T2 can be illegal, and no repair creates one,
    // so the loop runs exactly `illegal.len()` (≤ number of T1 triangles) times and terminates.
    //
    // Green–green edges after 2b: 2a's half edges, (i)'s new edges and (ii)'s diagonals all have
    // a T1 (non-green) endpoint; (iii)'s midlines all border the all-green middle triangle, so
    // they are legal; only (ii)'s midline m0–m1 may be illegal. Repair, one of the choices the
    // paper allows: t = the trapezoid piece sharing the midline, e = its diagonal, D = midpoint
    // of e joined to the opposite vertices of both pieces sharing e. (Any edge of t other than
    // the midline joins a green vertex to t's third vertex, so it is never a boundary edge and D
    // is strictly inside: constraint 1. The diagonal is moreover inside the T1 triangle, so every
    // repair stays inside its own T1 triangle and no triangle is split twice: that is what keeps
    // the angle bound, see docs/QUALITY.md.) Afterwards the midline borders the all-green
    // triangle (m0, m1, D); the new green–green edges D–m0 / D–m1 each border a triangle whose
    // third vertex is green; every old edge whose opposite vertex changed now sees D, which is
    // green. So the repaired edge is legal, no new illegal edge appears, and the two pieces are
    // touched by no other item.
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
            if !from.is_some_and(|from| b.split_triangle_edge(t, from, d)) {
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

    let stats = StccStats {
        alpha_t1: angle_from_sin2(t1_min_sin2),
        min_angle_t2: angle_from_sin2(b.min_sin2),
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
    let g = b.push_green(centre);
    let [v0, v1, v2] = tri;
    b.push_measured([v0, v1, g], [tags[0], None, None]);
    b.push_measured([v1, v2, g], [tags[1], None, None]);
    b.push_measured([v2, v0, g], [tags[2], None, None]);
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The angle bound of each local pattern, swept over all triangle shapes.
    use super::*;
    use std::f64::consts::PI;
    use strata_core::{DVec2, RegionVertex, VertexColour};

    /// T1 made of the single triangle (0,0) (1,0) apex, CCW, with internal edges where
    /// `internal[i]`; every vertex blue, so that every case-(ii) midline needs 2c.
    fn single(apex: DVec2, internal: [bool; 3]) -> T1 {
        let corners = [DVec2::ZERO, DVec2::new(1.0, 0.0), apex];
        let vertices = corners
            .iter()
            .map(|&position| RegionVertex {
                position,
                colour: VertexColour::Blue,
                lower: None,
                upper: None,
            })
            .collect();
        let mut internal_edges = Vec::new();
        let mut edges = [EdgeKind::boundary(Colour::Blue); 3];
        for i in 0..3 {
            if internal[i] {
                edges[i] = EdgeKind::internal(internal_edges.len() as u32);
                internal_edges.push([i as u32, ((i + 1) % 3) as u32]);
            }
        }
        let [a, b, c] = corners;
        T1 {
            vertices,
            positions: corners.to_vec(),
            triangles: vec![[0, 1, 2]],
            edges: vec![edges],
            internal_edges,
            min_sin2: min_angle_sin2(a, b, c),
        }
    }

    /// Every triangle shape, as the apex over the base (0,0)–(1,0): base angles `a` and `b`
    /// sampled densely, including very thin and very obtuse shapes.
    fn shapes() -> Vec<DVec2> {
        let mut fractions: Vec<f64> = (1..200).map(|k| k as f64 / 200.0).collect();
        for e in 3..=12 {
            let t = 10f64.powi(-e);
            fractions.extend([t, 1.0 - t]);
        }
        let mut out = Vec::new();
        for &u in &fractions {
            for &w in &fractions {
                let a = PI * u;
                let b = (PI - a) * w;
                // Apex where the rays from (0,0) at angle a and from (1,0) at π − b meet.
                let t = b.sin() / (a + b).sin();
                out.push(DVec2::from_angle(a) * t);
            }
        }
        out
    }

    fn worst_ratio(internal: [bool; 3]) -> f64 {
        shapes()
            .into_iter()
            .filter_map(|apex| {
                let t1 = single(apex, internal);
                let degenerate = t1.min_sin2 == 0.0;
                let t2 = repair(t1, JunctionRule::NeitherColour).ok()?;
                (!degenerate).then(|| t2.stats.min_angle_t2 / t2.stats.alpha_t1)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Case (i) loses at most a factor 3 (Lemma 1 claims 4), case (ii) with its 2c repair a
    /// factor 5, case (iii) nothing: so T2's smallest angle is at least α/5.
    #[test]
    fn local_patterns_keep_a_fifth_of_the_angle() {
        let case_i = worst_ratio([true, false, false]);
        let case_ii_repaired = worst_ratio([true, true, false]);
        let case_iii = worst_ratio([true, true, true]);
        // Angles are measured in floating point: on the thinnest shapes swept (angles of 1e-12)
        // the measurement itself is off by up to ~eps/angle ≈ 2e-4 relative.
        let slack = 1.0 - 1e-3;
        assert!(case_i >= slack / 3.0, "case i: {case_i}");
        assert!(
            case_ii_repaired >= slack / 5.0,
            "case ii + 2c: {case_ii_repaired}"
        );
        assert!(case_iii >= slack, "case iii: {case_iii}");
        // The bounds are tight in the limit of thin triangles.
        assert!(case_i < 1.0 / 3.0 + 1e-3 && case_ii_repaired < 1.0 / 5.0 + 1e-3);
    }

    #[test]
    fn all_blue_case_ii_is_always_repaired() {
        let t1 = single(DVec2::new(0.3, 0.8), [true, true, false]);
        let t2 = repair(t1, JunctionRule::NeitherColour).expect("repair");
        assert_eq!(t2.stats.steiner_repairs, 1);
        assert_eq!(t2.triangles.len(), 5);
    }
}
