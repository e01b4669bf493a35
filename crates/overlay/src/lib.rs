//! # strata-overlay
//!
//! Steps 1–2 of the pipeline: normalise each slice onto the object's exact integer [`Grid`]
//! (even-odd fill, repairs reported), then overlay two adjacent slices into the coloured regions
//! of `P_lower \ P_upper` and `P_upper \ P_lower`, the junctions, the walls and the split points,
//! every edge carrying its provenance.
//!
//! **Owns:** quantisation, the boolean engine (i_overlay; geo's BooleanOps as test oracle).
//! **Must not know:** triangulation, heights, meshes, files. geo and i_overlay types never leave
//! this crate; it speaks `strata-core` types only.
//!
//! [`Grid`]: strata_core::Grid
#![cfg_attr(not(test), warn(clippy::unwrap_used))]
