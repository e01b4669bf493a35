//! The passes of paper §3 on a half-edge view of the mesh.
//!
//! A half-edge is slot `3t + s` of the triangle list: the edge from corner `s` of triangle `t`
//! to corner `s + 1`. `twins[h]` is the half-edge running the other way along the same edge,
//! which exists and is unique because the mesh is closed, edge-manifold and oriented.

use std::cmp::Ordering;
use std::f64::consts::PI;

use strata_core::checks::{collinear3, dihedral_between, edge_stats, edge_uses, signed_volume};
use strata_core::{DVec3, TriMesh, VertexClass};

use crate::grid::{SpatialGrid, bounding_box, boxes_overlap};
use crate::options::{OptimiseError, OptimiseOptions};
use crate::predicates::{
    IndexedTriangle, in_closed_tetrahedron, orient3d, strictly_inside_tetrahedron,
    triangles_conflict,
};
use crate::report::{DihedralStats, OptimiseReport, PassStats, after_stats};

/// How far past `cos(π − γ)` the atan2-free screen of a pass still hands an edge on to
/// [`dihedral_between`], whose angle alone decides. It only has to cover the rounding
/// difference between the two formulas (about 1e-16), so the screen never changes a verdict; it
/// saves an `atan2` on the edges far above γ.
const SCREEN_SLACK: f64 = 1e-9;

/// Largest triangle count the 32-bit half-edge indices allow, with room for the triangles a
/// run adds (a pass stops adding Steiner points before it is reached).
pub const MAX_TRIANGLES: usize = (u32::MAX / 3) as usize - 2;

/// One accepted Steiner point: edge `i j` (faces `i j a` and `j i b`) replaced by vertex `k`
/// joined to `i, j, a, b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// The removed edge `[i, j]`, as the first face runs it.
    pub edge: [u32; 2],
    /// The opposite vertices `[a, b]` of the two faces.
    pub opposite: [u32; 2],
    /// The new vertex `k`.
    pub steiner: u32,
    /// The accepted parameter `t` of `t·p_c + (1 − t)·p_d`.
    pub t: f64,
    /// The dihedral angle of the removed edge (radians): the key the pass sorted by.
    pub edge_angle: f64,
    /// The smallest of the five dihedral angles the move replaced (radians).
    pub old_min: f64,
    /// The smallest of the eight dihedral angles it made (radians).
    pub new_min: f64,
}

/// What one pass did, with every move it made.
#[derive(Debug, Clone, PartialEq)]
pub struct PassOutcome {
    /// Counts.
    pub stats: PassStats,
    /// The accepted moves, in the order they were applied.
    pub moves: Vec<Move>,
}

/// Runs the heuristic pass by pass on a borrowed mesh.
///
/// [`optimise`](crate::optimise) is this in a loop; use the type directly to observe each pass
/// (a progress bar, or the property tests that check the mesh after every pass).
pub struct Optimiser<'m> {
    mesh: &'m mut TriMesh,
    options: OptimiseOptions,
    twins: Vec<u32>,
    /// Triangles whose corners are collinear (only input ones can be: new triangles are proper).
    degenerate: Vec<bool>,
    before: DihedralStats,
    volume_before: f64,
    passes: Vec<PassStats>,
    converged: bool,
    /// A reusable buffer for neighbourhood queries.
    scratch: Vec<u32>,
    /// The broad phase, kept across passes and rebuilt when stale.
    grid: Option<SpatialGrid>,
}

/// Why a candidate was turned down.
enum Rejection {
    Outside,
    NoGain,
    Intersecting,
}

/// The geometry of one selected edge, read before anything changes.
struct Site {
    t1: usize,
    t2: usize,
    i: u32,
    j: u32,
    a: u32,
    b: u32,
    /// The twins of the four outer half-edges `j→a`, `a→i` (first face), `i→b`, `b→j` (second).
    outer: [u32; 4],
    old_triangles: [[u32; 3]; 2],
}

impl<'m> Optimiser<'m> {
    /// Checks `mesh` and `options` and prepares the half-edge view. Changes nothing.
    pub fn new(mesh: &'m mut TriMesh, options: &OptimiseOptions) -> Result<Self, OptimiseError> {
        options.validate()?;
        validate_mesh(mesh)?;
        let twins = build_twins(mesh)?;
        let degenerate = (0..mesh.triangles.len())
            .map(|t| {
                let [p, q, r] = mesh.corners(t);
                collinear3(p, q, r)
            })
            .collect();
        let volume_before = signed_volume(mesh);
        let mut optimiser = Optimiser {
            mesh,
            options: options.clone(),
            twins,
            degenerate,
            before: DihedralStats::of_sorted(&[]),
            volume_before,
            passes: Vec::new(),
            converged: false,
            scratch: Vec::new(),
            grid: None,
        };
        optimiser.before = DihedralStats::of_sorted(&optimiser.angles_deg());
        Ok(optimiser)
    }

    /// Every edge's dihedral angle in degrees, ascending; the same values as
    /// [`DihedralStats::of_mesh`] reads (one per twin pair, by `dihedral_between`), without
    /// building the core's edge list again.
    fn angles_deg(&self) -> Vec<f64> {
        let mut angles: Vec<f64> = (0..self.twins.len())
            .filter(|&h| (self.twins[h] as usize) > h)
            .map(|h| self.angle(h / 3, self.twins[h] as usize / 3).to_degrees())
            .collect();
        angles.sort_unstable_by(f64::total_cmp);
        angles
    }

    /// The mesh as it is now.
    pub fn mesh(&self) -> &TriMesh {
        self.mesh
    }

    /// Passes run so far.
    pub fn passes_run(&self) -> usize {
        self.passes.len()
    }

    /// True once a pass improved no edge: further passes would change nothing.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// True when another pass may change the mesh: not converged and below `max_passes`.
    pub fn wants_another_pass(&self) -> bool {
        !self.converged && self.passes.len() < self.options.max_passes
    }

    /// The edge `i j` is locked: both ends on a contour at the same height, so it may be a
    /// contour edge (or a chord of a flat cap, which is flat and never selected anyway).
    fn locked(&self, i: u32, j: u32) -> bool {
        let (ci, cj) = (self.mesh.classes[i as usize], self.mesh.classes[j as usize]);
        self.options.lock_contours
            && ci.is_on_contour()
            && cj.is_on_contour()
            && self.mesh.positions[i as usize].z == self.mesh.positions[j as usize].z
    }

    fn angle(&self, t: usize, u: usize) -> f64 {
        dihedral_between(self.mesh, t, u)
    }

    /// One pass of paper §3: measure every edge, visit those below γ sharpest first, and
    /// replace each whose two faces are still untouched in this pass by a Steiner point when a
    /// candidate of the schedule is accepted.
    pub fn run_pass(&mut self) -> PassOutcome {
        let mut stats = PassStats::default();
        let mut work: Vec<(f64, u32)> = Vec::new();
        let normals: Vec<DVec3> = (0..self.mesh.triangles.len())
            .map(|t| {
                let [a, b, c] = self.mesh.corners(t);
                (b - a).cross(c - a)
            })
            .collect();
        // The dihedral angle is below γ exactly when the normals turn by more than π − γ.
        let cos_turn = (PI - self.options.target_angle).cos() + SCREEN_SLACK;
        for h in 0..self.twins.len() {
            let twin = self.twins[h] as usize;
            if twin < h {
                continue;
            }
            stats.edges_examined += 1;
            let (n1, n2) = (normals[h / 3], normals[twin / 3]);
            let bound = cos_turn * (n1.length_squared() * n2.length_squared()).sqrt();
            // Not `<` (NaN included): the normals turn by less than π − γ.
            if n1.dot(n2).partial_cmp(&bound) != Some(Ordering::Less) {
                continue;
            }
            let angle = self.angle(h / 3, twin / 3);
            if angle < self.options.target_angle {
                stats.edges_below_target += 1;
                let tri = self.mesh.triangles[h / 3];
                if self.locked(tri[h % 3], tri[(h + 1) % 3]) {
                    stats.edges_locked += 1;
                } else {
                    work.push((angle, h as u32));
                }
            }
        }
        // Sharpest first; ties by half-edge index so that the order is total and reproducible.
        work.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));

        let mut grid = match self.grid.take() {
            Some(grid) if !grid.is_stale() => grid,
            _ => SpatialGrid::build(self.mesh, self.options.grid),
        };
        // Room for every candidate to succeed, so that the arrays grow once per pass.
        let room = work.len();
        self.mesh.positions.reserve(room);
        self.mesh.classes.reserve(room);
        self.mesh.triangles.reserve(2 * room);
        self.twins.reserve(6 * room);
        self.degenerate.reserve(2 * room);
        let mut used = Vec::with_capacity(self.mesh.triangles.len() + 2 * room);
        used.resize(self.mesh.triangles.len(), false);
        let mut moves = Vec::new();
        for &(_, h) in &work {
            let h = h as usize;
            let (t1, t2) = (h / 3, self.twins[h] as usize / 3);
            if used[t1] || used[t2] {
                continue;
            }
            if self.mesh.triangles.len() + 2 > MAX_TRIANGLES {
                break;
            }
            stats.edges_tried += 1;
            if let Some(m) = self.try_edge(h, &mut grid, &mut stats) {
                // The two faces are gone, replaced by four; none may be touched again this
                // pass (the paper's step 4 forgets to mark them).
                used[t1] = true;
                used[t2] = true;
                used.extend([true, true]);
                stats.edges_improved += 1;
                moves.push(m);
            }
        }
        self.grid = Some(grid);
        self.converged = stats.edges_improved == 0;
        self.passes.push(stats);
        PassOutcome { stats, moves }
    }

    fn site(&self, h: usize) -> Option<Site> {
        let (t1, s1) = (h / 3, h % 3);
        let h2 = self.twins[h] as usize;
        let (t2, s2) = (h2 / 3, h2 % 3);
        let f1 = self.mesh.triangles[t1];
        let f2 = self.mesh.triangles[t2];
        let (i, j, a) = (f1[s1], f1[(s1 + 1) % 3], f1[(s1 + 2) % 3]);
        let b = f2[(s2 + 2) % 3];
        // a = b only in a two-triangle pillow; the split would be non-manifold.
        if a == b || self.degenerate[t1] || self.degenerate[t2] {
            return None;
        }
        let outer = [
            self.twins[3 * t1 + (s1 + 1) % 3],
            self.twins[3 * t1 + (s1 + 2) % 3],
            self.twins[3 * t2 + (s2 + 1) % 3],
            self.twins[3 * t2 + (s2 + 2) % 3],
        ];
        Some(Site {
            t1,
            t2,
            i,
            j,
            a,
            b,
            outer,
            old_triangles: [f1, f2],
        })
    }

    /// Tries the schedule on the edge of half-edge `h`; applies and returns the first accepted
    /// candidate.
    fn try_edge(
        &mut self,
        h: usize,
        grid: &mut SpatialGrid,
        stats: &mut PassStats,
    ) -> Option<Move> {
        let site = self.site(h)?;
        let Site {
            t1,
            t2,
            i,
            j,
            a,
            b,
            outer,
            ..
        } = site;
        let p = |v: u32| self.mesh.positions[v as usize];
        let (pi, pj, pa, pb) = (p(i), p(j), p(a), p(b));
        if orient3d(pi, pj, pa, pb) == Ordering::Equal {
            // Flat (or folded flat): no point lies strictly inside.
            stats.candidates_outside += self.options.schedule.len();
            return None;
        }
        let g = outer.map(|o| o as usize / 3); // faces across j→a, a→i, i→b, b→j
        let edge_angle = self.angle(t1, t2);
        let old_min = [
            edge_angle,
            self.angle(t1, g[0]),
            self.angle(t1, g[1]),
            self.angle(t2, g[2]),
            self.angle(t2, g[3]),
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        let pc = (pi + pj) * 0.5;
        let pd = (pa + pb) * 0.5;

        // Put the new topology in place, then move k along the schedule.
        let k = self.mesh.push_vertex(pc, VertexClass::Optimiser);
        let t3 = self.mesh.triangles.len();
        let t4 = t3 + 1;
        self.mesh.triangles[t1] = [i, k, a];
        self.mesh.triangles[t2] = [j, k, b];
        self.mesh.triangles.push([k, j, a]);
        self.mesh.triangles.push([k, i, b]);
        let mut neighbourhood: Option<Option<Vec<u32>>> = None;
        for step in 0..self.options.schedule.len() {
            let t = self.options.schedule[step];
            // The paper's t·p_c + (1 − t)·p_d: larger t is closer to the removed edge.
            let pk = pc * t + pd * (1.0 - t);
            match self.judge(pk, &site, [t3, t4], old_min, grid, &mut neighbourhood) {
                Ok(new_min) => {
                    self.apply(&site, [t3, t4], grid);
                    self.recycle(neighbourhood);
                    return Some(Move {
                        edge: [i, j],
                        opposite: [a, b],
                        steiner: k,
                        t,
                        edge_angle,
                        old_min,
                        new_min,
                    });
                }
                Err(Rejection::Outside) => stats.candidates_outside += 1,
                Err(Rejection::NoGain) => stats.candidates_no_gain += 1,
                Err(Rejection::Intersecting) => stats.candidates_intersecting += 1,
            }
        }
        // Nothing accepted: put everything back.
        self.recycle(neighbourhood);
        self.mesh.triangles.truncate(t3);
        self.mesh.triangles[t1] = site.old_triangles[0];
        self.mesh.triangles[t2] = site.old_triangles[1];
        self.mesh.positions.pop();
        self.mesh.classes.pop();
        None
    }

    /// Keeps a neighbourhood's buffer for the next query.
    fn recycle(&mut self, neighbourhood: Option<Option<Vec<u32>>>) {
        if let Some(Some(buffer)) = neighbourhood {
            self.scratch = buffer;
        }
    }

    /// Places the Steiner point at `pk` and decides: strictly inside the tetrahedron `i j a b`
    /// (so no triangle flips or degenerates), no affected angle below the old minimum (plus
    /// `min_gain`), and no conflict with the neighbourhood. Returns the new local minimum.
    fn judge(
        &mut self,
        pk: DVec3,
        site: &Site,
        [t3, t4]: [usize; 2],
        old_min: f64,
        grid: &SpatialGrid,
        neighbourhood: &mut Option<Option<Vec<u32>>>,
    ) -> Result<f64, Rejection> {
        let Site {
            t1,
            t2,
            i,
            j,
            a,
            b,
            outer,
            ..
        } = *site;
        let p = |v: u32| self.mesh.positions[v as usize];
        let tet = [p(i), p(j), p(a), p(b)];
        if !strictly_inside_tetrahedron(pk, tet) {
            return Err(Rejection::Outside);
        }
        let k = self.mesh.positions.len() - 1;
        self.mesh.positions[k] = pk;
        let g = outer.map(|o| o as usize / 3);
        let new_min = [
            self.angle(t3, g[0]), // j a
            self.angle(t1, g[1]), // a i
            self.angle(t4, g[2]), // i b
            self.angle(t2, g[3]), // b j
            self.angle(t1, t4),   // k i
            self.angle(t3, t2),   // k j
            self.angle(t1, t3),   // k a
            self.angle(t2, t4),   // k b
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        // Anything but `>=` (NaN included) is no gain.
        let needed = old_min + self.options.min_gain;
        if !matches!(
            new_min.partial_cmp(&needed),
            Some(Ordering::Greater | Ordering::Equal)
        ) {
            return Err(Rejection::NoGain);
        }
        let near = neighbourhood.get_or_insert_with(|| self.neighbourhood(tet, [t1, t2], grid));
        let Some(near) = near.as_deref() else {
            return Err(Rejection::Intersecting);
        };
        if self.conflicts(near, site, [t3, t4], pk) {
            return Err(Rejection::Intersecting);
        }
        Ok(new_min)
    }

    /// The triangles whose bounding boxes meet the tetrahedron's, except the two being
    /// replaced; `None` when one of them is degenerate (the exact tests assume proper
    /// triangles, so such a neighbourhood is left alone).
    fn neighbourhood(
        &mut self,
        tet: [DVec3; 4],
        skip: [usize; 2],
        grid: &SpatialGrid,
    ) -> Option<Vec<u32>> {
        let mut near = std::mem::take(&mut self.scratch);
        grid.near(bounding_box(&tet), &mut near);
        near.retain(|&t| t as usize != skip[0] && t as usize != skip[1]);
        let clean = !near.iter().any(|&t| self.degenerate[t as usize]);
        clean.then_some(near)
    }

    /// Does any new triangle meet a neighbour improperly, or does a neighbour's vertex lie in
    /// the region the surface sweeps (the tetrahedra `i j a k` and `i j b k`)?
    fn conflicts(&self, near: &[u32], site: &Site, [t3, t4]: [usize; 2], pk: DVec3) -> bool {
        let indexed = |t: usize| IndexedTriangle {
            vertices: self.mesh.triangles[t],
            corners: self.mesh.corners(t),
        };
        let fresh = [site.t1, t3, site.t2, t4].map(|t| {
            let tri = indexed(t);
            (tri, bounding_box(&tri.corners))
        });
        let site_vertices = [site.i, site.j, site.a, site.b];
        let [pi, pj, pa, pb] = site_vertices.map(|v| self.mesh.positions[v as usize]);
        let swept = [[pi, pj, pa, pk], [pi, pj, pb, pk]];
        let swept_box = bounding_box(&[pi, pj, pa, pb]);
        // The faces of the tetrahedron i j a b (which holds the new triangles and the swept
        // region), each with the orientation its fourth corner has, i.e. "inside".
        let corners = [pi, pj, pa, pb];
        let faces = [[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]].map(|[x, y, z, o]| {
            let (p, q, r) = (corners[x], corners[y], corners[z]);
            (
                [site_vertices[x], site_vertices[y], site_vertices[z]],
                [p, q, r],
                orient3d(p, q, r, corners[o]),
            )
        });
        // A neighbour whose vertices are all corners of one face or strictly outside that
        // face's plane meets the tetrahedron only in the corners (and edge) it shares with it,
        // where every contact with the new triangles is a shared vertex or edge: harmless.
        let harmless = |other: &IndexedTriangle| {
            faces.iter().any(|(ids, [p, q, r], inside)| {
                other.vertices.iter().zip(other.corners).all(|(v, c)| {
                    // A corner of the tetrahedron off this face is strictly inside it.
                    ids.contains(v)
                        || (!site_vertices.contains(v)
                            && orient3d(*p, *q, *r, c) == inside.reverse())
                })
            })
        };
        near.iter().any(|&n| {
            let other = indexed(n as usize);
            if harmless(&other) {
                return false;
            }
            let other_box = bounding_box(&other.corners);
            fresh.iter().any(|(tri, bbox)| {
                boxes_overlap(*bbox, other_box) && triangles_conflict(tri, &other)
            }) || other.vertices.iter().zip(other.corners).any(|(v, c)| {
                !site_vertices.contains(v)
                    && boxes_overlap((c, c), swept_box)
                    && swept.iter().any(|t| in_closed_tetrahedron(c, *t))
            })
        })
    }

    /// Makes the tentative split permanent: half-edge twins and the grid.
    fn apply(&mut self, site: &Site, [t3, t4]: [usize; 2], grid: &mut SpatialGrid) {
        let Site { t1, t2, outer, .. } = *site;
        let [x_ja, x_ai, x_ib, x_bj] = outer;
        let he = |t: usize, s: usize| (3 * t + s) as u32;
        self.twins.extend([0; 6]);
        let mut link = |x: u32, y: u32| {
            self.twins[x as usize] = y;
            self.twins[y as usize] = x;
        };
        // t1 = [i, k, a], t3 = [k, j, a], t2 = [j, k, b], t4 = [k, i, b].
        link(he(t1, 0), he(t4, 0)); // i k
        link(he(t1, 1), he(t3, 2)); // k a
        link(he(t1, 2), x_ai);
        link(he(t3, 0), he(t2, 0)); // k j
        link(he(t3, 1), x_ja);
        link(he(t2, 1), he(t4, 2)); // k b
        link(he(t2, 2), x_bj);
        link(he(t4, 1), x_ib);
        self.degenerate.extend([false, false]);
        for t in [t1, t2, t3, t4] {
            grid.insert(t as u32, bounding_box(&self.mesh.corners(t)));
        }
    }

    /// Ends the run and reports.
    pub fn finish(self) -> OptimiseReport {
        let after = after_stats(&self.angles_deg(), &self.before);
        let volume_after = signed_volume(self.mesh);
        OptimiseReport::new(
            self.before,
            after,
            (self.volume_before, volume_after),
            !self.options.lock_contours,
            self.passes,
        )
    }
}

fn validate_mesh(mesh: &TriMesh) -> Result<(), OptimiseError> {
    let vertices = mesh.positions.len();
    if mesh.classes.len() != vertices {
        return Err(OptimiseError::ClassCount {
            positions: vertices,
            classes: mesh.classes.len(),
        });
    }
    if mesh.triangles.len() > MAX_TRIANGLES / 2 || vertices >= u32::MAX as usize / 2 {
        return Err(OptimiseError::TooLarge {
            triangles: mesh.triangles.len(),
            limit: MAX_TRIANGLES / 2,
        });
    }
    for (triangle, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= vertices) {
            return Err(OptimiseError::VertexOutOfRange {
                triangle,
                vertex,
                vertices,
            });
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(OptimiseError::RepeatedVertex { triangle });
        }
    }
    if let Some(vertex) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(OptimiseError::NonFinite { vertex });
    }
    Ok(())
}

/// The twin of every half-edge, or the reason the mesh is not closed, manifold and oriented.
///
/// One flat sort of the half-edges by undirected edge (rather than
/// [`strata_core::checks::edge_uses`], which allocates per edge and dominated the set-up of a
/// million-triangle mesh); the error path uses the core checks to say what is wrong.
fn build_twins(mesh: &TriMesh) -> Result<Vec<u32>, OptimiseError> {
    let mut half: Vec<(u64, u32)> = Vec::with_capacity(mesh.triangles.len() * 3);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for s in 0..3 {
            let (a, b) = (tri[s], tri[(s + 1) % 3]);
            let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
            half.push((key, (3 * t + s) as u32));
        }
    }
    half.sort_unstable();
    let from = |h: u32| mesh.triangles[h as usize / 3][h as usize % 3];
    let mut twins = vec![0u32; half.len()];
    let mut k = 0;
    while k < half.len() {
        let pair = k + 1 < half.len()
            && half[k].0 == half[k + 1].0
            && (k + 2 == half.len() || half[k + 2].0 != half[k].0)
            && from(half[k].1) != from(half[k + 1].1);
        if !pair {
            return Err(topology_error(mesh));
        }
        let (x, y) = (half[k].1, half[k + 1].1);
        twins[x as usize] = y;
        twins[y as usize] = x;
        k += 2;
    }
    Ok(twins)
}

/// The most basic thing wrong with a mesh that is not closed, manifold and oriented.
fn topology_error(mesh: &TriMesh) -> OptimiseError {
    let stats = edge_stats(mesh);
    let uses = edge_uses(mesh);
    type Uses = [(u32, bool)];
    let first = |bad: fn(&Uses) -> bool| {
        uses.iter()
            .find(|e| bad(&e.uses))
            .map(|e| e.edge)
            .unwrap_or_default()
    };
    if stats.boundary > 0 {
        OptimiseError::NotClosed {
            boundary_edges: stats.boundary,
            first: first(|u| u.len() == 1),
        }
    } else if stats.non_manifold > 0 {
        OptimiseError::NonManifold {
            edges: stats.non_manifold,
            first: first(|u| u.len() > 2),
        }
    } else {
        OptimiseError::NotOriented {
            edges: stats.inconsistent,
            first: first(|u| u.len() == 2 && u[0].1 == u[1].1),
        }
    }
}

/// Checks that every half-edge's twin runs the same edge the other way (for tests).
#[cfg(test)]
pub(crate) fn twins_consistent(o: &Optimiser<'_>) -> bool {
    let tris = &o.mesh.triangles;
    let ends = |h: usize| {
        let t = tris[h / 3];
        (t[h % 3], t[(h + 1) % 3])
    };
    (0..o.twins.len()).all(|h| {
        let y = o.twins[h] as usize;
        o.twins[y] as usize == h && ends(h) == (ends(y).1, ends(y).0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::fixtures;

    #[test]
    fn half_edges_stay_consistent_through_the_passes() {
        for (name, mut mesh) in fixtures() {
            let options = OptimiseOptions::default();
            let mut o = Optimiser::new(&mut mesh, &options).expect("valid");
            assert!(twins_consistent(&o), "{name}");
            while o.wants_another_pass() {
                o.run_pass();
                assert!(twins_consistent(&o), "{name}");
                assert_eq!(o.twins.len(), o.mesh.triangles.len() * 3);
                assert_eq!(o.degenerate.len(), o.mesh.triangles.len());
            }
        }
    }

    #[test]
    fn the_angle_screen_agrees_with_the_exact_angle() {
        // Every edge below γ by dihedral_between must pass the atan2-free screen.
        for (name, mesh) in fixtures() {
            for gamma_deg in [60.0, 90.0, 120.0, 150.0, 179.9, 180.0] {
                let gamma: f64 = f64::to_radians(gamma_deg);
                let cos_turn = (PI - gamma).cos() + SCREEN_SLACK;
                for d in strata_core::checks::dihedral_angles(&mesh) {
                    let n = |t: u32| {
                        let [a, b, c] = mesh.corners(t as usize);
                        (b - a).cross(c - a)
                    };
                    let (n1, n2) = (n(d.triangles[0]), n(d.triangles[1]));
                    let screened =
                        n1.dot(n2) < cos_turn * (n1.length_squared() * n2.length_squared()).sqrt();
                    assert!(screened || d.angle >= gamma, "{name} {gamma_deg}: {d:?}");
                }
            }
        }
    }
}
