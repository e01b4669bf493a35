//! Welding lifted patches into one mesh by contour identity.

use strata_core::TriMesh;

use crate::{KeyMap, LayerPatch};

/// Collects the patches of one object (layers, caps) into a single mesh. Contour vertices with the
/// same [`ContourKey`] become one vertex; Steiner points stay distinct. The output order depends
/// only on the order of [`MeshAssembler::add`] calls, so adding patches in layer order gives the
/// same mesh whatever produced them.
#[derive(Debug, Default)]
pub struct MeshAssembler {
    mesh: TriMesh,
    contour_index: KeyMap<u32>,
}

impl MeshAssembler {
    /// An empty assembler.
    pub fn new() -> Self {
        MeshAssembler::default()
    }

    /// Adds one patch.
    pub fn add(&mut self, patch: &LayerPatch) {
        let mut local = Vec::with_capacity(patch.vertices.len());
        for v in &patch.vertices {
            let index = match v.key {
                Some(key) => *self
                    .contour_index
                    .entry(key)
                    .or_insert_with(|| self.mesh.push_vertex(v.position, v.class)),
                None => self.mesh.push_vertex(v.position, v.class),
            };
            local.push(index);
        }
        self.mesh
            .triangles
            .extend(patch.triangles.iter().map(|t| t.map(|v| local[v as usize])));
    }

    /// The welded mesh.
    pub fn finish(self) -> TriMesh {
        self.mesh
    }
}
