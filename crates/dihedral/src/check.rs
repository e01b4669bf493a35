//! A whole-mesh self-intersection check with the optimiser's exact predicates.

use strata_core::TriMesh;
use strata_core::checks::collinear3;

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
}
