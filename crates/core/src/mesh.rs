//! The triangle mesh every stage after lift works on.

use glam::DVec3;

/// What a mesh vertex is, for colouring, locking and reporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VertexClass {
    /// A vertex of a normalised input contour, at its slice's z.
    Contour,
    /// A point inserted on an input contour edge (a junction copy or a split point), at its
    /// slice's z. Together with [`VertexClass::Contour`] these make up the input contours.
    Split,
    /// A green Steiner point between two slices (or in a tent cap).
    Steiner,
    /// A point added by the dihedral optimiser.
    Optimiser,
}

impl VertexClass {
    /// True for vertices that lie on an input contour (locked by the optimiser by default).
    pub fn is_on_contour(self) -> bool {
        matches!(self, VertexClass::Contour | VertexClass::Split)
    }
}

/// An indexed triangle mesh with `f64` positions and one class per vertex.
///
/// Triangles are counter-clockwise seen from outside (so their normals point out of the solid).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// One class per vertex (same length as `positions`).
    pub classes: Vec<VertexClass>,
}

impl TriMesh {
    /// Adds a vertex and returns its index.
    ///
    /// # Panics
    /// When the mesh already holds `u32::MAX` vertices.
    pub fn push_vertex(&mut self, position: DVec3, class: VertexClass) -> u32 {
        let index = u32::try_from(self.positions.len()).expect("a TriMesh holds < 2^32 vertices");
        self.positions.push(position);
        self.classes.push(class);
        index
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `t`.
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Appends `other`, shifting its indices.
    pub fn append(&mut self, other: &TriMesh) {
        let offset = u32::try_from(self.positions.len()).expect("a TriMesh holds < 2^32 vertices");
        self.positions.extend_from_slice(&other.positions);
        self.classes.extend_from_slice(&other.classes);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
        );
    }

    /// Axis-aligned bounds (min, max), or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }
}

/// A mesh with the name of the object it represents.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NamedMesh {
    /// Object name.
    pub name: String,
    /// The mesh.
    pub mesh: TriMesh,
}
