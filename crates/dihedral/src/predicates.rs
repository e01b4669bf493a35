//! Exact geometric predicates in 3D: on which side of a plane a point lies, whether a point is
//! inside a tetrahedron, whether a segment meets a triangle, and whether two mesh triangles meet
//! anywhere they should not.
//!
//! Every decision here is exact for all finite inputs: it goes through `robust::orient3d` and
//! [`strata_core::orient2d`] (adaptive-precision determinants) and through comparisons of input
//! coordinates, never through a tolerance. Triangles passed in are assumed non-degenerate (their
//! corners not collinear); callers screen degenerate triangles out with
//! [`strata_core::checks::collinear3`] first.

use std::cmp::Ordering;

use strata_core::{DVec2, DVec3, orient2d};

/// The sign of the volume of the tetrahedron `a, b, c, d`: which side of the plane through
/// `a, b, c` the point `d` lies on (`Equal` when the four points are coplanar). Only the sign is
/// meaningful, and it is exact.
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Ordering {
    // Four points with one equal coordinate lie in one axis-aligned plane: coplanar, exactly.
    // (Flat caps and the flat parts of a layer give many such quadruples; for them the
    // determinant below is exactly zero and the adaptive stages would run in full to say so.)
    if (a.z == b.z && a.z == c.z && a.z == d.z)
        || (a.x == b.x && a.x == c.x && a.x == d.x)
        || (a.y == b.y && a.y == c.y && a.y == d.y)
    {
        return Ordering::Equal;
    }
    let coord = |p: DVec3| robust::Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    };
    let det = robust::orient3d(coord(a), coord(b), coord(c), coord(d));
    det.partial_cmp(&0.0).unwrap_or(Ordering::Equal)
}

/// True when `p` lies strictly inside the tetrahedron `t` (not on its boundary). A flat
/// tetrahedron contains no point strictly.
pub fn strictly_inside_tetrahedron(p: DVec3, t: [DVec3; 4]) -> bool {
    inside_tetrahedron(p, t, false)
}

/// True when `p` lies inside the tetrahedron `t` or on its boundary. A flat tetrahedron
/// contains nothing (callers only ask about proper ones).
pub fn in_closed_tetrahedron(p: DVec3, t: [DVec3; 4]) -> bool {
    inside_tetrahedron(p, t, true)
}

fn inside_tetrahedron(p: DVec3, [a, b, c, d]: [DVec3; 4], closed: bool) -> bool {
    let whole = orient3d(a, b, c, d);
    if whole == Ordering::Equal {
        return false;
    }
    // Replacing each corner by p in turn keeps the orientation exactly when p is on the same
    // side of the opposite face as that corner.
    [
        orient3d(p, b, c, d),
        orient3d(a, p, c, d),
        orient3d(a, b, p, d),
        orient3d(a, b, c, p),
    ]
    .into_iter()
    .all(|s| s == whole || (closed && s == Ordering::Equal))
}

/// The projection onto the coordinate plane in which triangle `t` keeps its area (the plane
/// orthogonal to the dominant axis of its normal would do too, but this choice is exact).
fn flattening(t: [DVec3; 3]) -> Option<fn(DVec3) -> DVec2> {
    let projections: [fn(DVec3) -> DVec2; 3] = [
        |p| DVec2::new(p.x, p.y),
        |p| DVec2::new(p.y, p.z),
        |p| DVec2::new(p.z, p.x),
    ];
    projections
        .into_iter()
        .find(|f| orient2d(f(t[0]), f(t[1]), f(t[2])) != 0.0)
}

/// `p` on the closed segment `a b`, given that the three points are collinear in the plane.
fn within_box(a: DVec2, b: DVec2, p: DVec2) -> bool {
    a.x.min(b.x) <= p.x && p.x <= a.x.max(b.x) && a.y.min(b.y) <= p.y && p.y <= a.y.max(b.y)
}

/// Closed segments `p q` and `a b` in the plane share a point.
pub(crate) fn segments_meet_2d(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> bool {
    let d1 = orient2d(a, b, p);
    let d2 = orient2d(a, b, q);
    let d3 = orient2d(p, q, a);
    let d4 = orient2d(p, q, b);
    let opposite = |x: f64, y: f64| (x > 0.0 && y < 0.0) || (x < 0.0 && y > 0.0);
    if opposite(d1, d2) && opposite(d3, d4) {
        return true;
    }
    // Otherwise they meet only if an endpoint of one lies on the other.
    (d1 == 0.0 && within_box(a, b, p))
        || (d2 == 0.0 && within_box(a, b, q))
        || (d3 == 0.0 && within_box(p, q, a))
        || (d4 == 0.0 && within_box(p, q, b))
}

/// Closed triangle `t` (non-degenerate, counter-clockwise or not) contains point `p`, in the
/// plane.
pub(crate) fn triangle_contains_2d(t: [DVec2; 3], p: DVec2) -> bool {
    let s = [
        orient2d(t[0], t[1], p),
        orient2d(t[1], t[2], p),
        orient2d(t[2], t[0], p),
    ];
    s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
}

/// The closed segment `p q` and the closed, non-degenerate triangle `t` share a point.
pub fn segment_meets_triangle(p: DVec3, q: DVec3, t: [DVec3; 3]) -> bool {
    let [a, b, c] = t;
    // Disjoint bounding boxes cannot share a point (comparisons of input coordinates: exact).
    let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
    if p.max(q).cmplt(lo).any() || p.min(q).cmpgt(hi).any() {
        return false;
    }
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    if sp == sq && sp != Ordering::Equal {
        return false;
    }
    if sp == Ordering::Equal && sq == Ordering::Equal {
        // Coplanar: decide in a coordinate plane onto which the triangle projects with area.
        // The projection is one-to-one on the common plane, so the verdict carries over.
        let Some(f) = flattening(t) else {
            return false;
        };
        let t2 = [f(a), f(b), f(c)];
        let (p2, q2) = (f(p), f(q));
        return triangle_contains_2d(t2, p2)
            || triangle_contains_2d(t2, q2)
            || segments_meet_2d(p2, q2, t2[0], t2[1])
            || segments_meet_2d(p2, q2, t2[1], t2[2])
            || segments_meet_2d(p2, q2, t2[2], t2[0]);
    }
    // The segment reaches the plane at one point; it is in the triangle exactly when the line
    // p q passes every edge on the same side (or touches one).
    let s = [
        orient3d(p, q, a, b),
        orient3d(p, q, b, c),
        orient3d(p, q, c, a),
    ];
    !(s.contains(&Ordering::Greater) && s.contains(&Ordering::Less))
}

/// All three corners of `u` strictly on one side of the plane of `t`.
fn strictly_one_side(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
    let s0 = orient3d(t[0], t[1], t[2], u[0]);
    s0 != Ordering::Equal
        && orient3d(t[0], t[1], t[2], u[1]) == s0
        && orient3d(t[0], t[1], t[2], u[2]) == s0
}

/// True when two closed, non-degenerate triangles share a point.
pub fn triangles_meet(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
    if strictly_one_side(t, u) || strictly_one_side(u, t) {
        return false;
    }
    // Two triangles meet exactly when an edge of one meets the other: the ends of their common
    // part lie on edges.
    (0..3).any(|e| segment_meets_triangle(t[e], t[(e + 1) % 3], u))
        || (0..3).any(|e| segment_meets_triangle(u[e], u[(e + 1) % 3], t))
}

/// A mesh triangle: its vertex indices and corner positions.
#[derive(Debug, Clone, Copy)]
pub struct IndexedTriangle {
    /// Vertex indices.
    pub vertices: [u32; 3],
    /// Corner positions, in the same order.
    pub corners: [DVec3; 3],
}

/// True when two non-degenerate mesh triangles meet anywhere other than in what they share by
/// vertex identity: a vertex, or an edge.
///
/// * no shared vertex: any contact at all is a conflict;
/// * one shared vertex `v`: they conflict exactly when the edge of either opposite `v` meets the
///   other triangle (the common part is convex and contains `v`; if it reaches beyond `v`, its
///   far end lies on one of those two edges);
/// * a shared edge: two non-degenerate triangles through one edge meet only in it unless they are
///   coplanar and on the same side of it (folded flat onto each other);
/// * three shared vertices: the same triangle twice, a conflict.
///
/// Distinct vertex indices at one position are distinct vertices: touching there is a conflict.
pub fn triangles_conflict(t: &IndexedTriangle, u: &IndexedTriangle) -> bool {
    let mut pairs = [(0, 0); 3];
    let mut count = 0;
    for i in 0..3 {
        for j in 0..3 {
            if t.vertices[i] == u.vertices[j] && count < 3 {
                pairs[count] = (i, j);
                count += 1;
            }
        }
    }
    match &pairs[..count] {
        [] => triangles_meet(t.corners, u.corners),
        &[(i, j)] => {
            let (p, q) = (t.corners[(i + 1) % 3], t.corners[(i + 2) % 3]);
            let (r, s) = (u.corners[(j + 1) % 3], u.corners[(j + 2) % 3]);
            segment_meets_triangle(p, q, u.corners) || segment_meets_triangle(r, s, t.corners)
        }
        &[(i0, j0), (i1, j1)] => {
            let third_t = t.corners[3 - i0 - i1];
            let third_u = u.corners[3 - j0 - j1];
            let (v, w) = (t.corners[i0], t.corners[i1]);
            if orient3d(v, w, third_t, third_u) != Ordering::Equal {
                return false;
            }
            let Some(f) = flattening(t.corners) else {
                return true;
            };
            let side = |x: DVec3| {
                orient2d(f(v), f(w), f(x))
                    .partial_cmp(&0.0)
                    .unwrap_or(Ordering::Equal)
            };
            side(third_t) == side(third_u)
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    fn tri(ids: [u32; 3], corners: [DVec3; 3]) -> IndexedTriangle {
        IndexedTriangle {
            vertices: ids,
            corners,
        }
    }

    const UNIT: [DVec3; 4] = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
    ];

    #[test]
    fn inside_a_tetrahedron() {
        assert!(strictly_inside_tetrahedron(v(0.1, 0.1, 0.1), UNIT));
        assert!(!strictly_inside_tetrahedron(v(0.5, 0.5, 0.0), UNIT));
        assert!(in_closed_tetrahedron(v(0.5, 0.5, 0.0), UNIT));
        assert!(in_closed_tetrahedron(UNIT[3], UNIT));
        assert!(!in_closed_tetrahedron(v(0.5, 0.5, 0.1), UNIT));
        // Orientation of the corners does not matter.
        let flipped = [UNIT[1], UNIT[0], UNIT[2], UNIT[3]];
        assert!(strictly_inside_tetrahedron(v(0.1, 0.1, 0.1), flipped));
        // A flat tetrahedron contains nothing.
        let flat = [UNIT[0], UNIT[1], UNIT[2], v(1.0, 1.0, 0.0)];
        assert!(!in_closed_tetrahedron(v(0.2, 0.2, 0.0), flat));
    }

    #[test]
    fn segment_through_triangle() {
        let t = [UNIT[0], UNIT[1], UNIT[2]];
        assert!(segment_meets_triangle(
            v(0.2, 0.2, -1.0),
            v(0.2, 0.2, 1.0),
            t
        ));
        assert!(!segment_meets_triangle(
            v(0.8, 0.8, -1.0),
            v(0.8, 0.8, 1.0),
            t
        ));
        // Ending exactly on the triangle counts; stopping short does not.
        assert!(segment_meets_triangle(
            v(0.2, 0.2, 0.0),
            v(0.2, 0.2, 1.0),
            t
        ));
        assert!(!segment_meets_triangle(
            v(0.2, 0.2, f64::from_bits(1)),
            v(0.2, 0.2, 1.0),
            t
        ));
        // Through an edge and through a vertex.
        assert!(segment_meets_triangle(
            v(0.5, 0.5, -1.0),
            v(0.5, 0.5, 1.0),
            t
        ));
        assert!(segment_meets_triangle(
            v(0.0, 0.0, -1.0),
            v(0.0, 0.0, 1.0),
            t
        ));
        // Coplanar: crossing, inside, outside, touching a vertex.
        assert!(segment_meets_triangle(
            v(-1.0, 0.2, 0.0),
            v(2.0, 0.2, 0.0),
            t
        ));
        assert!(segment_meets_triangle(
            v(0.1, 0.1, 0.0),
            v(0.2, 0.1, 0.0),
            t
        ));
        assert!(!segment_meets_triangle(
            v(1.0, 1.0, 0.0),
            v(2.0, 0.5, 0.0),
            t
        ));
        assert!(segment_meets_triangle(
            v(1.0, 0.0, 0.0),
            v(2.0, 0.5, 0.0),
            t
        ));
        // Coplanar in a vertical plane (needs another projection).
        let wall = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 0.0, 1.0)];
        assert!(segment_meets_triangle(
            v(0.2, 0.0, -1.0),
            v(0.2, 0.0, 0.5),
            wall
        ));
        assert!(!segment_meets_triangle(
            v(0.2, 0.0, 0.9),
            v(0.9, 0.0, 0.9),
            wall
        ));
    }

    #[test]
    fn triangles_without_shared_vertices() {
        let t = tri([0, 1, 2], [UNIT[0], UNIT[1], UNIT[2]]);
        let piercing = tri(
            [3, 4, 5],
            [v(0.2, 0.2, -1.0), v(0.3, 0.2, 1.0), v(0.2, 0.3, 1.0)],
        );
        assert!(triangles_conflict(&t, &piercing));
        let above = tri(
            [3, 4, 5],
            [v(0.2, 0.2, 0.1), v(0.3, 0.2, 1.0), v(0.2, 0.3, 1.0)],
        );
        assert!(!triangles_conflict(&t, &above));
        // Touching at a point is a conflict when the vertices are distinct.
        let touching = tri(
            [3, 4, 5],
            [v(0.2, 0.2, 0.0), v(0.3, 0.2, 1.0), v(0.2, 0.3, 1.0)],
        );
        assert!(triangles_conflict(&t, &touching));
        // Coplanar overlap, and a coplanar triangle strictly inside.
        let inner = tri(
            [3, 4, 5],
            [v(0.1, 0.1, 0.0), v(0.2, 0.1, 0.0), v(0.1, 0.2, 0.0)],
        );
        assert!(triangles_conflict(&t, &inner));
        let apart = tri(
            [3, 4, 5],
            [v(1.0, 1.0, 0.0), v(2.0, 1.0, 0.0), v(1.0, 2.0, 0.0)],
        );
        assert!(!triangles_conflict(&t, &apart));
    }

    #[test]
    fn triangles_sharing_a_vertex() {
        let t = tri([0, 1, 2], [UNIT[0], UNIT[1], UNIT[2]]);
        // A fan neighbour rising from the shared corner: fine.
        let fan = tri([0, 3, 4], [UNIT[0], v(0.0, -1.0, 0.5), v(-1.0, 0.0, 0.5)]);
        assert!(!triangles_conflict(&t, &fan));
        // Sharing vertex 0 but cutting through t.
        let cutting = tri([0, 3, 4], [UNIT[0], v(0.3, 0.3, 1.0), v(0.3, 0.3, -1.0)]);
        assert!(triangles_conflict(&t, &cutting));
        // Sharing vertex 0 and lying in the same plane, overlapping.
        let overlap = tri([0, 3, 4], [UNIT[0], v(0.5, 0.1, 0.0), v(0.1, 0.5, 0.0)]);
        assert!(triangles_conflict(&t, &overlap));
        // Same plane, touching only at the shared vertex.
        let outside = tri([0, 3, 4], [UNIT[0], v(-1.0, 0.0, 0.0), v(0.0, -1.0, 0.0)]);
        assert!(!triangles_conflict(&t, &outside));
    }

    #[test]
    fn triangles_sharing_an_edge() {
        let t = tri([0, 1, 2], [UNIT[0], UNIT[1], UNIT[2]]);
        let folded_up = tri([1, 0, 3], [UNIT[1], UNIT[0], v(0.5, -1.0, 1.0)]);
        assert!(!triangles_conflict(&t, &folded_up));
        let flat_across = tri([1, 0, 3], [UNIT[1], UNIT[0], v(0.5, -1.0, 0.0)]);
        assert!(!triangles_conflict(&t, &flat_across));
        let folded_shut = tri([1, 0, 3], [UNIT[1], UNIT[0], v(0.5, 0.2, 0.0)]);
        assert!(triangles_conflict(&t, &folded_shut));
        // Folded shut in a vertical plane.
        let w = tri([0, 1, 2], [UNIT[0], UNIT[1], UNIT[3]]);
        let w_shut = tri([1, 0, 3], [UNIT[1], UNIT[0], v(0.3, 0.0, 2.0)]);
        assert!(triangles_conflict(&w, &w_shut));
    }
}
