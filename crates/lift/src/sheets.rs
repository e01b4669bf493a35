//! Separating sheets that touch.
//!
//! Welding by identity joins everything that is the same contour point. Where the input touches
//! itself (two blobs of one slice sharing a vertex, a ring pinched at a point), the solid touches
//! itself too, and the welded mesh has an edge with four triangles (two solids meeting along a
//! vertical edge) or a vertex with two fans. This pass makes the mesh a 2-manifold again without
//! moving anything: around every edge with more than two triangles the triangles are paired
//! across the solid (a triangle facing one way with the next one around the edge facing the
//! other way), and every vertex whose triangles then form several fans gets one copy per fan.
//! The copies sit at the same position: the surface still touches itself there, as the input
//! does, but each sheet is closed and manifold on its own.
//!
//! Splitting vertices is not always enough: a contour pinched at the same point in two
//! neighbouring slices makes two wedges of solid touch along the vertical edge between the
//! pinches while joining above and below it, so both ends of the edge have a single fan. Such
//! an edge is split at its midpoint, one midpoint copy per wedge, which gives every wedge its
//! own pair of edges.

use std::cmp::Ordering;
use std::collections::HashMap;

use glam::DVec3;
use strata_core::checks::{EdgeTable, non_manifold_vertices};
use strata_core::{TriMesh, VertexClass};

/// What the pass changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SheetSeparation {
    /// Edges that had more than two triangles.
    pub shared_edges: usize,
    /// Vertex copies added.
    pub vertices_split: usize,
    /// Edges whose triangles could not be paired (odd count or unbalanced orientation); left
    /// as they are.
    pub unpaired_edges: usize,
    /// Midpoints added on edges whose wedges still shared both ends after vertex splitting.
    pub edge_midpoints: usize,
}

/// Two triangles paired around an over-used edge, each with the slot of that edge.
type Wedge = [(u32, u8); 2];

/// Pairs the triangles around every over-used edge and splits vertices into one copy per fan.
pub fn separate_sheets(mesh: &mut TriMesh) -> SheetSeparation {
    let candidates = non_manifold_vertices(mesh);
    let table = EdgeTable::new(mesh);
    separate_sheets_with(mesh, candidates, &table)
}

/// [`separate_sheets`] given the mesh's [`non_manifold_vertices`] and [`EdgeTable`] (so that a
/// caller can compute them in parallel, or keep them for checking the mesh afterwards: when no
/// vertex is split, the mesh is unchanged).
pub fn separate_sheets_with(
    mesh: &mut TriMesh,
    non_manifold: Vec<u32>,
    table: &EdgeTable,
) -> SheetSeparation {
    let mut result = SheetSeparation::default();
    // partner[(t, slot)]: the triangle paired with t across its edge `slot` (corner slot →
    // corner slot + 1), for over-used edges only.
    let mut partner: HashMap<(u32, u8), u32> = HashMap::new();
    // Every wedge (paired triangles with the slots of the shared edge) of every over-used edge.
    let mut wedges: Vec<Vec<Wedge>> = Vec::new();
    let mut candidates: Vec<u32> = non_manifold;
    for (edge, uses) in table.edges() {
        if uses.len() <= 2 {
            continue;
        }
        result.shared_edges += 1;
        candidates.extend_from_slice(&edge);
        let uses: Vec<(u32, bool)> = uses.iter().collect();
        match pair_around_edge(mesh, edge, &uses) {
            Some(pairs) => {
                let mut around = Vec::with_capacity(pairs.len());
                for (t1, t2) in pairs {
                    let (s1, s2) = (edge_slot(mesh, t1, edge), edge_slot(mesh, t2, edge));
                    partner.insert((t1, s1), t2);
                    partner.insert((t2, s2), t1);
                    around.push([(t1, s1), (t2, s2)]);
                }
                wedges.push(around);
            }
            None => result.unpaired_edges += 1,
        }
    }
    candidates.sort_unstable();
    candidates.dedup();
    if candidates.is_empty() {
        return result;
    }
    let incident = incident_triangles(mesh);
    // Find every candidate's fans on the mesh as it is, then split: splitting one vertex while
    // others are still being examined would change the triangles their fans are read from.
    let fans: Vec<(u32, Vec<usize>, usize)> = candidates
        .into_iter()
        .map(|v| {
            let (labels, count) = fans_of(mesh, &partner, v, &incident[v as usize]);
            (v, labels, count)
        })
        .collect();
    for (v, labels, count) in fans {
        if count > 1 {
            let position = mesh.positions[v as usize];
            let class = mesh.classes[v as usize];
            let copies: Vec<u32> = (1..count)
                .map(|_| mesh.push_vertex(position, class))
                .collect();
            for (&(t, corner), &fan) in incident[v as usize].iter().zip(&labels) {
                if fan > 0 {
                    mesh.triangles[t as usize][corner as usize] = copies[fan - 1];
                }
            }
            result.vertices_split += count - 1;
        }
    }
    for around in &wedges {
        result.edge_midpoints += split_wedges_sharing_both_ends(mesh, around);
    }
    result
}

/// Gives every wedge around one over-used edge its own edge: when two wedges' triangles still
/// use the same two vertices after vertex splitting, every wedge of the edge gets a midpoint
/// copy and its two triangles are halved there. (Every one, not all but one: the copies
/// coincide, so the wedges still meet only at shared positions, never a vertex inside another's
/// edge.) Returns the midpoints added.
fn split_wedges_sharing_both_ends(mesh: &mut TriMesh, around: &[Wedge]) -> usize {
    let ends = |mesh: &TriMesh, (t, slot): (u32, u8)| {
        let tri = mesh.triangles[t as usize];
        let (a, b) = (tri[slot as usize], tri[(slot as usize + 1) % 3]);
        [a.min(b), a.max(b)]
    };
    // A triangle already halved for another edge no longer has this edge in its slot; such a
    // wedge is left alone (the mesh check then reports the edge).
    let intact: Vec<([u32; 2], &Wedge)> = around
        .iter()
        .map(|wedge| (ends(mesh, wedge[0]), wedge))
        .filter(|(edge, wedge)| ends(mesh, wedge[1]) == *edge)
        .collect();
    let shared = intact
        .iter()
        .enumerate()
        .any(|(i, (edge, _))| intact[..i].iter().any(|(other, _)| other == edge));
    if !shared {
        return 0;
    }
    // Every wedge is split, also one whose ends vertex splitting already separated: its edge
    // runs through the same points, and the midpoint copies must coincide on all of them.
    let mut added = 0;
    for &(edge, wedge) in &intact {
        let (a, b) = (
            mesh.positions[edge[0] as usize],
            mesh.positions[edge[1] as usize],
        );
        // The usual edge is vertical (between two pinches): its midpoint lies exactly on it,
        // between the slices, a Steiner point. One within a slice would be a contour split.
        let class = if a.z == b.z {
            VertexClass::Split
        } else {
            VertexClass::Steiner
        };
        let middle = mesh.push_vertex((a + b) * 0.5, class);
        for &(t, slot) in wedge {
            let tri = mesh.triangles[t as usize];
            let (p, q, r) = (
                tri[slot as usize],
                tri[(slot as usize + 1) % 3],
                tri[(slot as usize + 2) % 3],
            );
            // p → q → r becomes p → m → r and m → q → r: same orientation.
            mesh.triangles[t as usize] = [p, middle, r];
            mesh.triangles.push([middle, q, r]);
        }
        added += 1;
    }
    added
}

/// For every vertex, the triangles using it (as corner lists: triangle and corner index).
fn incident_triangles(mesh: &TriMesh) -> Vec<Vec<(u32, u8)>> {
    let mut out = vec![Vec::new(); mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for (i, &v) in tri.iter().enumerate() {
            out[v as usize].push((t as u32, i as u8));
        }
    }
    out
}

/// Which edge slot (0, 1, 2) of triangle `t` is the undirected edge `edge`.
fn edge_slot(mesh: &TriMesh, t: u32, edge: [u32; 2]) -> u8 {
    let tri = mesh.triangles[t as usize];
    (0..3u8)
        .find(|&i| {
            let (a, b) = (tri[i as usize], tri[(i as usize + 1) % 3]);
            [a.min(b), a.max(b)] == edge
        })
        .unwrap_or(0)
}

/// Pairs the triangles around edge `a`–`b` so that each pair bounds one wedge of solid.
///
/// Around the edge's axis, a triangle traversing `a → b` has the solid just clockwise of it and
/// one traversing `b → a` just counter-clockwise, so each `b → a` triangle pairs with the next
/// triangle counter-clockwise, which must traverse `a → b`. Angles around the axis are compared
/// with exact orientation predicates.
fn pair_around_edge(
    mesh: &TriMesh,
    edge: [u32; 2],
    uses: &[(u32, bool)],
) -> Option<Vec<(u32, u32)>> {
    let forward = uses.iter().filter(|u| u.1).count();
    if !uses.len().is_multiple_of(2) || forward * 2 != uses.len() {
        return None;
    }
    let a = mesh.positions[edge[0] as usize];
    let b = mesh.positions[edge[1] as usize];
    let third = |t: u32| {
        let tri = mesh.triangles[t as usize];
        let v = tri
            .iter()
            .copied()
            .find(|&v| v != edge[0] && v != edge[1])
            .unwrap_or(tri[0]);
        mesh.positions[v as usize]
    };
    let reference = third(uses[0].0);
    let mut around: Vec<(u32, bool, DVec3)> = uses.iter().map(|&(t, f)| (t, f, third(t))).collect();
    around.sort_by(|x, y| compare_around(a, b, reference, x.2, y.2).then(x.0.cmp(&y.0)));
    let n = around.len();
    // Rotate so that the sequence starts with a backward triangle, then it must alternate.
    let start = around.iter().position(|x| !x.1)?;
    let mut pairs = Vec::with_capacity(n / 2);
    for k in (0..n).step_by(2) {
        let (t1, f1, _) = around[(start + k) % n];
        let (t2, f2, _) = around[(start + k + 1) % n];
        if f1 || !f2 {
            return None;
        }
        pairs.push((t1, t2));
    }
    Some(pairs)
}

fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let p = |v: DVec3| robust::Coord3D {
        x: v.x,
        y: v.y,
        z: v.z,
    };
    robust::orient3d(p(a), p(b), p(c), p(d))
}

/// Counter-clockwise angular order around the axis `a → b` of the half-planes through `p` and
/// `q`, starting from the half-plane through `reference`.
fn compare_around(a: DVec3, b: DVec3, reference: DVec3, p: DVec3, q: DVec3) -> Ordering {
    // Half 0: angles in [0, π) from the reference; half 1: [π, 2π). The sign of
    // orient3d(a, b, reference, x) says on which side of the reference plane x lies; points in
    // the plane are at 0 (same side as the reference) or π.
    let half = |x: DVec3| {
        let s = orient3d(a, b, reference, x);
        if s == 0.0 {
            // In the reference plane: at angle 0 when on the reference's side of the axis.
            // Decide with a point off the plane: reference side ⇔ x and reference lie on the
            // same side of the plane through the axis perpendicular to the reference plane.
            let normal = (b - a).cross(reference - a);
            let off = a + normal;
            let r = orient3d(a, b, off, reference);
            let t = orient3d(a, b, off, x);
            if r.signum() == t.signum() {
                (0u8, true)
            } else {
                (1u8, true)
            }
        } else if s < 0.0 {
            (0u8, false)
        } else {
            (1u8, false)
        }
    };
    let (hp, on_p) = half(p);
    let (hq, on_q) = half(q);
    if hp != hq {
        return hp.cmp(&hq);
    }
    match (on_p, on_q) {
        (true, true) => Ordering::Equal,
        // On the boundary of the half: the start of its half comes first.
        (true, false) => Ordering::Less,
        (false, true) => Ordering::Greater,
        (false, false) => {
            let s = orient3d(a, b, p, q);
            if s < 0.0 {
                Ordering::Less
            } else if s > 0.0 {
                Ordering::Greater
            } else {
                Ordering::Equal
            }
        }
    }
}

/// Labels the corners of vertex `v` by fan. Two triangles around `v` are in one fan when they
/// share an edge through `v` and are each other's partner across it: the only other triangle on
/// a manifold edge, the paired one on an over-used edge. Returns the labels and the fan count.
fn fans_of(
    mesh: &TriMesh,
    partner: &HashMap<(u32, u8), u32>,
    v: u32,
    corners: &[(u32, u8)],
) -> (Vec<usize>, usize) {
    let tris = &mesh.triangles;
    // The far end of the edge in `slot` of triangle t.
    let other_end = |t: u32, slot: u8| {
        let tri = tris[t as usize];
        let (a, b) = (tri[slot as usize], tri[(slot as usize + 1) % 3]);
        if a == v { b } else { a }
    };
    let across = |t: u32, slot: u8| -> Option<usize> {
        if let Some(&other) = partner.get(&(t, slot)) {
            return corners.iter().position(|c| c.0 == other);
        }
        let w = other_end(t, slot);
        let mut sharing = corners
            .iter()
            .enumerate()
            .filter(|(_, c)| c.0 != t && tris[c.0 as usize].contains(&w));
        match (sharing.next(), sharing.next()) {
            (Some((j, _)), None) => Some(j),
            _ => None,
        }
    };
    let mut fan = vec![usize::MAX; corners.len()];
    let mut fans = 0;
    for seed in 0..corners.len() {
        if fan[seed] != usize::MAX {
            continue;
        }
        let mut stack = vec![seed];
        fan[seed] = fans;
        while let Some(i) = stack.pop() {
            let (t, corner) = corners[i];
            // The two edges of t through v: slot `corner` (v → next) and slot `corner + 2`.
            for slot in [corner, (corner + 2) % 3] {
                if let Some(j) = across(t, slot)
                    && fan[j] == usize::MAX
                {
                    fan[j] = fans;
                    stack.push(j);
                }
            }
        }
        fans += 1;
    }
    (fan, fans)
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata_core::checks::{check_mesh, samples::cuboid};

    /// Two unit cubes sharing the vertical edge x = y = 1, welded there.
    fn cubes_sharing_an_edge() -> TriMesh {
        let mut mesh = cuboid(DVec3::ZERO, DVec3::ONE);
        let other = cuboid(DVec3::new(1.0, 1.0, 0.0), DVec3::new(2.0, 2.0, 1.0));
        let offset = mesh.positions.len() as u32;
        mesh.append(&other);
        // Second cube's vertices 0 (1,1,0) and 4 (1,1,1) become the first cube's 3 and 7.
        for t in mesh.triangles.iter_mut().skip(12) {
            for v in t.iter_mut() {
                if *v == offset {
                    *v = 3;
                } else if *v == offset + 4 {
                    *v = 7;
                }
            }
        }
        mesh
    }

    #[test]
    fn cubes_touching_along_an_edge_become_two_manifold_sheets() {
        let mut mesh = cubes_sharing_an_edge();
        let before = check_mesh(&mesh);
        assert_eq!(before.edges.non_manifold, 1);
        let result = separate_sheets(&mut mesh);
        assert_eq!(result.shared_edges, 1);
        assert_eq!(result.unpaired_edges, 0);
        assert_eq!(result.vertices_split, 2);
        let after = check_mesh(&mesh);
        assert!(after.is_valid_solid(), "{after:?}");
        assert_eq!(after.components, 2);
        assert!((after.volume - 2.0).abs() < 1e-12);
    }

    /// The boundary of a union of unit voxels, welded by grid point.
    fn voxel_surface(filled: &[[i32; 3]]) -> TriMesh {
        // Corner i of a voxel is at (i & 1, i >> 1 & 1, i >> 2 & 1); faces as in `cuboid`,
        // each with the neighbour it faces.
        let faces: [([usize; 4], [i32; 3]); 6] = [
            ([0, 2, 3, 1], [0, 0, -1]),
            ([4, 5, 7, 6], [0, 0, 1]),
            ([0, 1, 5, 4], [0, -1, 0]),
            ([2, 6, 7, 3], [0, 1, 0]),
            ([0, 4, 6, 2], [-1, 0, 0]),
            ([1, 3, 7, 5], [1, 0, 0]),
        ];
        let mut mesh = TriMesh::default();
        let mut index: HashMap<[i32; 3], u32> = HashMap::new();
        for &[x, y, z] in filled {
            for (quad, [dx, dy, dz]) in faces {
                if filled.contains(&[x + dx, y + dy, z + dz]) {
                    continue;
                }
                let corner = |i: usize| {
                    let p = [
                        x + (i & 1) as i32,
                        y + (i >> 1 & 1) as i32,
                        z + (i >> 2 & 1) as i32,
                    ];
                    *index.entry(p).or_insert_with(|| {
                        let at = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                        mesh.push_vertex(at, VertexClass::Contour)
                    })
                };
                let [a, b, c, d] = quad.map(corner);
                mesh.triangles.push([a, b, c]);
                mesh.triangles.push([a, c, d]);
            }
        }
        mesh
    }

    #[test]
    fn wedges_touching_along_an_edge_but_joined_at_both_ends_get_a_midpoint() {
        // Two full 2 × 2 slabs joined by two voxels that touch along the edge x = y = 1 between
        // z = 1 and z = 2: both ends of that edge have one fan, so splitting vertices cannot
        // separate its four triangles.
        let mut filled = vec![[0, 0, 1], [1, 1, 1]];
        for z in [0, 2] {
            filled.extend([[0, 0, z], [1, 0, z], [0, 1, z], [1, 1, z]]);
        }
        let mut mesh = voxel_surface(&filled);
        let before = check_mesh(&mesh);
        assert_eq!(before.edges.non_manifold, 1, "{before:?}");
        let result = separate_sheets(&mut mesh);
        assert_eq!(result.shared_edges, 1);
        assert_eq!(result.unpaired_edges, 0);
        assert_eq!(result.edge_midpoints, 2);
        let after = check_mesh(&mesh);
        assert!(after.is_valid_solid(), "{after:?}");
        assert_eq!(after.components, 1);
        assert_eq!(after.genus(), Some(1));
        assert!((after.volume - 10.0).abs() < 1e-12);
    }

    #[test]
    fn a_manifold_mesh_is_left_alone() {
        let mut mesh = cuboid(DVec3::ZERO, DVec3::ONE);
        let copy = mesh.clone();
        assert_eq!(separate_sheets(&mut mesh), SheetSeparation::default());
        assert_eq!(mesh, copy);
    }

    #[test]
    fn cubes_touching_at_a_corner_get_separate_corners() {
        let mut mesh = cuboid(DVec3::ZERO, DVec3::ONE);
        let offset = mesh.positions.len() as u32;
        mesh.append(&cuboid(DVec3::ONE, DVec3::splat(2.0)));
        for t in mesh.triangles.iter_mut().skip(12) {
            for v in t.iter_mut() {
                if *v == offset {
                    *v = 7;
                }
            }
        }
        assert_eq!(check_mesh(&mesh).non_manifold_vertices, 1);
        let result = separate_sheets(&mut mesh);
        assert_eq!(result.vertices_split, 1);
        let after = check_mesh(&mesh);
        assert_eq!(after.non_manifold_vertices, 0);
        assert!(after.is_watertight());
    }
}
