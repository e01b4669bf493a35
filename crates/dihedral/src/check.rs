//! A whole-mesh self-intersection check with the optimiser's exact predicates, and the local
//! check of what moving a few vertices did to a mesh.

use std::collections::HashMap;

use rayon::prelude::*;

use strata_core::checks::collinear3;
use strata_core::{DVec2, DVec3, TriMesh, orient2d};

use crate::grid::{GridSizing, SpatialGrid, bounding_box, boxes_overlap};
use crate::predicates::{IndexedTriangle, triangles_conflict};

/// Every pair of triangles `[t, u]` (`t < u`, sorted) that meet anywhere other than in a shared
/// vertex or a shared edge, decided exactly (see the crate docs). Degenerate triangles (collinear
/// corners, found by [`strata_core::checks::degenerate_triangles`]) are not examined.
///
/// # Panics
/// When a triangle refers to a vertex that does not exist (as the checks of
/// [`strata_core::checks`] do).
pub fn self_intersections(mesh: &TriMesh) -> Vec<[u32; 2]> {
    let grid = SpatialGrid::build(mesh, GridSizing::default());
    let triangles: Vec<Option<(IndexedTriangle, _)>> = (0..mesh.triangles.len())
        .map(|t| {
            let corners = mesh.corners(t);
            (!collinear3(corners[0], corners[1], corners[2])).then(|| {
                (
                    IndexedTriangle {
                        vertices: mesh.triangles[t],
                        corners,
                    },
                    bounding_box(&corners),
                )
            })
        })
        .collect();
    let mut out = Vec::new();
    let mut near = Vec::new();
    for (t, entry) in triangles.iter().enumerate() {
        let Some((tri, bbox)) = entry else { continue };
        grid.near(*bbox, &mut near);
        for &u in near.iter().filter(|&&u| u as usize > t) {
            if let Some((other, other_box)) = &triangles[u as usize]
                && boxes_overlap(*bbox, *other_box)
                && triangles_conflict(tri, other)
            {
                out.push([t as u32, u]);
            }
        }
    }
    out.sort_unstable();
    out
}

/// What moving some vertices of a mesh a little did to it: see [`check_moves`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MoveCheck {
    /// Triangles examined: every triangle with a moved corner.
    pub triangles_checked: usize,
    /// Triangles (ascending) that the moves turned over or flattened: in the coordinate plane
    /// onto which a triangle projects with the largest area before the moves, its projection's
    /// orientation is reversed or zero after them.
    pub flipped: Vec<u32>,
    /// Pairs of triangles `[t, u]` (`t < u`, sorted) that meet anywhere other than in a shared
    /// vertex or edge after the moves but did not before them.
    pub new_conflicts: Vec<[u32; 2]>,
}

impl MoveCheck {
    /// True when no triangle flipped and no pair started to meet.
    pub fn is_clean(&self) -> bool {
        self.flipped.is_empty() && self.new_conflicts.is_empty()
    }
}

/// Checks what moving the vertices `moved` of a mesh did: `before` holds every vertex's
/// position before the moves, `after` is the mesh after them (same triangles, same vertex
/// count). Every triangle with a moved corner is tested for a flip (see
/// [`MoveCheck::flipped`]) and, exactly, against every triangle whose bounding box meets its
/// own after the moves; a pair that meets improperly after the moves is reported only when it
/// did not before them, so that what the moves changed is judged, not the mesh.
///
/// `before` and `after` may be in different frames (translated by any vector): each
/// configuration is only ever compared with itself. Vertices at one position both before and
/// after (the copies where a surface touches itself) count as one vertex, as in
/// [`self_intersections`] after welding.
///
/// # Panics
/// When `before` is shorter than `after.positions`, or a triangle or `moved` names a vertex
/// that does not exist.
pub fn check_moves(before: &[DVec3], after: &TriMesh, moved: &[u32]) -> MoveCheck {
    let mut is_moved = vec![false; after.positions.len()];
    for &v in moved {
        is_moved[v as usize] = true;
    }
    let examined: Vec<u32> = (0..after.triangles.len() as u32)
        .filter(|&t| {
            after.triangles[t as usize]
                .iter()
                .any(|&v| is_moved[v as usize])
        })
        .collect();
    let mut check = MoveCheck {
        triangles_checked: examined.len(),
        ..MoveCheck::default()
    };
    if examined.is_empty() {
        return check;
    }
    // One identity per (position before, position after).
    let key = |p: DVec3| [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits());
    let mut first: HashMap<([u64; 3], [u64; 3]), u32> = HashMap::new();
    let identity: Vec<u32> = (0..after.positions.len())
        .map(|v| {
            *first
                .entry((key(before[v]), key(after.positions[v])))
                .or_insert(v as u32)
        })
        .collect();
    let corners_before = |t: u32| after.triangles[t as usize].map(|v| before[v as usize]);
    let triangle = |t: u32, corners: [DVec3; 3]| IndexedTriangle {
        vertices: after.triangles[t as usize].map(|v| identity[v as usize]),
        corners,
    };
    let mut in_examined = vec![false; after.triangles.len()];
    for &t in &examined {
        in_examined[t as usize] = true;
    }
    let grid = SpatialGrid::build(after, GridSizing::default());
    // Each examined triangle is judged independently of the others, so they are judged in
    // parallel; the chunks' findings are concatenated in chunk order, which keeps `flipped`
    // ascending and the result the same for any thread count.
    let judge = |t: u32, near: &mut Vec<u32>, found: &mut Findings| {
        let was = corners_before(t);
        let now = after.corners(t as usize);
        if flipped(was, now) {
            found.flipped.push(t);
            return;
        }
        let bbox = bounding_box(&now);
        grid.near(bbox, near);
        for &u in near.iter() {
            // A pair of examined triangles is tested once, from its smaller index.
            if u == t || (in_examined[u as usize] && u < t) {
                continue;
            }
            let u_now = after.corners(u as usize);
            if !boxes_overlap(bbox, bounding_box(&u_now)) {
                continue;
            }
            if collinear3(u_now[0], u_now[1], u_now[2]) {
                // Flat after: flagged as flipped when it moved, flat already before when not.
                continue;
            }
            if triangles_conflict(&triangle(t, now), &triangle(u, u_now)) {
                let u_was = corners_before(u);
                let flat_before =
                    collinear3(was[0], was[1], was[2]) || collinear3(u_was[0], u_was[1], u_was[2]);
                if flat_before || !triangles_conflict(&triangle(t, was), &triangle(u, u_was)) {
                    found.new_conflicts.push([t.min(u), t.max(u)]);
                }
            }
        }
    };
    let findings: Vec<Findings> = examined
        .par_chunks(JUDGED_PER_TASK)
        .map(|chunk| {
            let mut near = Vec::new();
            let mut found = Findings::default();
            for &t in chunk {
                judge(t, &mut near, &mut found);
            }
            found
        })
        .collect();
    for found in findings {
        check.flipped.extend(found.flipped);
        check.new_conflicts.extend(found.new_conflicts);
    }
    check.new_conflicts.sort_unstable();
    check.new_conflicts.dedup();
    check
}

/// What one parallel task of [`check_moves`] found.
#[derive(Default)]
struct Findings {
    flipped: Vec<u32>,
    new_conflicts: Vec<[u32; 2]>,
}

/// Triangles one parallel task of [`check_moves`] judges: enough to outweigh a task's cost,
/// few enough to balance two to eight threads on meshes of 10⁴ triangles and more.
const JUDGED_PER_TASK: usize = 2048;

/// True when a triangle with corners `was` before a move and `now` after it is turned over or
/// flat: in the coordinate plane onto which `was` projects with the largest area (the first of
/// the planes by the size of the normal's components whose exact orientation is not zero), the
/// sign of the projection's orientation changed or became zero. A triangle whose corners were
/// collinear already has no orientation to lose and is not reported.
fn flipped(was: [DVec3; 3], now: [DVec3; 3]) -> bool {
    let planes: [fn(DVec3) -> DVec2; 3] = [
        |p| DVec2::new(p.y, p.z),
        |p| DVec2::new(p.z, p.x),
        |p| DVec2::new(p.x, p.y),
    ];
    let normal = (was[1] - was[0]).cross(was[2] - was[0]).abs();
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| normal[b].total_cmp(&normal[a]));
    let sign = |plane: fn(DVec3) -> DVec2, c: [DVec3; 3]| {
        let d = orient2d(plane(c[0]), plane(c[1]), plane(c[2]));
        (d > 0.0) as i8 - (d < 0.0) as i8
    };
    order
        .iter()
        .map(|&axis| planes[axis])
        .find_map(|plane| {
            let before = sign(plane, was);
            (before != 0).then(|| sign(plane, now) != before)
        })
        .unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata_core::checks::samples::{cuboid, torus};
    use strata_core::{DVec3, VertexClass};

    #[test]
    fn clean_meshes_have_none() {
        assert!(self_intersections(&torus(3.0, 1.0, 16, 8)).is_empty());
        assert!(self_intersections(&cuboid(DVec3::ZERO, DVec3::ONE)).is_empty());
    }

    #[test]
    fn overlapping_boxes_are_found() {
        let mut mesh = cuboid(DVec3::ZERO, DVec3::ONE);
        mesh.append(&cuboid(DVec3::splat(0.5), DVec3::splat(1.5)));
        assert!(!self_intersections(&mesh).is_empty());
        // A pushed-in vertex that pokes through the opposite face.
        let mut dented = torus(3.0, 1.0, 16, 8);
        dented.positions[0] = DVec3::new(2.0 - 0.5, 0.0, 0.0);
        dented.classes[0] = VertexClass::Steiner;
        assert!(!self_intersections(&dented).is_empty());
    }
    fn tetrahedron() -> TriMesh {
        let mut mesh = TriMesh::default();
        for p in [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z] {
            mesh.push_vertex(p, VertexClass::Contour);
        }
        // Outward: the base faces down, the three sides out.
        mesh.triangles = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        mesh
    }

    #[test]
    fn small_moves_that_keep_the_mesh_valid_are_clean() {
        let before = torus(3.0, 1.0, 16, 8);
        let mut after = before.clone();
        after.positions[0] += DVec3::new(1e-3, -1e-3, 1e-3);
        let check = check_moves(&before.positions, &after, &[0]);
        assert!(check.is_clean(), "{check:?}");
        assert_eq!(check.triangles_checked, 6);
        // Nothing moved: nothing examined.
        assert_eq!(
            check_moves(&before.positions, &before, &[]),
            MoveCheck::default()
        );
    }

    #[test]
    fn a_vertex_pushed_through_the_opposite_face_is_found() {
        let before = torus(3.0, 1.0, 16, 8);
        let mut after = before.clone();
        // Vertex 0 is on the outer equator at (4, 0, 0); the inner equator is at x = 2.
        after.positions[0] = DVec3::new(2.0 - 0.5, 0.0, 0.0);
        let check = check_moves(&before.positions, &after, &[0]);
        assert!(!check.new_conflicts.is_empty(), "{check:?}");
    }

    #[test]
    fn a_triangle_turned_over_is_flipped() {
        let before = tetrahedron();
        let mut after = before.clone();
        after.positions[3] = DVec3::new(0.0, 0.0, -1.0);
        let check = check_moves(&before.positions, &after, &[3]);
        assert_eq!(check.flipped, vec![1, 2, 3]);
        // Flattened onto the base plane is flipped too.
        after.positions[3] = DVec3::new(0.2, 0.2, 0.0);
        assert_eq!(
            check_moves(&before.positions, &after, &[3]).flipped,
            vec![1, 2, 3]
        );
        // The frame of `before` does not matter.
        let shifted: Vec<DVec3> = before
            .positions
            .iter()
            .map(|&p| p + DVec3::new(1e6, -3e6, 0.5))
            .collect();
        after.positions[3] = DVec3::new(0.0, 0.0, 2.0);
        assert!(check_moves(&shifted, &after, &[3]).is_clean());
    }

    #[test]
    fn conflicts_that_were_there_before_the_moves_are_not_reported() {
        let mut before = cuboid(DVec3::ZERO, DVec3::ONE);
        before.append(&cuboid(DVec3::splat(0.5), DVec3::splat(1.5)));
        assert!(!self_intersections(&before).is_empty());
        // The first box's corner inside the second box: its triangles cross the second box's
        // faces before the move and still do after it.
        let corner = before
            .positions
            .iter()
            .position(|&p| p == DVec3::ONE)
            .unwrap() as u32;
        let mut after = before.clone();
        after.positions[corner as usize] += DVec3::splat(1e-3);
        let crossing = |mesh: &TriMesh| {
            self_intersections(mesh)
                .iter()
                .filter(|pair| {
                    pair.iter()
                        .any(|&t| mesh.triangles[t as usize].contains(&corner))
                })
                .count()
        };
        assert!(crossing(&before) > 0 && crossing(&after) > 0);
        let check = check_moves(&before.positions, &after, &[corner]);
        assert!(check.is_clean(), "{check:?}");
        assert!(check.triangles_checked > 0);
    }

    #[test]
    fn the_verdict_is_the_same_for_any_thread_count() {
        // A large torus (several parallel tasks) with many vertices pushed inward far enough
        // that some triangles flip and some pairs start to meet.
        let before = torus(3.0, 1.0, 160, 80);
        let mut after = before.clone();
        let moved: Vec<u32> = (0..after.positions.len() as u32).step_by(7).collect();
        for &v in &moved {
            let p = after.positions[v as usize];
            let radial = DVec3::new(p.x, p.y, 0.0).normalize();
            after.positions[v as usize] = p - radial * 1.2;
        }
        let in_pool = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| check_moves(&before.positions, &after, &moved))
        };
        let one = in_pool(1);
        assert!(one.triangles_checked > 4 * JUDGED_PER_TASK);
        assert!(
            !one.flipped.is_empty() && !one.new_conflicts.is_empty(),
            "{one:?}"
        );
        assert!(one.flipped.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(in_pool(3), one);
    }
}
