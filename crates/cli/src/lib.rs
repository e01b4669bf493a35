//! # strata-cli
//!
//! The `strata` command line (`src/main.rs`) and the parts of it other tools reuse: the
//! renderer ([`render`]), which `strata render`, `strata build --picture` and `cargo xtask docs`
//! draw with, and the layer drawing ([`layer`]) that `strata inspect` and `cargo xtask docs`
//! write.
//!
//! **Owns:** the command-line interface, the pictures. **Must not know:** how meshes are built
//! (it calls the `strata` facade) or how files are encoded (it calls `strata::io`).
#![cfg_attr(not(test), warn(clippy::unwrap_used))]

pub mod layer;
pub mod render;
