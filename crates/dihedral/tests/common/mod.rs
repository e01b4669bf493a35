//! Invariant checks shared by the optimiser's test suites (each suite uses a part of them).
#![allow(dead_code)]

use std::collections::BTreeMap;

use strata_core::checks::{Edge, check_mesh, dihedral_angles, edge_uses};
use strata_core::{TriMesh, VertexClass};
use strata_dihedral::{Move, OptimiseOptions, Optimiser, self_intersections};

/// The edges an edge split replaces (`i j` and the four quad edges) and the ones it leaves
/// (the quad edges and the four new ones).
pub fn touched(m: &Move) -> (Vec<Edge>, Vec<Edge>) {
    let e = |a: u32, b: u32| [a.min(b), a.max(b)];
    let ([i, j], [a, b], k) = (m.edge, m.opposite, m.steiner);
    let quad = vec![e(a, i), e(i, b), e(b, j), e(j, a)];
    let mut before = quad.clone();
    before.push(e(i, j));
    let mut after = quad;
    after.extend([e(k, i), e(k, j), e(k, a), e(k, b)]);
    (before, after)
}

/// Edges whose two ends lie on a contour at the same height (what `lock_contours` keeps).
pub fn contour_edges(mesh: &TriMesh) -> Vec<Edge> {
    edge_uses(mesh)
        .into_iter()
        .map(|e| e.edge)
        .filter(|&[a, b]| {
            let (a, b) = (a as usize, b as usize);
            mesh.classes[a].is_on_contour()
                && mesh.classes[b].is_on_contour()
                && mesh.positions[a].z == mesh.positions[b].z
        })
        .collect()
}

fn angle_map(mesh: &TriMesh) -> BTreeMap<Edge, f64> {
    dihedral_angles(mesh)
        .into_iter()
        .map(|d| (d.edge, d.angle))
        .collect()
}

/// Runs the optimiser pass by pass on `mesh` and asserts the invariants 1–2 after every
/// pass. The input must be a valid solid free of self-intersections. Returns the passes'
/// moves.
pub fn optimise_checking_every_pass(
    mesh: &mut TriMesh,
    options: &OptimiseOptions,
) -> Vec<Vec<Move>> {
    let original = mesh.clone();
    let check0 = check_mesh(mesh);
    assert!(check0.is_valid_solid(), "input {check0:?}");
    assert!(self_intersections(mesh).is_empty(), "input self-intersects");
    let contours = contour_edges(mesh);
    let mut optimiser = Optimiser::new(mesh, options).expect("a valid solid is accepted");
    let mut all = Vec::new();
    while optimiser.wants_another_pass() {
        let before = optimiser.mesh().clone();
        let pass = optimiser.run_pass();
        let after = optimiser.mesh();
        assert_eq!(pass.moves.len(), pass.stats.edges_improved);
        assert_eq!(
            after.vertex_count(),
            before.vertex_count() + pass.moves.len()
        );
        assert_eq!(
            after.triangle_count(),
            before.triangle_count() + 2 * pass.moves.len()
        );

        // Closed, manifold, oriented, same topology, nothing degenerate or pinched added.
        let check = check_mesh(after);
        assert!(check.is_watertight(), "{check:?}");
        assert!(check.volume > 0.0);
        assert_eq!(check.genus(), check0.genus());
        assert_eq!(check.components, check0.components);
        assert_eq!(check.non_manifold_vertices, check0.non_manifold_vertices);
        assert_eq!(check.degenerate_triangles, 0);
        assert_eq!(check.unused_vertices, 0);
        assert!(
            self_intersections(after).is_empty(),
            "a pass made the surface self-intersect"
        );

        // No vertex moved; new ones are optimiser vertices.
        assert_eq!(
            &after.positions[..original.vertex_count()],
            &original.positions[..]
        );
        assert_eq!(
            &after.classes[..original.vertex_count()],
            &original.classes[..]
        );
        assert!(
            after.classes[original.vertex_count()..]
                .iter()
                .all(|&c| c == VertexClass::Optimiser)
        );
        if options.lock_contours {
            let now = edge_uses(after);
            for e in &contours {
                assert!(
                    now.binary_search_by(|u| u.edge.cmp(e)).is_ok(),
                    "contour edge {e:?} removed"
                );
            }
        }

        // Sharpest first; faces untouched before in the pass; touched minimum never lowered.
        for pair in pass.moves.windows(2) {
            assert!(pair[0].edge_angle <= pair[1].edge_angle);
        }
        for m in &pass.moves {
            assert!(m.new_min >= m.old_min + options.min_gain);
            let site = [m.edge[0], m.edge[1], m.opposite[0], m.opposite[1]];
            let later = pass.moves.iter().filter(|o| o.steiner < m.steiner);
            for o in later {
                assert!(
                    !site.contains(&o.steiner),
                    "a face made in this pass was split again"
                );
            }
        }
        assert_faces_disjoint(&pass.moves);
        assert_touched_minimum_rises(&before, after, &pass.moves);
        all.push(pass.moves);
    }
    optimiser.finish();
    all
}

/// No two moves of one pass split the same face of the mesh the pass started from.
fn assert_faces_disjoint(moves: &[Move]) {
    let mut faces: Vec<[u32; 3]> = Vec::new();
    for m in moves {
        let ([i, j], [a, b]) = (m.edge, m.opposite);
        for mut f in [[i, j, a], [j, i, b]] {
            f.sort_unstable();
            faces.push(f);
        }
    }
    let n = faces.len();
    faces.sort_unstable();
    faces.dedup();
    assert_eq!(faces.len(), n, "two moves of one pass share a face");
}

/// Groups the moves that share an edge and checks, per group, that the smallest dihedral angle
/// over the edges the group left is above the smallest over the edges it replaced.
fn assert_touched_minimum_rises(before: &TriMesh, after: &TriMesh, moves: &[Move]) {
    let (old, new) = (angle_map(before), angle_map(after));
    let sets: Vec<(Vec<Edge>, Vec<Edge>)> = moves.iter().map(touched).collect();
    let mut group: Vec<usize> = (0..moves.len()).collect();
    fn root(g: &mut [usize], mut x: usize) -> usize {
        while g[x] != x {
            g[x] = g[g[x]];
            x = g[x];
        }
        x
    }
    let mut owner: BTreeMap<Edge, usize> = BTreeMap::new();
    for (m, (b, a)) in sets.iter().enumerate() {
        for e in b.iter().chain(a) {
            if let Some(&other) = owner.get(e) {
                let (x, y) = (root(&mut group, m), root(&mut group, other));
                group[x] = y;
            } else {
                owner.insert(*e, m);
            }
        }
    }
    let mut lows: BTreeMap<usize, (f64, f64)> = BTreeMap::new();
    for (m, (b, a)) in sets.iter().enumerate() {
        let r = root(&mut group, m);
        let entry = lows.entry(r).or_insert((f64::INFINITY, f64::INFINITY));
        for e in b.iter().filter(|e| old.contains_key(*e)) {
            entry.0 = entry.0.min(old[e]);
        }
        for e in a {
            let angle = *new
                .get(e)
                .expect("every edge a move leaves exists afterwards");
            entry.1 = entry.1.min(angle);
        }
    }
    for (r, (lo_before, lo_after)) in lows {
        assert!(lo_after > lo_before, "group {r}: {lo_before} -> {lo_after}");
    }
}

/// A 64-bit FNV-1a hash of a mesh's exact content.
pub fn mesh_hash(mesh: &TriMesh) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for byte in x.to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for p in &mesh.positions {
        [p.x, p.y, p.z].iter().for_each(|c| eat(c.to_bits()));
    }
    for t in &mesh.triangles {
        t.iter().for_each(|&v| eat(u64::from(v)));
    }
    for c in &mesh.classes {
        eat(*c as u64);
    }
    h
}
