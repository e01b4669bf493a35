//! # strata-dihedral
//!
//! Step 6 of the pipeline, optional: the heuristic of paper §3 that flattens sharp dihedral angles
//! by inserting Steiner points, on any closed [`TriMesh`], never making a mesh worse.
//!
//! **Owns:** mesh optimisation. **Must not know:** contours, layers, files; it sees a mesh and
//! which vertices are locked.
//!
//! [`TriMesh`]: strata_core::TriMesh
#![cfg_attr(not(test), warn(clippy::unwrap_used))]
