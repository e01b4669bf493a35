//! What the caller can tune, and what goes wrong.

use std::f64::consts::PI;

use strata_core::checks::Edge;
use thiserror::Error;

use crate::grid::GridSizing;

/// Options of [`optimise`](crate::optimise). Angles are in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimiseOptions {
    /// Most passes to run (each pass visits every edge once). Default **2**: on Strata-like
    /// meshes the first pass brings most of the gain and the second another quarter to a half
    /// of it, while a third adds only 1–2° more for another 13–34 % triangles
    /// (docs/QUALITY.md has the sweep). The CLI's `--optimise=N` sets this.
    pub max_passes: usize,
    /// γ: only edges whose dihedral angle is below this are worth a Steiner point; a pass that
    /// improves none of them ends the run. Default **120°** (2π/3): creases where the normal
    /// turns by more than 60°. At 90° the optimiser barely reaches the worst edges of a pixel
    /// staircase (their mean of the worst 10 % sits near 90°); above 120° it subdivides the
    /// mesh several times over for little more (docs/QUALITY.md has the sweep).
    pub target_angle: f64,
    /// Lock the input contours (default **true**): an edge whose two ends are on-contour
    /// vertices ([`VertexClass::is_on_contour`](strata_core::VertexClass::is_on_contour)) at
    /// the same height `z` is never removed, so every contour edge survives. No vertex is ever
    /// moved or removed in any case. `false` lets contour edges be split too (the output then
    /// no longer contains the contours exactly; the report says `unlocked`).
    pub lock_contours: bool,
    /// The parameters `t` tried in order for the Steiner point `t·p_c + (1 − t)·p_d`, where
    /// `p_c` is the midpoint of the removed edge and `p_d` the midpoint of the two opposite
    /// vertices. Default **0.5, 0.6, 0.7, 0.8, 0.9** (the paper's): the midpoint of `p_c p_d`
    /// first, then ever closer to the removed edge. Each must lie strictly between 0 and 1.
    pub schedule: Vec<f64>,
    /// The least rise of the local minimum dihedral angle that a Steiner point must buy, in
    /// radians. A candidate is accepted only when none of the eight angles it touches is below
    /// the old minimum of the five it replaces plus this. Default **1e-6** (about 0.00006°): it
    /// only keeps rounding noise from adding points; 0 is the paper's rule read literally.
    pub min_gain: f64,
    /// Cell sizing of the spatial grid behind the intersection tests (speed only).
    pub grid: GridSizing,
}

impl Default for OptimiseOptions {
    fn default() -> Self {
        OptimiseOptions {
            max_passes: 2,
            target_angle: 2.0 * PI / 3.0,
            lock_contours: true,
            schedule: vec![0.5, 0.6, 0.7, 0.8, 0.9],
            min_gain: 1e-6,
            grid: GridSizing::default(),
        }
    }
}

impl OptimiseOptions {
    /// Checks the options, naming the first bad one.
    pub fn validate(&self) -> Result<(), OptimiseError> {
        let bad = |option: &'static str, problem: &'static str| {
            Err(OptimiseError::InvalidOption { option, problem })
        };
        if !(self.target_angle > 0.0 && self.target_angle <= PI) {
            return bad("target_angle", "must be in (0, π] radians");
        }
        if self.schedule.is_empty() {
            return bad("schedule", "must name at least one parameter");
        }
        if !self.schedule.iter().all(|&t| t > 0.0 && t < 1.0) {
            return bad(
                "schedule",
                "every parameter must lie strictly between 0 and 1",
            );
        }
        if !(self.min_gain >= 0.0 && self.min_gain.is_finite()) {
            return bad("min_gain", "must be finite and not negative");
        }
        let g = self.grid;
        let cell_ok = g.cell_per_median_extent > 0.0 && g.cell_per_median_extent.is_finite();
        let count_ok = g.max_cells_per_triangle >= 1.0 && g.max_cells_per_triangle.is_finite();
        if !(cell_ok && count_ok) {
            return bad(
                "grid",
                "cell factor must be positive, cells per triangle at least 1",
            );
        }
        Ok(())
    }
}

/// Why a mesh cannot be optimised. The optimiser needs a closed, consistently oriented,
/// edge-manifold mesh with valid indices; it changes nothing when it returns an error.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimiseError {
    /// An option is out of range.
    #[error("invalid option `{option}`: {problem}")]
    InvalidOption {
        /// The option's field name.
        option: &'static str,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// `classes` and `positions` differ in length.
    #[error("the mesh has {positions} positions but {classes} vertex classes")]
    ClassCount {
        /// Number of positions.
        positions: usize,
        /// Number of classes.
        classes: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but the mesh has {vertices}")]
    VertexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The bad index.
        vertex: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A triangle uses one vertex twice.
    #[error("triangle {triangle} uses a vertex twice")]
    RepeatedVertex {
        /// The triangle.
        triangle: usize,
    },
    /// A vertex position is NaN or infinite.
    #[error("vertex {vertex} has a non-finite position")]
    NonFinite {
        /// The vertex.
        vertex: usize,
    },
    /// Some edges have only one triangle: the surface has holes.
    #[error("the mesh is not closed: {boundary_edges} edges have one triangle (first: {first:?})")]
    NotClosed {
        /// Number of boundary edges.
        boundary_edges: usize,
        /// The smallest such edge.
        first: Edge,
    },
    /// Some edges have three or more triangles.
    #[error(
        "the mesh is not edge-manifold: {edges} edges have three or more triangles (first: {first:?})"
    )]
    NonManifold {
        /// Number of such edges.
        edges: usize,
        /// The smallest such edge.
        first: Edge,
    },
    /// Some edges are used twice in the same direction: the triangles are not consistently
    /// oriented.
    #[error(
        "the mesh is not consistently oriented: {edges} edges are used twice in one direction (first: {first:?})"
    )]
    NotOriented {
        /// Number of such edges.
        edges: usize,
        /// The smallest such edge.
        first: Edge,
    },
    /// The mesh is too large for 32-bit half-edge indices.
    #[error("the mesh has {triangles} triangles; at most {limit} are supported")]
    TooLarge {
        /// Triangles in the mesh.
        triangles: usize,
        /// The limit.
        limit: usize,
    },
}
