//! Building [`NamedMesh`]es from what the parsers collect: objects over a shared vertex pool,
//! and welding STL corners by identity.

use std::collections::BTreeMap;

use strata_core::{DVec3, NamedMesh, TriMesh, VertexClass};

use super::error::MeshReadErrorKind;

/// One object of a file whose vertices are numbered over the whole file (OBJ, PLY).
#[derive(Debug, Clone)]
pub(super) struct PooledObject {
    /// The object's name.
    pub name: String,
    /// The file-wide indices of the vertices declared inside the object: they become its
    /// vertices, in order, even those no face uses.
    pub vertices: std::ops::Range<usize>,
    /// Triangles as file-wide vertex indices (already checked against the pool).
    pub triangles: Vec<[u32; 3]>,
}

/// Cuts a file-wide vertex pool into one mesh per object. A triangle that uses a vertex declared
/// outside its object (OBJ allows it) gets a copy of that vertex appended to the object, one
/// copy per distinct vertex.
pub(super) fn split_pool(
    positions: &[DVec3],
    classes: &[VertexClass],
    objects: Vec<PooledObject>,
) -> Vec<NamedMesh> {
    objects
        .into_iter()
        .map(|object| {
            let range = object.vertices;
            let mut mesh = TriMesh {
                positions: positions[range.clone()].to_vec(),
                classes: classes[range.clone()].to_vec(),
                triangles: Vec::with_capacity(object.triangles.len()),
            };
            let mut foreign: BTreeMap<u32, u32> = BTreeMap::new();
            for triangle in object.triangles {
                let local = triangle.map(|v| {
                    let global = v as usize;
                    if range.contains(&global) {
                        // The range lies inside the pool, which parsers keep below u32::MAX.
                        (global - range.start) as u32
                    } else {
                        *foreign
                            .entry(v)
                            .or_insert_with(|| mesh.push_vertex(positions[global], classes[global]))
                    }
                });
                mesh.triangles.push(local);
            }
            NamedMesh {
                name: object.name,
                mesh,
            }
        })
        .collect()
}

/// The key two STL corners weld on: the bits of their `f32` coordinates, with `-0` taken as
/// `+0` (the same point).
fn weld_key(corner: [f32; 3]) -> [u32; 3] {
    corner.map(|x| if x == 0.0 { 0 } else { x.to_bits() })
}

/// Welds a triangle soup (three `f32` corners per triangle) into an indexed mesh: corners with
/// identical coordinates become one vertex. Vertices are numbered in the order of their first
/// corner, so the result does not depend on anything but the file. Every vertex is
/// [`VertexClass::Contour`] (STL has no classes).
pub(super) fn weld_soup(corners: &[[f32; 3]]) -> Result<TriMesh, MeshReadErrorKind> {
    if u32::try_from(corners.len()).is_err() {
        return Err(MeshReadErrorKind::TooLarge {
            what: format!("{} triangle corners", corners.len()),
        });
    }
    // Sorting the corner numbers by key (then by number) puts equal corners next to each other,
    // first occurrence first: cheaper than a map for millions of corners, and deterministic.
    let mut order: Vec<u32> = (0..corners.len() as u32).collect();
    order.sort_unstable_by_key(|&c| (weld_key(corners[c as usize]), c));
    let mut first_of = vec![0u32; corners.len()];
    let mut group_first = 0u32;
    for (i, &c) in order.iter().enumerate() {
        if i == 0 || weld_key(corners[c as usize]) != weld_key(corners[order[i - 1] as usize]) {
            group_first = c;
        }
        first_of[c as usize] = group_first;
    }
    let mut vertex_of = vec![0u32; corners.len()];
    let mut mesh = TriMesh::default();
    for (c, &corner) in corners.iter().enumerate() {
        let first = first_of[c] as usize;
        vertex_of[c] = if first == c {
            let [x, y, z] = corner.map(f64::from);
            mesh.push_vertex(DVec3::new(x, y, z), VertexClass::Contour)
        } else {
            // The group's first corner comes earlier in file order, so it has its vertex.
            vertex_of[first]
        };
    }
    mesh.triangles = vertex_of
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    Ok(mesh)
}

/// Splits a polygon (file-wide indices) into a fan of triangles around its first corner.
pub(super) fn fan(corners: &[u32], out: &mut Vec<[u32; 3]>) {
    if let Some((&first, rest)) = corners.split_first() {
        out.extend(rest.windows(2).map(|pair| [first, pair[0], pair[1]]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welding_joins_identical_corners_only() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        let c = [0.0, 1.0, 0.0];
        let d = [1.0, 1.0, 0.0];
        // One ulp away from d: a different point.
        let d_next = [1.0, f32::from_bits(1.0f32.to_bits() + 1), 0.0];
        let minus_zero = [-0.0, 0.0, 0.0];
        let mesh = weld_soup(&[a, b, c, c, b, d, minus_zero, d_next, b]).unwrap();
        assert_eq!(mesh.positions.len(), 5);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [2, 1, 3], [0, 4, 1]]);
        assert_eq!(mesh.classes, vec![VertexClass::Contour; 5]);
    }

    #[test]
    fn foreign_vertices_are_copied_into_the_object() {
        let positions: Vec<DVec3> = (0..6).map(|i| DVec3::splat(f64::from(i))).collect();
        let classes = vec![VertexClass::Steiner; 6];
        let objects = vec![
            PooledObject {
                name: "a".into(),
                vertices: 0..3,
                triangles: vec![[0, 1, 2]],
            },
            PooledObject {
                name: "b".into(),
                vertices: 3..6,
                triangles: vec![[3, 4, 0], [0, 5, 1], [3, 4, 5]],
            },
        ];
        let meshes = split_pool(&positions, &classes, objects);
        assert_eq!(meshes[0].mesh.triangles, vec![[0, 1, 2]]);
        let b = &meshes[1].mesh;
        assert_eq!(b.triangles, vec![[0, 1, 3], [3, 2, 4], [0, 1, 2]]);
        assert_eq!(b.positions[3], DVec3::ZERO);
        assert_eq!(b.positions[4], DVec3::ONE);
        assert_eq!(b.classes.len(), 5);
    }

    #[test]
    fn polygons_become_fans() {
        let mut out = Vec::new();
        fan(&[4, 5, 6, 7, 8], &mut out);
        assert_eq!(out, vec![[4, 5, 6], [4, 6, 7], [4, 7, 8]]);
    }
}
