//! # strata-dihedral
//!
//! Step 6 of the pipeline, optional: the heuristic of paper §3 that flattens sharp dihedral angles
//! by inserting Steiner points, on any closed [`TriMesh`], never making a mesh worse.
//!
//! **Owns:** mesh optimisation, and the exact 3D predicates and self-intersection check it
//! needs. **Must not know:** contours, layers, files; it sees a mesh and which vertices lie on a
//! contour ([`VertexClass`]).
//!
//! ## One pass
//! 1. Compute the dihedral angle of every edge (π flat, → 0 a knife fold; see
//!    [`strata_core::checks::EdgeDihedral`]).
//! 2. Visit the edges below the target γ **sharpest first** (the paper writes "decreasing" but
//!    sorts by ≤), ties by half-edge index.
//! 3. An edge `p_i p_j` is tried only when both its faces `p_i p_j p_a` and `p_j p_i p_b` are
//!    untouched in this pass. The Steiner point `p_k = t·p_c + (1 − t)·p_d`, with `p_c` the
//!    midpoint of `p_i p_j` and `p_d` the midpoint of `p_a p_b`, is tried for `t` = 0.5, 0.6, …,
//!    0.9: the midpoint of `p_c p_d` first, then ever **closer to the removed edge**, where the
//!    new angles at `p_k p_a` and `p_k p_b` approach 180° (the paper's remark that they "can be
//!    arbitrarily flat if p_k is chosen close to p_i p_j").
//! 4. A candidate is accepted when `p_k` lies strictly inside the tetrahedron `p_i p_j p_a p_b`
//!    (so none of the four new triangles flips or degenerates), none of the eight angles it
//!    touches (the quad edges `p_a p_i, p_i p_b, p_b p_j, p_j p_a` and the new edges to `p_k`) is
//!    below the old minimum of the quad edges and `p_i p_j` (plus a tiny `min_gain`), and the
//!    four new triangles meet no other triangle improperly nor swallow a vertex (exact
//!    predicates against the neighbourhood from a spatial grid). Then the two faces are replaced
//!    by four and **marked used** (the paper's step 4 forgets to), and so are the two new ones.
//!    A rejected edge leaves its faces untouched and free.
//!
//! Passes repeat until one improves nothing or `max_passes` is reached.
//!
//! ## What is guaranteed
//! Every move is an edge split, so the mesh stays closed, edge-manifold, consistently oriented,
//! with the same genus and components; vertices are never moved or removed. The minimum
//! dihedral angle over the edges a move touches strictly rises, so the mesh's minimum never
//! falls. A move never makes a triangle meet another one, and no vertex lies in the region it
//! sweeps, so a mesh free of self-intersections stays free of them and its solid changes only
//! by the swept tetrahedra. By default contour edges are locked ([`OptimiseOptions::lock_contours`]).
//! The optimiser is single-threaded and deterministic: the same mesh in gives the same mesh out.
//! [`check_moves`] judges its triangles in parallel (rayon) and gives the same verdict for any
//! thread count.
//!
//! docs/QUALITY.md (section "Dihedral optimiser") records the decisions and the measurements.
//!
//! [`TriMesh`]: strata_core::TriMesh
//! [`VertexClass`]: strata_core::VertexClass
#![cfg_attr(not(test), warn(clippy::unwrap_used))]

mod check;
mod grid;
mod optimiser;
mod options;
mod predicates;
mod report;
pub mod samples;

pub use check::{MoveCheck, check_moves, self_intersections};
pub use grid::GridSizing;
pub use optimiser::{MAX_TRIANGLES, Move, Optimiser, PassOutcome};
pub use options::{OptimiseError, OptimiseOptions};
pub use report::{DihedralStats, HISTOGRAM_BIN_DEG, HistogramBin, OptimiseReport, PassStats};

use strata_core::TriMesh;

/// Runs the paper §3 heuristic on `mesh` in place: passes until one improves no edge below
/// `options.target_angle` or `options.max_passes` have run.
///
/// The mesh must be closed, consistently oriented and edge-manifold, with valid indices, one
/// class per vertex, finite positions and no triangle using a vertex twice; otherwise an error
/// says what is wrong and the mesh is left unchanged.
pub fn optimise(
    mesh: &mut TriMesh,
    options: &OptimiseOptions,
) -> Result<OptimiseReport, OptimiseError> {
    let mut optimiser = Optimiser::new(mesh, options)?;
    while optimiser.wants_another_pass() {
        optimiser.run_pass();
    }
    Ok(optimiser.finish())
}

/// Optimises a copy of `mesh` and returns the report with the optimised copy: the measurement
/// to run on a fixture (`println!("{report}")` prints the before/after table for
/// docs/QUALITY.md).
pub fn measure(
    mesh: &TriMesh,
    options: &OptimiseOptions,
) -> Result<(OptimiseReport, TriMesh), OptimiseError> {
    let mut copy = mesh.clone();
    let report = optimise(&mut copy, options)?;
    Ok((report, copy))
}
