//! # strata-stcc
//!
//! Step 3 of the pipeline: the Steiner triangulation with colour constraints of paper §2 on one
//! coloured region — spade's constrained Delaunay triangulation T1, then the colour repairs
//! (2a, 2b, 2c) giving T2 — and the executable checks of constraints 1–3.
//!
//! **Owns:** everything about 2D triangulation. **Must not know:** how regions were computed,
//! heights, meshes, files. spade types never leave this crate.
#![cfg_attr(not(test), warn(clippy::unwrap_used))]
