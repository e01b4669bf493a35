//! # strata
//!
//! Closed, watertight 3D solids from stacks of parallel planar contours, by the contour
//! interpolation of Bereg, Jiang and Zhu ("Contour Interpolation with Bounded Dihedral Angles").
//!
//! This is the facade: it re-exports each stage crate as a module and wires them together.
//! It owns the order of the stages and the parallelism over layers and objects; it owns no
//! geometry of its own.
#![cfg_attr(not(test), warn(clippy::unwrap_used))]

pub use strata_core as core;
pub use strata_dihedral as dihedral;
pub use strata_io as io;
pub use strata_lift as lift;
pub use strata_overlay as overlay;
pub use strata_stcc as stcc;
