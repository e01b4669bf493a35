//! What the STCC stage hands to lift: a coloured 2D triangulation of one region.

use glam::DVec2;

use crate::layer::{Colour, ContourPoint};

/// The colour of a triangulation vertex (paper §2), with junctions kept apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VertexColour {
    /// On the lower contour only, within this region (height 0).
    Blue,
    /// On the upper contour only, within this region (height 1).
    Red,
    /// A Steiner point inside the region.
    Green,
    /// A boundary vertex where a blue and a red boundary edge of this region meet. It is lifted
    /// twice (a bottom and a top copy); for constraint 3 it counts as neither red nor blue.
    Junction,
}

/// One vertex of a region triangulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionVertex {
    /// Position in the plane (an exact grid point for boundary vertices).
    pub position: DVec2,
    /// Colour within this region.
    pub colour: VertexColour,
    /// Place on the lower contour (set for Blue and Junction vertices, and for Red vertices that
    /// also lie on the lower contour).
    pub lower: Option<ContourPoint>,
    /// Place on the upper contour (set for Red and Junction vertices, and for Blue vertices that
    /// also lie on the upper contour).
    pub upper: Option<ContourPoint>,
}

/// One triangle of a region triangulation, counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegionTriangle {
    /// Vertex indices, counter-clockwise.
    pub vertices: [u32; 3],
    /// `boundary[i]` is the colour of edge `vertices[i] → vertices[(i + 1) % 3]` when that edge
    /// is part of the region's boundary, `None` for an internal edge.
    pub boundary: [Option<Colour>; 3],
}

/// Quality figures of one STCC run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StccStats {
    /// α: the smallest angle of the constrained Delaunay triangulation T1, in radians.
    pub alpha_t1: f64,
    /// The smallest angle of the final triangulation T2, in radians.
    pub min_angle_t2: f64,
    /// Steiner points added at midpoints of edges violating constraint 2 (step 2a).
    pub steiner_midpoints: usize,
    /// Steiner points added to repair constraint 3 (step 2c).
    pub steiner_repairs: usize,
    /// Steiner points added because the region was a single mixed-colour triangle (or another
    /// case the paper's steps miss).
    pub steiner_extra: usize,
}

impl StccStats {
    /// All Steiner points added.
    pub fn steiner_total(&self) -> usize {
        self.steiner_midpoints + self.steiner_repairs + self.steiner_extra
    }
}

/// The STCC triangulation T2 of one coloured region.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RegionTriangulation {
    /// Vertices: the region's boundary vertices and the green Steiner points.
    pub vertices: Vec<RegionVertex>,
    /// Triangles, counter-clockwise, tiling the region exactly.
    pub triangles: Vec<RegionTriangle>,
    /// Quality figures.
    pub stats: StccStats,
}
