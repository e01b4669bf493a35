//! Letting go of held upper vertices where holding them broke the surface.
//!
//! An aligned part holds an upper vertex that lies within reach of a lower vertex on it, in the
//! aligned frame ([`strata_overlay::AlignOptions::snap_fraction`]): the layer is overlaid and
//! triangulated with the vertex there, and lift gives its mesh vertex its own position, so the
//! layer's triangles around it stand up to the hold's length away from where the shear would
//! put them. Holding within half an edge takes the needles out from between nearly coinciding
//! contours, but such a move can turn a triangle over or make two meet. [`judge_holds`] finds
//! those holds exactly ([`strata_dihedral::check_moves`] on the layer, from the sheared
//! positions to the mesh's), and the object is built again with them let go
//! ([`strata_overlay::Holds`], see `object::reconstruct_object`).

use std::collections::HashMap;

use strata_core::{DVec2, DVec3, LayerOverlay, TriMesh};
use strata_lift::LayerPatch;

/// What holding did in one lifted layer.
#[derive(Debug, Default)]
pub(crate) struct LayerHolds {
    /// Upper vertices held away from where the shift puts them.
    pub(crate) held: usize,
    /// Those whose hold turned a triangle of the layer over or made two meet, as (ring, vertex)
    /// of the upper slice, sorted.
    pub(crate) broken: Vec<[u32; 2]>,
}

/// Judges the holds of one layer whose upper slice lies at `z_upper`: `parts[i]` is the overlay
/// that `patches[i]` was lifted from.
pub(crate) fn judge_holds(
    z_upper: f64,
    parts: &[&LayerOverlay],
    patches: &[LayerPatch],
) -> LayerHolds {
    let bits = |p: DVec2| [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()];
    let mut mesh = TriMesh::default();
    let mut before = Vec::new();
    let mut moved = Vec::new();
    // The upper vertices each moved mesh vertex stands for (vertices at one position are held
    // together, so one mesh vertex may stand for several).
    let mut held_by: HashMap<u32, Vec<[u32; 2]>> = HashMap::new();
    let mut held = 0;
    for (overlay, patch) in parts.iter().zip(patches) {
        let mut sheared: HashMap<[u64; 2], (DVec2, Vec<[u32; 2]>)> = HashMap::new();
        for m in &overlay.moved_upper {
            let at = m.held_at + overlay.shift;
            if at != m.position {
                held += 1;
                let entry = sheared.entry(bits(m.position)).or_insert((at, Vec::new()));
                entry.1.push([m.ring, m.vertex]);
            }
        }
        let offset = mesh.positions.len() as u32;
        for (i, vertex) in patch.vertices.iter().enumerate() {
            let v = offset + i as u32;
            mesh.push_vertex(vertex.position, vertex.class);
            let p = vertex.position;
            match sheared.get(&bits(p.truncate())) {
                Some((at, upper)) if p.z == z_upper && vertex.key.is_some() => {
                    before.push(DVec3::new(at.x, at.y, z_upper));
                    moved.push(v);
                    held_by.insert(v, upper.clone());
                }
                _ => before.push(p),
            }
        }
        mesh.triangles.extend(
            patch
                .triangles
                .iter()
                .map(|t| t.map(|corner| corner + offset)),
        );
    }
    if moved.is_empty() {
        return LayerHolds {
            held,
            broken: Vec::new(),
        };
    }
    let check = strata_dihedral::check_moves(&before, &mesh, &moved);
    let mut broken: Vec<[u32; 2]> = check
        .flipped
        .iter()
        .chain(check.new_conflicts.iter().flatten())
        .flat_map(|&t| mesh.triangles[t as usize])
        .filter_map(|v| held_by.get(&v))
        .flatten()
        .copied()
        .collect();
    broken.sort_unstable();
    broken.dedup();
    LayerHolds { held, broken }
}
