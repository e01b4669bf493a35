//! # strata-lift
//!
//! Steps 4–5 of the pipeline: give every triangulation vertex its height, duplicate junctions,
//! build walls and caps, and weld the layers of one object into a single closed mesh by source
//! identity, never by distance.
//!
//! **Owns:** heights ([`GreenHeight`]), fold relaxation, roof edge flips and green point
//! removal, junction copies,
//! wall strips, flat caps, welding
//! ([`MeshAssembler`], and [`assemble_in_parallel`], which makes the same mesh on rayon's
//! current pool) and the orientation of the output (triangles face out of the solid).
//! **Must not know:** how overlays or triangulations are computed (it receives `strata-core`
//! types), files, how many threads there are (the caller's pool decides; output never
//! depends on it).
//!
//! ## How a layer becomes surface
//! A layer lies between a lower slice at `z_lower` and an upper slice at `z_upper`.
//! - *Falling* regions (inside the lower slice only) carry a roof whose Blue vertices sit at
//!   `z_lower`, Red ones at `z_upper`, Green ones in between; the solid lies below the roof, so
//!   roof triangles keep the 2D counter-clockwise order (normals point up).
//! - *Rising* regions (inside the upper slice only) carry a roof with the solid above it, so their
//!   triangles are reversed.
//! - A junction vertex (a Blue and a Red boundary edge meet there) is lifted twice: a bottom copy
//!   on the lower contour and a top copy on the upper contour. Around it, each wedge of triangles
//!   from a Blue boundary edge to a Red one uses the bottom copy on its Blue side and the top copy
//!   on its Red side; where it switches (at an internal edge to a green vertex X, which STCC
//!   guarantees) one vertical triangle (bottom, top, X) closes the gap.
//! - Walls (contour pieces both slices share with the solid on the same side) become vertical
//!   strips: a zipper between the lower and the upper contour points along each run. A wall
//!   that closes into a loop and is far taller than its contour edges is cut into rows of
//!   Steiner points first ([`LiftOptions::wall_row_height`]), so that it is not a band of
//!   needles.
//! - A roof that folds below 30° has its green points moved along the layer's shear line,
//!   internal roof edges at folds or needles are flipped where the quadrilateral is convex in
//!   the plane, green points at the folds that remain are removed and their holes triangulated
//!   anew, and a region that still folds is lifted with the `Distance` heights where that folds
//!   less (the `relax`, `flip` and `remove` modules): the roof stays a graph over the same
//!   region.
//!
//! ## Identity
//! A vertex on a slice's contour is keyed by ([`ContourKey`]) the slice index and its exact
//! position. Positions are exact grid points and within a slice a position names exactly one
//! contour point, so this *is* source identity: two layers that share a slice produce the same
//! keys for the same contour points and are welded there. Steiner points are never shared
//! between layers and get fresh vertices.
#![cfg_attr(not(test), warn(clippy::unwrap_used))]

mod assemble;
mod fan;
mod field;
mod flip;
mod heights;
mod relax;
mod remove;
mod sheets;
mod walls;
mod zip;

use std::f64::consts::PI;

use glam::{DVec2, DVec3};
use strata_core::{
    ColouredPolygon, ContourPoint, LayerOverlay, RegionTriangulation, RegionVertex, VertexClass,
    VertexColour,
};
use thiserror::Error;

pub use assemble::{MeshAssembler, assemble_in_parallel};
pub use field::{SliceField, blend_time};
pub use heights::GreenHeight;
pub use sheets::{SheetSeparation, separate_sheets, separate_sheets_with};

/// Options of the lift stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftOptions {
    /// How green Steiner points get their height.
    pub green_height: GreenHeight,
    /// A lens (a region bounded by one Blue and one Red chain, between nearly coinciding
    /// contours) whose every rung is at most this many slice spacings long is lifted as a
    /// leaning wall, a zipper between its chains, instead of its STCC roof (see [`zips`]).
    /// 0 turns it off.
    pub lens_width: f64,
    /// A closed wall (the two slices' contours coincide along a whole ring, in the layer's
    /// aligned frame) is cut into rows of Steiner points so that a row is at most this many
    /// times as tall, in space, as the wall's median contour edge: a tilted tube whose
    /// contours have many short edges gets a wall of well-shaped triangles instead of needles
    /// a rung long. 0 keeps the plain zipper.
    pub wall_row_height: f64,
}

impl Default for LiftOptions {
    fn default() -> Self {
        LiftOptions {
            green_height: GreenHeight::default(),
            lens_width: 1.0,
            wall_row_height: 4.0,
        }
    }
}

/// True when lift builds `region` of a layer `dz` thick as a zipper between its chains (a
/// thin lens, see [`LiftOptions::lens_width`]); its triangulation is then not used, and the
/// caller may pass an empty one.
pub fn zips(region: &ColouredPolygon, dz: f64, options: &LiftOptions) -> bool {
    options.lens_width > 0.0 && zip::zip_lens(region, dz, options.lens_width * dz).is_some()
}

/// What went wrong while lifting. Every variant means an earlier stage broke its contract; the
/// message says which layer and region so that the input can be reproduced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LiftError {
    /// A boundary vertex lacks its place on the contour its colour says it lies on.
    #[error("{region}: vertex {vertex} is {colour:?} but has no place on that slice's contour")]
    MissingContourPlace {
        /// Which region.
        region: RegionId,
        /// Vertex index in the region triangulation.
        vertex: usize,
        /// Its colour.
        colour: VertexColour,
    },
    /// A vertex lies on a slice that does not exist in this layer (a tent's empty side).
    #[error("{region}: vertex {vertex} lies on the {side} slice, which is empty in this layer")]
    VertexOnEmptySlice {
        /// Which region.
        region: RegionId,
        /// Vertex index in the region triangulation.
        vertex: usize,
        /// `"lower"` or `"upper"`.
        side: &'static str,
    },
    /// A junction's wedge from a Blue to a Red boundary edge holds a single triangle, so there is
    /// no internal edge to a green vertex where the bottom and top copies could meet.
    #[error(
        "{region}: junction vertex {vertex} has a blue-to-red wedge of one triangle; STCC must put a green vertex there"
    )]
    JunctionWithoutGreenEdge {
        /// Which region.
        region: RegionId,
        /// Vertex index in the region triangulation.
        vertex: usize,
    },
    /// A junction's wedge switches from bottom to top copy across an edge whose other end is
    /// not green.
    #[error(
        "{region}: junction vertex {vertex} switches copies across an edge to a non-green vertex"
    )]
    JunctionSwitchNotGreen {
        /// Which region.
        region: RegionId,
        /// Vertex index in the region triangulation.
        vertex: usize,
    },
    /// The triangles around a junction do not form wedges bounded by boundary edges.
    #[error("{region}: the triangles around junction vertex {vertex} do not form proper wedges")]
    BrokenFan {
        /// Which region.
        region: RegionId,
        /// Vertex index in the region triangulation.
        vertex: usize,
    },
    /// A wall run ends at a point that is not on both refined contours.
    #[error("layer wall at ({x}, {y}): a wall run must start and end at a point of both contours")]
    WallEndNotShared {
        /// Position of the offending point.
        x: f64,
        /// Position of the offending point.
        y: f64,
    },
    /// Wall pieces do not chain into runs (two pieces start at the same point).
    #[error("layer wall at ({x}, {y}): wall pieces branch; they must chain into simple runs")]
    WallBranches {
        /// Position of the offending point.
        x: f64,
        /// Position of the offending point.
        y: f64,
    },
    /// A wall touches a slice that does not exist in this layer.
    #[error("a wall lies in a layer with an empty slice")]
    WallOnEmptySlice,
}

/// Names a region in error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegionId {
    /// True for a rising region, false for falling.
    pub rising: bool,
    /// Index in the layer's falling or rising list.
    pub index: usize,
}

impl std::fmt::Display for RegionId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.rising { "rising" } else { "falling" };
        write!(f, "{kind} region {}", self.index)
    }
}

/// The identity of a point on a slice's contour: the slice and the exact position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ContourKey {
    /// Slice index within the object.
    pub slice: u32,
    /// Bits of the x coordinate (with −0 folded into +0).
    pub x_bits: u64,
    /// Bits of the y coordinate (with −0 folded into +0).
    pub y_bits: u64,
}

impl ContourKey {
    /// The key of the point at `position` on slice `slice`.
    pub fn new(slice: u32, position: DVec2) -> Self {
        // Adding +0.0 folds −0.0 into +0.0 so that both spellings of zero weld.
        ContourKey {
            slice,
            x_bits: (position.x + 0.0).to_bits(),
            y_bits: (position.y + 0.0).to_bits(),
        }
    }
}

/// A hash map keyed by [`ContourKey`] with a cheap multiplicative hash (the keys are not
/// adversarial, and nothing iterates these maps, so their order never reaches the output).
pub(crate) type KeyMap<V> =
    std::collections::HashMap<ContourKey, V, std::hash::BuildHasherDefault<KeyHasher>>;

/// Multiply-rotate hasher (FxHash-style, with a strong finaliser) for [`KeyMap`].
#[derive(Default)]
pub(crate) struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        // SplitMix64's finaliser: grid coordinates often differ only in their high bits, and
        // the table indexes by the low ones.
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// One vertex of a lifted patch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchVertex {
    /// Set for vertices on a slice contour (welded across patches); `None` for Steiner points.
    pub key: Option<ContourKey>,
    /// Position in space.
    pub position: DVec3,
    /// Class for colouring and locking.
    pub class: VertexClass,
}

/// Quality figures of one lifted layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchQuality {
    /// Roof triangles (lifted region triangles).
    pub roof_triangles: usize,
    /// Vertical triangles joining junction copies.
    pub junction_triangles: usize,
    /// Wall triangles.
    pub wall_triangles: usize,
    /// Edges between two roof triangles of the same region (what Theorem 3 bounds).
    pub roof_internal_edges: usize,
    /// Smallest dihedral angle over those edges, radians (π when there are none).
    pub roof_internal_min_dihedral: f64,
    /// Sum of those dihedral angles (for means over several layers).
    pub roof_internal_dihedral_sum: f64,
    /// Volume between the roofs and the slice planes: ∫ over falling regions of the roof height
    /// above `z_lower`, plus ∫ over rising regions of the depth below `z_upper`.
    pub roof_volume: f64,
    /// Regions lifted as zippers (thin lenses, see [`LiftOptions::lens_width`]).
    pub zipped_regions: usize,
}

impl Default for PatchQuality {
    fn default() -> Self {
        PatchQuality {
            roof_triangles: 0,
            junction_triangles: 0,
            wall_triangles: 0,
            roof_internal_edges: 0,
            roof_internal_min_dihedral: PI,
            roof_internal_dihedral_sum: 0.0,
            roof_volume: 0.0,
            zipped_regions: 0,
        }
    }
}

impl PatchQuality {
    /// Mean roof-internal dihedral angle, radians (`None` when there are no such edges).
    pub fn roof_internal_mean_dihedral(&self) -> Option<f64> {
        (self.roof_internal_edges > 0)
            .then(|| self.roof_internal_dihedral_sum / self.roof_internal_edges as f64)
    }
}

/// The lifted surface of one layer (or one cap), with local indices.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LayerPatch {
    /// Vertices.
    pub vertices: Vec<PatchVertex>,
    /// Triangles (indices into `vertices`), facing out of the solid.
    pub triangles: Vec<[u32; 3]>,
    /// Quality figures.
    pub quality: PatchQuality,
}

/// The signed distance fields of the slices around a layer, for [`GreenHeight::Blend`]: the
/// layer's own two and, where they exist, the slice below the lower one and the one above the
/// upper one, each with its distance from the layer's nearer slice.
#[derive(Debug, Clone, Copy, Default)]
pub struct LayerFields<'a> {
    /// The slice below the lower slice, and the spacing between them.
    pub below: Option<(&'a SliceField, f64)>,
    /// The lower slice.
    pub lower: Option<&'a SliceField>,
    /// The upper slice.
    pub upper: Option<&'a SliceField>,
    /// The slice above the upper slice, and the spacing between them.
    pub above: Option<(&'a SliceField, f64)>,
}

impl LayerFields<'_> {
    /// The [`GreenHeight::Blend`] moments of the point at `p` of an overlay frame whose upper
    /// slice is moved by `shift` (a point at relative height h lies at `p + h·shift`), in a
    /// layer `dz` thick: by the linear blend of the layer's two slices, and by the cubic
    /// through four slices where the outer two exist. `None` when the slices say nothing.
    fn moments(&self, p: DVec2, shift: DVec2, dz: f64) -> Option<heights::Moments> {
        let (lower, upper) = (self.lower?, self.upper?);
        let at = |h: f64| p + h * shift;
        let inner = [
            (0.0, lower.signed_distance(p)),
            (1.0, upper.signed_distance(at(1.0))),
        ];
        let linear = blend_time(&inner)?;
        let cubic = match (self.below, self.above) {
            (Some((below, gap_below)), Some((above, gap_above))) => {
                let (hb, ha) = (-gap_below / dz, 1.0 + gap_above / dz);
                blend_time(&[
                    (hb, below.signed_distance(at(hb))),
                    inner[0],
                    inner[1],
                    (ha, above.signed_distance(at(ha))),
                ])
            }
            _ => None,
        };
        Some(heights::Moments { linear, cubic })
    }
}

/// Where a layer lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerSpec {
    /// Height of the lower slice.
    pub z_lower: f64,
    /// Height of the upper slice.
    pub z_upper: f64,
    /// Index of the lower slice in the object, `None` when it is an empty virtual slice (the
    /// lower side of a bottom tent).
    pub lower_slice: Option<u32>,
    /// Index of the upper slice, `None` when it is an empty virtual slice (a top tent).
    pub upper_slice: Option<u32>,
}

/// Which copy of a boundary vertex a triangle corner uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Copy {
    Bottom,
    Top,
}

/// Builds the vertices of a patch, deduplicating contour points by key.
#[derive(Default)]
struct PatchBuilder {
    patch: LayerPatch,
    by_key: KeyMap<u32>,
    /// The layer's alignment shift: upper contour points lie at their overlay position plus
    /// this, and a point at relative height h at its position plus h times this.
    upper_shift: DVec2,
    /// Upper vertices the aligned overlay holds away from their shifted position (see
    /// `LayerOverlay::moved_upper`).
    moved_upper: Vec<strata_core::MovedVertex>,
    /// Some vertex lost its last triangle (a green point removed from a fold).
    vertices_unused: bool,
}

impl PatchBuilder {
    /// Where the upper contour point at `place`, at `p` in the overlay's frame, lies.
    fn upper_world(&self, place: Option<ContourPoint>, p: DVec2) -> DVec2 {
        if let Some(ContourPoint::Vertex { ring, vertex }) = place
            && let Ok(k) = self
                .moved_upper
                .binary_search_by_key(&(ring, vertex), |m| (m.ring, m.vertex))
        {
            return self.moved_upper[k].position;
        }
        p + self.upper_shift
    }
}

impl PatchBuilder {
    fn contour_vertex(&mut self, slice: u32, z: f64, place: ContourPoint, position: DVec2) -> u32 {
        let key = ContourKey::new(slice, position);
        let class = match place {
            ContourPoint::Vertex { .. } => VertexClass::Contour,
            ContourPoint::OnSegment(_) => VertexClass::Split,
        };
        let vertices = &mut self.patch.vertices;
        *self.by_key.entry(key).or_insert_with(|| {
            vertices.push(PatchVertex {
                key: Some(key),
                position: position.extend(z),
                class,
            });
            (vertices.len() - 1) as u32
        })
    }

    fn steiner_vertex(&mut self, position: DVec3) -> u32 {
        self.patch.vertices.push(PatchVertex {
            key: None,
            position,
            class: VertexClass::Steiner,
        });
        (self.patch.vertices.len() - 1) as u32
    }
}

/// Lifts one layer: the roofs of its falling and rising regions, the vertical triangles at
/// junctions, and its walls.
///
/// `falling[i]` and `rising[i]` are the STCC triangulations of `overlay.falling[i]` and
/// `overlay.rising[i]`.
pub fn lift_layer(
    spec: &LayerSpec,
    overlay: &LayerOverlay,
    falling: &[RegionTriangulation],
    rising: &[RegionTriangulation],
    fields: &LayerFields<'_>,
    options: &LiftOptions,
) -> Result<LayerPatch, LiftError> {
    let mut builder = PatchBuilder {
        upper_shift: overlay.shift,
        moved_upper: overlay.moved_upper.clone(),
        ..PatchBuilder::default()
    };
    let dz = spec.z_upper - spec.z_lower;
    for (rising_flag, list, polygons) in [
        (false, falling, &overlay.falling),
        (true, rising, &overlay.rising),
    ] {
        for (index, region) in list.iter().enumerate() {
            let id = RegionId {
                rising: rising_flag,
                index,
            };
            let lens = (options.lens_width > 0.0)
                .then(|| polygons.get(index))
                .flatten()
                .and_then(|p| {
                    let max_rung = options.lens_width * dz;
                    let greedy = zip::zip_lens(p, dz, max_rung)?;
                    Some((
                        p,
                        zip::best_zipper(p, (dz, overlay.shift), max_rung, &greedy),
                    ))
                });
            match lens {
                Some((polygon, zipper)) => lift_lens(&mut builder, spec, polygon, &zipper, id)?,
                None => lift_region(&mut builder, spec, region, id, fields, options)?,
            }
        }
    }
    walls::lift_walls(&mut builder, spec, overlay, options.wall_row_height)?;
    if builder.vertices_unused {
        drop_unused_vertices(&mut builder.patch);
    }
    Ok(builder.patch)
}

/// Drops the patch's vertices that no triangle uses (green points removed from folds, see
/// the `remove` module), keeping the others in order.
fn drop_unused_vertices(patch: &mut LayerPatch) {
    let mut used = vec![false; patch.vertices.len()];
    for &v in patch.triangles.iter().flatten() {
        used[v as usize] = true;
    }
    let mut index = vec![u32::MAX; patch.vertices.len()];
    let mut kept = 0u32;
    for (v, &u) in used.iter().enumerate() {
        if u {
            index[v] = kept;
            kept += 1;
        }
    }
    let mut v = 0;
    patch.vertices.retain(|_| {
        v += 1;
        used[v - 1]
    });
    for tri in &mut patch.triangles {
        *tri = tri.map(|v| index[v as usize]);
    }
}

/// Lifts a flat cap: the plain triangulations of one slice's region, at the slice's height,
/// facing down (`facing_up == false`, the bottom of the solid) or up (the top).
///
/// Every vertex must have a place on the slice's contour (either `lower` or `upper` set), but
/// green ones: Steiner points of a refined cap, lifted into the slice's plane.
pub fn lift_flat_cap(
    slice: u32,
    z: f64,
    regions: &[RegionTriangulation],
    facing_up: bool,
) -> Result<LayerPatch, LiftError> {
    let mut builder = PatchBuilder::default();
    for (index, region) in regions.iter().enumerate() {
        let id = RegionId {
            rising: facing_up,
            index,
        };
        let mut local = Vec::with_capacity(region.vertices.len());
        for (i, v) in region.vertices.iter().enumerate() {
            if v.colour == VertexColour::Green {
                // A Steiner point of a refined cap: inside the region, in the slice's plane.
                local.push(builder.steiner_vertex(v.position.extend(z)));
                continue;
            }
            let place = v.lower.or(v.upper).ok_or(LiftError::MissingContourPlace {
                region: id,
                vertex: i,
                colour: v.colour,
            })?;
            local.push(builder.contour_vertex(slice, z, place, v.position));
        }
        for t in &region.triangles {
            let [a, b, c] = t.vertices.map(|v| local[v as usize]);
            builder
                .patch
                .triangles
                .push(if facing_up { [a, b, c] } else { [a, c, b] });
        }
    }
    Ok(builder.patch)
}

fn lift_region(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    region: &RegionTriangulation,
    id: RegionId,
    fields: &LayerFields<'_>,
    options: &LiftOptions,
) -> Result<(), LiftError> {
    let dz = spec.z_upper - spec.z_lower;
    let shift = builder.upper_shift;
    let green_h = heights::green_heights(region, options.green_height, &|p| {
        fields.moments(p, shift, dz)
    });
    // Each region vertex gets up to two mesh vertices: bottom (or the only one) and top.
    let mut bottom = vec![u32::MAX; region.vertices.len()];
    let mut top = vec![u32::MAX; region.vertices.len()];
    for (i, v) in region.vertices.iter().enumerate() {
        match v.colour {
            VertexColour::Green => {
                let z = spec.z_lower + green_h[i] * dz;
                let at = v.position + green_h[i] * builder.upper_shift;
                bottom[i] = builder.steiner_vertex(at.extend(z));
            }
            VertexColour::Blue => bottom[i] = lower_copy(builder, spec, v, i, id)?,
            VertexColour::Red => top[i] = upper_copy(builder, spec, v, i, id)?,
            VertexColour::Junction => {
                bottom[i] = lower_copy(builder, spec, v, i, id)?;
                top[i] = upper_copy(builder, spec, v, i, id)?;
            }
        }
    }
    let position = |builder: &PatchBuilder, v: u32, copy: Copy| {
        let v = v as usize;
        let index = match (region.vertices[v].colour, copy) {
            (VertexColour::Red, _) | (VertexColour::Junction, Copy::Top) => top[v],
            _ => bottom[v],
        };
        builder.patch.vertices[index as usize].position
    };
    let copies = fan::junction_copies(region, id, &mut |wedge| {
        best_switch(wedge, &|v, copy| position(builder, v, copy))
    })?;
    let first_triangle = builder.patch.triangles.len();
    let mut lifted: Vec<[u32; 3]> = Vec::with_capacity(region.triangles.len());
    for (t, tri) in region.triangles.iter().enumerate() {
        let mut out = [0u32; 3];
        for (corner, &v) in tri.vertices.iter().enumerate() {
            let v = v as usize;
            out[corner] = match region.vertices[v].colour {
                VertexColour::Green | VertexColour::Blue => bottom[v],
                VertexColour::Red => top[v],
                VertexColour::Junction => match copies.corner(t, corner) {
                    Copy::Bottom => bottom[v],
                    Copy::Top => top[v],
                },
            };
        }
        lifted.push(out);
    }
    for &[a, b, c] in &lifted {
        builder
            .patch
            .triangles
            .push(if id.rising { [a, c, b] } else { [a, b, c] });
    }
    builder.patch.quality.roof_triangles += lifted.len();
    // Vertical triangles where a junction's wedge switches from one copy to the other. The
    // switch edge runs v → X in the 2D triangle after the switch (CCW), so the vertical triangle
    // (v_before, X, v_after) traverses both new edges opposite to the roof triangles.
    for switch in &copies.switches {
        let v = switch.vertex as usize;
        let x = region.vertices[switch.green as usize].colour;
        if x != VertexColour::Green {
            return Err(LiftError::JunctionSwitchNotGreen {
                region: id,
                vertex: v,
            });
        }
        let copy = |c: Copy| if c == Copy::Bottom { bottom[v] } else { top[v] };
        let (before, after) = (copy(switch.before), copy(switch.after));
        let xg = bottom[switch.green as usize];
        builder.patch.triangles.push(if id.rising {
            [xg, before, after]
        } else {
            [before, xg, after]
        });
        builder.patch.quality.junction_triangles += 1;
    }
    let mut corners: Vec<[u32; 3]> = region.triangles.iter().map(|t| t.vertices).collect();
    let mut sharing = triangles_sharing_lifted_edges(region.vertices.len(), &corners, &lifted);
    // Theorem 3's bound assumes every green point half-way up: `Mid` keeps them there. Most
    // roofs have neither a fold nor a needle: one look with cosines spares them the steps' own
    // scans, each of which would find nothing to do; the relaxation's search is only paid for
    // where a roof edge may fold.
    let at = |t: u32| {
        flip::corners_in_space(
            builder,
            builder.patch.triangles[first_triangle + t as usize],
        )
    };
    let folds = sharing
        .iter()
        .any(|&(t1, t2)| flip::may_fold(&at(t1), &at(t2)));
    if options.green_height != GreenHeight::Mid
        && (folds || may_fold_or_have_needles(builder, first_triangle))
    {
        let greens: Vec<u32> = (0..region.vertices.len())
            .filter(|&i| region.vertices[i].colour == VertexColour::Green)
            .map(|i| bottom[i])
            .collect();
        if folds {
            relax::relax_folds(builder, first_triangle, spec, &greens);
        }
        let roof = flip::Roof {
            region,
            corners: &mut corners,
            lifted: &mut lifted,
            sharing: &sharing,
            first: first_triangle,
            rising: id.rising,
        };
        if flip::flip_folds(builder, roof) {
            relax::relax_folds(builder, first_triangle, spec, &greens);
            sharing = triangles_sharing_lifted_edges(region.vertices.len(), &corners, &lifted);
        }
        let at = (first_triangle, id.rising);
        remove_greens_at_folds(
            builder,
            region,
            (&mut corners, &mut lifted, &mut sharing),
            at,
        );
        if options.green_height == GreenHeight::Blend
            && heights_by_distance_where_they_fold_less(
                builder,
                (first_triangle, spec),
                region,
                &bottom,
            )
        {
            remove_greens_at_folds(
                builder,
                region,
                (&mut corners, &mut lifted, &mut sharing),
                at,
            );
        }
    }
    measure_roof(
        builder,
        (region, &corners, &lifted, &sharing),
        first_triangle,
        spec,
        id,
    );
    Ok(())
}

/// Whether the patch's triangles from `first` on (a region's roof and junction triangles) may
/// hold what the flips, the removal of green points and the distance heights act on: a needle
/// or two triangles sharing an edge at a fold ([`flip::may_be_needle`], [`flip::may_fold`]:
/// cosine tests with a margin, so that nothing the steps' own angle tests find is missed).
/// Where this says no, every one of those steps would leave the roof as it is.
fn may_fold_or_have_needles(builder: &PatchBuilder, first: usize) -> bool {
    let triangles = &builder.patch.triangles[first..];
    let at = |t: u32| flip::corners_in_space(builder, triangles[t as usize]);
    (0..triangles.len() as u32).any(|t| flip::may_be_needle(&at(t)))
        || relax::sorted_edges(triangles)
            .windows(2)
            .filter(|w| w[0].0 == w[1].0)
            .any(|w| flip::may_fold(&at(w[0].1), &at(w[1].1)))
}

/// A region's roof being reshaped: its triangles by region vertex and by patch vertex, and the
/// pairs of them that share a lifted edge.
type RoofTables<'a> = (
    &'a mut Vec<[u32; 3]>,
    &'a mut Vec<[u32; 3]>,
    &'a mut Vec<SharedEdge>,
);

/// Removes green points from the folds of a region's roof (its triangles by region vertex and
/// by patch vertex, and the pairs sharing a lifted edge; the patch's from `first` on, reversed
/// when `rising`), see the `remove` module, and brings the pairs up to date.
fn remove_greens_at_folds(
    builder: &mut PatchBuilder,
    region: &RegionTriangulation,
    (corners, lifted, sharing): RoofTables<'_>,
    (first, rising): (usize, bool),
) {
    let roof = flip::Roof {
        region,
        corners,
        lifted,
        sharing,
        first,
        rising,
    };
    if remove::remove_fold_greens(builder, roof) > 0 {
        builder.vertices_unused = true;
        *sharing = triangles_sharing_lifted_edges(region.vertices.len(), corners, lifted);
    }
}

/// Where a region's roof still folds (a dihedral angle below 30° between its roof and junction
/// triangles, the patch's from `first` on) after its green points were moved and its edges
/// flipped, lifts its green points (patch vertices `bottom[i]` of the green region vertices)
/// to the [`GreenHeight::Distance`] heights `distance` instead, and moves them out of folds
/// again, when that leaves a larger smallest dihedral angle. Point-by-point heights fold thin
/// regions whose two sides are far apart in height (a sliver lens a hundredth of a spacing
/// wide between a contour edge and a chain of the other contour), where a height growing with
/// the distance from one side is the ribbon between them.
fn heights_by_distance_where_they_fold_less(
    builder: &mut PatchBuilder,
    (first, spec): (usize, &LayerSpec),
    region: &RegionTriangulation,
    bottom: &[u32],
) -> bool {
    let fold = relax::FOLD_DEGREES.to_radians();
    let Some(before) = relax::smallest_fold(builder, first).filter(|&b| b < fold) else {
        return false;
    };
    let distance = heights::green_heights(region, GreenHeight::Distance, &|_| None);
    let greens: Vec<usize> = (0..region.vertices.len())
        .filter(|&i| region.vertices[i].colour == VertexColour::Green)
        .collect();
    let kept: Vec<DVec3> = greens
        .iter()
        .map(|&i| builder.patch.vertices[bottom[i] as usize].position)
        .collect();
    let dz = spec.z_upper - spec.z_lower;
    for &i in &greens {
        let h = distance[i];
        let at = region.vertices[i].position + h * builder.upper_shift;
        builder.patch.vertices[bottom[i] as usize].position = at.extend(spec.z_lower + h * dz);
    }
    let patch_greens: Vec<u32> = greens.iter().map(|&i| bottom[i]).collect();
    relax::relax_folds(builder, first, spec, &patch_greens);
    if relax::smallest_fold(builder, first).is_some_and(|after| after <= before) {
        for (&i, &p) in greens.iter().zip(&kept) {
            builder.patch.vertices[bottom[i] as usize].position = p;
        }
        return false;
    }
    true
}

/// Lifts a thin lens as the zipper between its chains (see the `zip` module).
fn lift_lens(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    polygon: &ColouredPolygon,
    zipper: &zip::Zipper,
    id: RegionId,
) -> Result<(), LiftError> {
    let ring = &polygon.outer;
    for corners in zipper {
        let mut out = [0u32; 3];
        for (k, corner) in corners.iter().enumerate() {
            let v = &ring.vertices[corner.vertex];
            let region_vertex = RegionVertex {
                position: v.position,
                colour: if corner.top {
                    VertexColour::Red
                } else {
                    VertexColour::Blue
                },
                lower: v.lower,
                upper: v.upper,
            };
            out[k] = if corner.top {
                upper_copy(builder, spec, &region_vertex, corner.vertex, id)?
            } else {
                lower_copy(builder, spec, &region_vertex, corner.vertex, id)?
            };
        }
        let [a, b, c] = out;
        builder
            .patch
            .triangles
            .push(if id.rising { [a, c, b] } else { [a, b, c] });
        // The roof volume, in the aligned frame (the shear keeps volume): shadow area times
        // the mean height above the lower slice (falling) or depth below the upper (rising).
        let flat = corners.map(|c| ring.vertices[c.vertex].position);
        let area = (flat[1] - flat[0]).perp_dot(flat[2] - flat[0]) / 2.0;
        let tops = corners.iter().filter(|c| c.top).count() as f64;
        let dz = spec.z_upper - spec.z_lower;
        let mean_height = dz * tops / 3.0;
        let thickness = if id.rising {
            dz - mean_height
        } else {
            mean_height
        };
        builder.patch.quality.roof_volume += area * thickness;
    }
    builder.patch.quality.roof_triangles += zipper.len();
    builder.patch.quality.zipped_regions += 1;
    Ok(())
}

/// How much a thin vertical junction triangle counts against a fold when choosing where a
/// junction's wedge switches copies: a triangle whose smallest angle is x degrees scores like a
/// fold of `NEEDLE_WEIGHT · x` degrees.
const NEEDLE_WEIGHT: f64 = 6.0;

/// Where a junction's wedge switches from one copy to the other: the switch edge that leaves
/// the largest smallest dihedral angle between the wedge's consecutive triangles and the
/// vertical triangle (and keeps that triangle from being a needle); ties go to the middle of
/// the wedge. `position(v, copy)` is the lifted position of region vertex `v`.
fn best_switch(wedge: &fan::SwitchCandidates<'_>, position: &dyn Fn(u32, Copy) -> DVec3) -> usize {
    let n = wedge.triangles.len();
    let middle = (n - 2) / 2 + 1;
    let corners = |k: usize, copy: Copy| {
        let (_, a, b) = wedge.triangles[k];
        [
            position(wedge.vertex, copy),
            position(a, copy),
            position(b, copy),
        ]
    };
    let fold = |p: [DVec3; 3], q: [DVec3; 3]| {
        let normal = |t: [DVec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]);
        let (n1, n2) = (normal(p), normal(q));
        PI - n1.cross(n2).length().atan2(n1.dot(n2))
    };
    let min_angle = |t: [DVec3; 3]| {
        (0..3)
            .map(|i| {
                let (u, v) = (t[(i + 1) % 3] - t[i], t[(i + 2) % 3] - t[i]);
                u.cross(v).length().atan2(u.dot(v))
            })
            .fold(PI, f64::min)
    };
    let score = |s: usize| {
        let copy = |k: usize| if k < s { wedge.first } else { wedge.last };
        let mut worst = PI;
        for k in 0..n - 1 {
            if k + 1 == s {
                // The vertical triangle (v_first, X, v_last) between triangles k and k + 1.
                let x = wedge.triangles[k].2;
                let vertical = [
                    position(wedge.vertex, wedge.first),
                    position(x, wedge.first),
                    position(wedge.vertex, wedge.last),
                ];
                worst = worst
                    .min(fold(corners(k, wedge.first), vertical))
                    .min(fold(vertical, corners(k + 1, wedge.last)))
                    .min(NEEDLE_WEIGHT * min_angle(vertical));
            } else {
                worst = worst.min(fold(corners(k, copy(k)), corners(k + 1, copy(k + 1))));
            }
        }
        worst
    };
    (1..n)
        .map(|s| (score(s), s))
        .max_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then_with(|| b.1.abs_diff(middle).cmp(&a.1.abs_diff(middle)))
        })
        .map_or(middle, |(_, s)| s)
}

fn lower_copy(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    v: &RegionVertex,
    i: usize,
    id: RegionId,
) -> Result<u32, LiftError> {
    let side = (v.lower, spec.lower_slice, spec.z_lower, "lower");
    contour_copy(builder, side, v, v.position, i, id)
}

fn upper_copy(
    builder: &mut PatchBuilder,
    spec: &LayerSpec,
    v: &RegionVertex,
    i: usize,
    id: RegionId,
) -> Result<u32, LiftError> {
    let side = (v.upper, spec.upper_slice, spec.z_upper, "upper");
    let at = builder.upper_world(v.upper, v.position);
    contour_copy(builder, side, v, at, i, id)
}

/// The copy of region vertex `v` on one slice, given as (its place on that slice's contour,
/// the slice, its height, "lower" or "upper"), at `at` on that slice.
fn contour_copy(
    builder: &mut PatchBuilder,
    (place, slice, z, side): (Option<ContourPoint>, Option<u32>, f64, &'static str),
    v: &RegionVertex,
    at: DVec2,
    i: usize,
    id: RegionId,
) -> Result<u32, LiftError> {
    let place = place.ok_or(LiftError::MissingContourPlace {
        region: id,
        vertex: i,
        colour: v.colour,
    })?;
    let slice = slice.ok_or(LiftError::VertexOnEmptySlice {
        region: id,
        vertex: i,
        side,
    })?;
    Ok(builder.contour_vertex(slice, z, place, at))
}

/// Two triangles of a lifted region that share an edge (indices into its lifted triangles).
type SharedEdge = (u32, u32);

/// A region's lifted roof: the region, its triangles by region vertex and by patch vertex (in
/// the same order), and the pairs of them that share a lifted edge.
type LiftedRoof<'a> = (
    &'a RegionTriangulation,
    &'a [[u32; 3]],
    &'a [[u32; 3]],
    &'a [SharedEdge],
);

/// Roof-internal dihedral angles (edges where both roof triangles use the same two lifted
/// vertices, `sharing`) and the roof volume.
fn measure_roof(
    builder: &mut PatchBuilder,
    (region, corners, lifted, sharing): LiftedRoof<'_>,
    first_triangle: usize,
    spec: &LayerSpec,
    id: RegionId,
) {
    for &(t1, t2) in sharing {
        let angle = dihedral(
            &builder.patch,
            first_triangle + t1 as usize,
            first_triangle + t2 as usize,
        );
        let quality = &mut builder.patch.quality;
        quality.roof_internal_edges += 1;
        quality.roof_internal_dihedral_sum += angle;
        quality.roof_internal_min_dihedral = quality.roof_internal_min_dihedral.min(angle);
    }
    for (t, tri) in corners.iter().enumerate() {
        let [a, b, c] = tri.map(|v| region.vertices[v as usize].position);
        let area = (b - a).perp_dot(c - a) / 2.0;
        let mean_z = lifted[t]
            .iter()
            .map(|&v| builder.patch.vertices[v as usize].position.z)
            .sum::<f64>()
            / 3.0;
        let thickness = if id.rising {
            spec.z_upper - mean_z
        } else {
            mean_z - spec.z_lower
        };
        builder.patch.quality.roof_volume += area * thickness;
    }
}

/// The pairs of a region's triangles (`corners`, by region vertex) whose lifted copies
/// (`lifted`) share an edge, in order of the edge's smaller region vertex.
///
/// Every triangle edge is bucketed under its smaller region vertex (a counting sort over the
/// region's vertices, where sorting all edges at once was a third of the lift stage) and paired
/// within its sorted bucket (a region edge has at most two triangles). Two lifted triangles share an edge only if their region triangles do,
/// since distinct region vertices lift to distinct vertices; a shared region edge whose ends
/// were lifted to different copies (a junction's top and bottom) is not shared when lifted.
fn triangles_sharing_lifted_edges(
    vertex_count: usize,
    corners: &[[u32; 3]],
    lifted: &[[u32; 3]],
) -> Vec<(u32, u32)> {
    let edge = |t: usize, i: usize| {
        let tri = corners[t];
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        (a.min(b), a.max(b))
    };
    let mut bucket_start = vec![0u32; vertex_count + 1];
    for t in 0..corners.len() {
        for i in 0..3 {
            bucket_start[edge(t, i).0 as usize + 1] += 1;
        }
    }
    for v in 0..vertex_count {
        bucket_start[v + 1] += bucket_start[v];
    }
    // (larger vertex, triangle, corner the edge starts at), bucket after bucket.
    let mut slots = vec![(0u32, 0u32, 0u8); corners.len() * 3];
    let mut next = bucket_start.clone();
    for t in 0..corners.len() {
        for i in 0..3 {
            let (low, high) = edge(t, i);
            slots[next[low as usize] as usize] = (high, t as u32, i as u8);
            next[low as usize] += 1;
        }
    }
    let lifted_edge = |(_, t, i): (u32, u32, u8)| {
        let tri = lifted[t as usize];
        let (a, b) = (tri[i as usize], tri[(i as usize + 1) % 3]);
        (a.min(b), a.max(b))
    };
    let mut pairs = Vec::with_capacity(corners.len() * 3 / 2);
    for v in 0..vertex_count {
        let bucket = &mut slots[bucket_start[v] as usize..bucket_start[v + 1] as usize];
        // Buckets are small but a fan can make one large: sort it rather than compare all pairs.
        bucket.sort_unstable();
        for pair in bucket.windows(2) {
            if pair[0].0 == pair[1].0 && lifted_edge(pair[0]) == lifted_edge(pair[1]) {
                pairs.push((pair[0].1, pair[1].1));
            }
        }
    }
    pairs
}

fn dihedral(patch: &LayerPatch, t1: usize, t2: usize) -> f64 {
    let normal = |t: usize| {
        let [a, b, c] = patch.triangles[t].map(|v| patch.vertices[v as usize].position);
        (b - a).cross(c - a)
    };
    let (n1, n2) = (normal(t1), normal(t2));
    PI - n1.cross(n2).length().atan2(n1.dot(n2))
}

#[cfg(test)]
mod tests;
