//! # strata-overlay
//!
//! Steps 1–2 of the pipeline: normalise each slice onto the object's exact integer [`Grid`]
//! (even-odd fill, repairs reported), then overlay two adjacent slices into the coloured regions
//! of `P_lower \ P_upper` ("falling") and `P_upper \ P_lower` ("rising"), the junctions, the walls
//! and the split points, every edge carrying its provenance.
//!
//! It also turns GIS contour *lines* into the nested regions {h ≥ level} of a terrain
//! ([`regions_from_lines`]): the same exact 2D arrangements on the same grid.
//!
//! **Owns:** quantisation, the boolean engine (i_overlay's integer edge overlay; geo's BooleanOps
//! only as the test oracle), and [`check_layer_overlay`] / [`check_normalised_slice`], the
//! executable form of the contract.
//! **Must not know:** triangulation, heights, meshes, files. geo and i_overlay types never leave
//! this crate; it speaks `strata-core` types only.
//!
//! ## Design note
//!
//! **The grid.** [`choose_grid`] picks one grid per object: the step is the smallest power of two
//! with `extent / step ≤ 2^grid_bits` (default 30, so the step is between 2⁻³⁰ and 2⁻²⁹ of the
//! larger side of the bounding box), never finer than 2⁻⁴⁶ of the largest coordinate's power of two
//! (so every grid point near the object, and every point a 32nd of a step off the grid, is an
//! exact `f64`: converting back is exact and STCC's midpoints stay exact), with the
//! origin on the grid point nearest the box centre. Every grid coordinate then fits in
//! `±(2^29 + 1)`, inside i_overlay's `i32` range (`±(2^30 − 1)`). All 2D topology runs on these
//! integers; floats appear only at the border ([`Grid::position`]).
//!
//! **Provenance.** Every input edge handed to i_overlay carries a tag per slice (which edge, and
//! whether that slice's contour runs along it). i_overlay's `OverlayEdgeData` hooks keep the tag
//! oriented when an edge is flipped, copy it to both halves of a split and combine the tags of two
//! coinciding edges (a piece both slices share then carries both). So every output edge names its
//! segments by construction, never by a geometric look-up. The split hook also records every cut
//! (`edge a–b cut at p`), and replaying those records rebuilds, exactly, how each segment was cut:
//! the *refined* contour.
//!
//! **Snapping.** A crossing of two segments is rarely a grid point; i_overlay rounds it to a grid
//! point (snapping it onto a segment endpoint within its snap radius, which starts at one grid step
//! and grows while it iterates) and both segments are bent through that point. So a split point may
//! lie about a grid step off its segment; it is still, by identity, a point *of* that segment.
//! Rounding can, near a vertex where three contour lines (nearly) meet, pull two pieces of one
//! slice's contour onto the same grid point; the layer is then re-run with the offending segments
//! of the other slice routed exactly through the nearby vertices and through the ends of the
//! segments the conflict involves (extra splits, reported like any other), which makes those
//! crossings exact. The ends matter where two pieces of a contour leave a vertex at a very small
//! angle: a segment passing within a grid step of the vertex crosses both about a step divided by
//! the angle away, and that is where their rounded crossings meet. If that does not help after a
//! few rounds (each reaching twice as far), [`OverlayError::SnapConflict`] is returned rather than
//! a contour that touches itself. Normalisation closes the near-spikes whose two edges stay within
//! a grid step or two of each other farther from their tip than those rounds reach.
//!
//! **One layer.** The refined lower contour (normalised vertices, then `lower_extra_splits`
//! inserted as vertices in order of their projection onto their segments) is the subject and the
//! refined upper contour the clip, both with the even-odd rule. One full i_overlay run extracts the
//! falling regions (`Difference`) and cuts every segment; from that cut every contour *piece* is
//! known, and each is classified exactly once:
//! - a piece of one slice only bounds a falling region when it lies outside the other slice's
//!   region and a rising one when it lies inside (the falling output says which);
//! - a piece both slices share with the solid on opposite sides is a Blue edge of a falling region
//!   and a Red edge of a rising region;
//! - a piece both slices share with the solid on the same side is a wall (the only pieces left
//!   after the falling output that appear, with equal endpoints and direction, in both slices).
//!
//! The rising pieces are then linked into rings directly (at a node with several ways out, the
//! first one clockwise from the way in) and holes assigned to outer rings by exact containment of
//! a hole edge's midpoint, with bounding boxes to skip most candidates (i_overlay's sweep takes over
//! when that would be expensive). Region rings are cut at repeated vertices into simple rings
//! (outer counter-clockwise, holes clockwise). [`cut_contours`] returns both contours exactly as
//! the layer cut them.
//!
//! **Places, splits, junctions.** A point lies on both contours exactly when it is a vertex of
//! both, an extra split of one lying on the other, or a point where i_overlay cut a segment; those
//! points form a small table with both places set (a normalised vertex is named by its first
//! occurrence, so pinches have one identity). Every other boundary vertex takes its place from the
//! tags of its edges. A region vertex strictly inside a segment splits that segment:
//! `lower_splits`/`upper_splits` are those points plus the extra splits, in order along each
//! segment; a point inside a segment of both slices that neither had as an extra split (a
//! rounded crossing whose neighbouring pieces then coincided) splits both. A wall endpoint that is
//! a refined point of one slice only lies `OnSegment` of the other and is not added to the other's
//! splits (when i_overlay snapped it onto that segment it may lie about a grid step off it; the
//! wall absorbs that sliver). `junctions` are the table's points on both contours.
//!
//! **Bookkeeping identity** (checked by [`check_layer_overlay`]): cut every segment of a slice at
//! the refined points of both slices. Then every resulting piece of the lower contour is, exactly
//! once, either a Blue edge of one region (falling when the piece lies outside `P_upper`, rising
//! when inside, and falling when it is shared with the solid on opposite sides) or a wall piece;
//! likewise every piece of the upper contour is exactly one Red edge or one wall piece. There is no
//! fourth kind: a piece of one contour has that slice's solid on its left and not on its right,
//! while the other slice's solid is on both sides or neither unless the piece lies on the other
//! contour too; so the piece borders `P_lower ∩ P_upper` on one side and a region on the other, or a
//! region and the outside of the union, or — if shared — is a wall or an edge of a falling and a
//! rising region. A piece bordering the intersection on one side and the outside of the union on
//! the other has to change both slices at once, so it lies on both contours with the solid on the
//! same side: it is a wall. Walls run with the solid on their left in both slices; Blue edges of
//! falling regions and Red edges of rising regions run along their contour, Blue edges of rising
//! and Red edges of falling regions against it.
//!
//! **Fixpoint.** Given extra splits that include everything a previous call returned, those
//! points come back (extras always do), plus only new ones: the extras make the earlier crossings
//! exact, and only where an extra bends a segment away from a point it had been snapped onto can
//! a new crossing appear. Splits are listed in order along each segment as the layer cut it; once
//! every split was given as an extra (the fixpoint), that is the order of their projections onto
//! the segment, and calling again returns an identical layer.
//!
//! [`Grid`]: strata_core::Grid
//! [`Grid::position`]: strata_core::Grid::position
#![cfg_attr(not(test), warn(clippy::unwrap_used))]

mod align;
mod check;
mod engine;
mod grid;
mod layer;
mod lines;
mod normalise;

use strata_core::{DVec2, Side};
use thiserror::Error;

pub use align::{AlignOptions, AlignmentPlan, Holds, LayerPart, overlay_part, plan_alignment};
pub use check::{check_layer_overlay, check_normalised_slice, cut_contours};
pub use grid::choose_grid;
pub use layer::overlay_layer;
pub use lines::{
    LevelRegion, LevelRegions, LineChange, LineEndTolerance, LineNote, LineRegionOptions,
    LinesError, regions_from_lines,
};
pub use normalise::{normalise_slice, ring_sources};

/// Policy of the overlay stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverlayOptions {
    /// Resolution of the object's grid: the bounding box's larger side spans at most
    /// `2^grid_bits` grid steps (see [`choose_grid`]). At most 30 (the integer engine works on
    /// `i32` with coordinates up to `2^30`), at least 1. The default, 30, gives a step of about
    /// 10⁻⁹ of the object's size: far below any scanner's resolution, yet with room for the
    /// engine's exact arithmetic.
    pub grid_bits: u32,
}

impl Default for OverlayOptions {
    fn default() -> Self {
        OverlayOptions { grid_bits: 30 }
    }
}

impl OverlayOptions {
    /// The largest supported [`OverlayOptions::grid_bits`].
    pub const MAX_GRID_BITS: u32 = 30;

    fn validate(&self) -> Result<(), OverlayError> {
        if (1..=Self::MAX_GRID_BITS).contains(&self.grid_bits) {
            Ok(())
        } else {
            Err(OverlayError::GridBitsOutOfRange {
                grid_bits: self.grid_bits,
            })
        }
    }
}

/// What is wrong with a normalised slice handed to [`overlay_layer`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum SliceProblem {
    /// The ring has fewer than three vertices.
    #[error("the ring has fewer than three vertices")]
    TooFewVertices,
    /// The position is not exactly a point of the grid (or lies outside its range).
    #[error("the vertex is not a point of the grid")]
    NotOnGrid,
    /// The vertex equals the next one.
    #[error("the vertex equals the next one")]
    RepeatedVertex,
}

/// What is wrong with an extra split point handed to [`overlay_layer`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum SplitProblem {
    /// The split names a segment the slice does not have.
    #[error("it names a segment the slice does not have")]
    UnknownSegment,
    /// The position is not exactly a point of the grid (or lies outside its range).
    #[error("its position is not a point of the grid")]
    NotOnGrid,
}

/// Errors of the overlay stage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OverlayError {
    /// [`OverlayOptions::grid_bits`] is outside `1..=30`.
    #[error("grid_bits = {grid_bits} is outside the supported range 1..=30")]
    GridBitsOutOfRange {
        /// The value given.
        grid_bits: u32,
    },
    /// The grid's step is not a positive power of two, or its origin is not a grid point.
    #[error(
        "the grid (origin {origin}, step {step}) is not a power-of-two grid with its origin on a grid point"
    )]
    InvalidGrid {
        /// The grid's origin.
        origin: DVec2,
        /// The grid's step.
        step: f64,
    },
    /// A coordinate is NaN or infinite.
    #[error("slice {} (z = {z}), ring {ring}, point {point}: the coordinate is not a finite number", slice.map_or("?".to_owned(), |s| s.to_string()))]
    NonFinite {
        /// Slice index within the object, when known.
        slice: Option<usize>,
        /// The slice's z.
        z: f64,
        /// Ring index within the slice.
        ring: usize,
        /// Point index within the ring.
        point: usize,
    },
    /// A point lies too far from the grid's origin for the integer engine (the grid was chosen
    /// for another object).
    #[error(
        "slice z = {z}, ring {ring}, point {point}: the point lies outside the range of the object's grid"
    )]
    OutsideGrid {
        /// The slice's z.
        z: f64,
        /// Ring index within the slice.
        ring: usize,
        /// Point index within the ring.
        point: usize,
    },
    /// A normalised slice handed to [`overlay_layer`] is not one [`normalise_slice`] could
    /// have produced on this grid.
    #[error("{side:?} slice (z = {z}), ring {ring}, vertex {vertex}: {problem}")]
    InvalidSlice {
        /// Which slice of the layer.
        side: Side,
        /// The slice's z.
        z: f64,
        /// Ring index.
        ring: usize,
        /// Vertex index.
        vertex: usize,
        /// What is wrong.
        problem: SliceProblem,
    },
    /// An extra split point handed to [`overlay_layer`] is unusable.
    #[error("extra split #{index} of the {side:?} slice: {problem}")]
    InvalidSplit {
        /// Which slice's extra splits.
        side: Side,
        /// Index in the list given.
        index: usize,
        /// What is wrong.
        problem: SplitProblem,
    },
    /// A slice has more edges than the engine's tags can name (2³¹ − 1).
    #[error("a slice has {edges} edges, more than the overlay can tag")]
    TooManyEdges {
        /// The number of edges.
        edges: usize,
    },
    /// Snapping a crossing to the grid made one slice's contour touch or overlap itself away from
    /// its vertices (two of its features lay within a few grid steps of each other, where the
    /// other contour crossed them), and routing the other contour through the nearby vertices did
    /// not resolve it.
    #[error(
        "snapping made the {side:?} contour touch itself at {position}, away from its vertices"
    )]
    SnapConflict {
        /// The slice whose contour touches itself.
        side: Side,
        /// Where.
        position: DVec2,
    },
    /// An internal invariant of the overlay failed: a bug, reported instead of a wrong result.
    #[error("internal overlay inconsistency: {0}")]
    Internal(String),
}
