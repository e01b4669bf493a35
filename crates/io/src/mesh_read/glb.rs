//! Binary glTF 2.0: the container, the JSON (through `gltf_json`) and the accessors of the BIN
//! chunk, every offset and length checked against the bytes at hand.

use glam::{DMat4, DQuat, DVec3 as GVec3};
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;
use strata_core::{DVec3, NamedMesh, TriMesh, VertexClass};

use super::error::{MeshReadErrorKind, syntax, truncated};
use super::{ParseError, Place, class_from_code};

/// The first four bytes of every glb file.
pub(super) const MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = u32::from_le_bytes(*b"JSON");
const CHUNK_BIN: u32 = u32::from_le_bytes(*b"BIN\0");
/// The custom attribute holding the vertex class (`_STRATA_CLASS`, without its underscore as
/// `gltf_json` names it).
const CLASS_ATTRIBUTE: &str = "STRATA_CLASS";

/// Scene graphs deeper than this are refused (a cycle would otherwise never end).
const MAX_NODE_DEPTH: usize = 256;
/// A node may be reached through this many parents (instancing) before the scene is refused.
const MAX_VISITS_PER_NODE: usize = 64;

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// An error at a byte offset.
fn at_offset(offset: usize, kind: MeshReadErrorKind) -> ParseError {
    (Some(Place::Offset(offset as u64)), kind)
}

/// An error in the JSON (no byte position worth giving).
fn in_json(detail: String) -> ParseError {
    (None, syntax(detail))
}

pub(super) fn parse(bytes: &[u8]) -> Result<Vec<NamedMesh>, ParseError> {
    let (json_chunk, bin) = chunks(bytes)?;
    let root = json::Root::from_slice(json_chunk)
        .map_err(|e| in_json(format!("the glTF JSON is invalid: {e}")))?;
    let reader = Reader { root: &root, bin };
    let mut meshes = Vec::new();
    for (node, transform) in mesh_nodes(&root)? {
        let node_value = &root.nodes[node];
        let Some(mesh_index) = node_value.mesh else {
            continue;
        };
        let mesh = root.get(mesh_index).ok_or_else(|| {
            in_json(format!(
                "node {node} uses mesh {}, which does not exist",
                mesh_index.value()
            ))
        })?;
        let name = node_value
            .name
            .clone()
            .or_else(|| mesh.name.clone())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("object-{}", meshes.len()));
        let mut out = TriMesh::default();
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let what = format!("mesh {} primitive {p}", mesh_index.value());
            reader.append_primitive(primitive, &transform, &what, &mut out)?;
        }
        meshes.push(NamedMesh { name, mesh: out });
    }
    Ok(meshes)
}

/// The JSON chunk and the BIN chunk (empty when there is none).
fn chunks(bytes: &[u8]) -> Result<(&[u8], &[u8]), ParseError> {
    let header =
        |at| read_u32(bytes, at).ok_or_else(|| at_offset(bytes.len(), truncated("the glb header")));
    let version = header(4)?;
    if version != 2 {
        return Err(at_offset(
            4,
            MeshReadErrorKind::Unsupported {
                what: format!("glTF version {version} (only version 2 is read)"),
            },
        ));
    }
    let length = header(8)? as usize;
    if length > bytes.len() {
        return Err(at_offset(
            bytes.len(),
            truncated(format!("the {length} bytes the glb header announces")),
        ));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let mut json_chunk = None;
    let mut bin: &[u8] = &[];
    while at < bytes.len() {
        let (Some(chunk_length), Some(kind)) = (read_u32(bytes, at), read_u32(bytes, at + 4))
        else {
            return Err(at_offset(at, truncated("a glb chunk header")));
        };
        let start = at + 8;
        let Some(end) = start
            .checked_add(chunk_length as usize)
            .filter(|&end| end <= bytes.len())
        else {
            return Err(at_offset(at, truncated("a glb chunk")));
        };
        match kind {
            CHUNK_JSON if json_chunk.is_none() && at == 12 => json_chunk = Some(&bytes[start..end]),
            CHUNK_BIN if json_chunk.is_some() && at > 12 && bin.is_empty() => {
                bin = &bytes[start..end];
            }
            CHUNK_JSON | CHUNK_BIN => {
                return Err(at_offset(
                    at,
                    syntax("glb chunks must be one JSON chunk, then at most one BIN chunk"),
                ));
            }
            // Chunks of unknown types are to be ignored (glTF 2.0 §4.4.3.1).
            _ => {}
        }
        at = end;
    }
    let json_chunk =
        json_chunk.ok_or_else(|| at_offset(12, syntax("the glb file has no JSON chunk")))?;
    Ok((json_chunk, bin))
}

/// The nodes that carry a mesh, in scene order, with their world transforms. The scene is the
/// default one, else the first; a file without scenes uses every node no other node has as a
/// child.
fn mesh_nodes(root: &json::Root) -> Result<Vec<(usize, DMat4)>, ParseError> {
    let scene_roots: Vec<usize> = match root
        .scene
        .map(|s| s.value())
        .or((!root.scenes.is_empty()).then_some(0))
    {
        Some(scene) => root
            .scenes
            .get(scene)
            .ok_or_else(|| in_json(format!("the default scene {scene} does not exist")))?
            .nodes
            .iter()
            .map(|n| n.value())
            .collect(),
        None => {
            let mut is_child = vec![false; root.nodes.len()];
            for node in &root.nodes {
                for child in node.children.iter().flatten() {
                    if let Some(flag) = is_child.get_mut(child.value()) {
                        *flag = true;
                    }
                }
            }
            (0..root.nodes.len()).filter(|&n| !is_child[n]).collect()
        }
    };
    let mut out = Vec::new();
    // Shared children make a DAG that can be exponentially larger than the node list; a scene
    // that reaches its nodes this many times over is refused.
    let visit_limit = MAX_VISITS_PER_NODE * root.nodes.len().max(1);
    let mut visits = 0usize;
    // Depth-first, children in order; (node, parent transform, depth).
    let mut stack: Vec<(usize, DMat4, usize)> = scene_roots
        .into_iter()
        .rev()
        .map(|n| (n, DMat4::IDENTITY, 0))
        .collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > MAX_NODE_DEPTH {
            return Err(in_json(format!(
                "the node hierarchy is deeper than {MAX_NODE_DEPTH} (or has a cycle)"
            )));
        }
        let value = root
            .nodes
            .get(node)
            .ok_or_else(|| in_json(format!("node {node} does not exist")))?;
        let transform = parent * local_transform(value);
        if value.mesh.is_some() {
            out.push((node, transform));
        }
        for child in value.children.iter().flatten().rev() {
            stack.push((child.value(), transform, depth + 1));
        }
        visits += 1;
        if visits > visit_limit {
            return Err(in_json(
                "the node hierarchy has a cycle, or reaches its nodes too many times over"
                    .to_owned(),
            ));
        }
    }
    Ok(out)
}

fn local_transform(node: &json::scene::Node) -> DMat4 {
    if let Some(matrix) = node.matrix {
        return DMat4::from_cols_array(&matrix.map(f64::from));
    }
    let translation = node
        .translation
        .map_or(GVec3::ZERO, |t| GVec3::from_array(t.map(f64::from)));
    let scale = node
        .scale
        .map_or(GVec3::ONE, |s| GVec3::from_array(s.map(f64::from)));
    let rotation = node.rotation.map_or(DQuat::IDENTITY, |r| {
        DQuat::from_array(r.0.map(f64::from)).normalize()
    });
    DMat4::from_scale_rotation_translation(scale, rotation, translation)
}

/// Reads accessors out of the BIN chunk.
struct Reader<'a> {
    root: &'a json::Root,
    bin: &'a [u8],
}

/// Where an accessor's elements lie in the BIN chunk.
struct Layout {
    start: usize,
    stride: usize,
    count: usize,
    component: ComponentType,
}

impl Reader<'_> {
    fn append_primitive(
        &self,
        primitive: &json::mesh::Primitive,
        transform: &DMat4,
        what: &str,
        out: &mut TriMesh,
    ) -> Result<(), ParseError> {
        let mode = match primitive.mode {
            Checked::Valid(mode) => mode,
            Checked::Invalid => return Err(in_json(format!("{what} has an invalid mode"))),
        };
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            // Points and lines are not part of a surface.
            return Ok(());
        }
        let attribute = |wanted: &Semantic| {
            primitive
                .attributes
                .iter()
                .find(|(semantic, _)| matches!(semantic, Checked::Valid(s) if s == wanted))
                .map(|(_, &accessor)| accessor)
        };
        let positions = attribute(&Semantic::Positions)
            .ok_or_else(|| in_json(format!("{what} has no POSITION attribute")))?;
        let layout = self.layout(positions, Type::Vec3, &[ComponentType::F32], what)?;
        let first = out.positions.len();
        if u32::try_from(first + layout.count).is_err() {
            return Err((
                None,
                MeshReadErrorKind::TooLarge {
                    what: format!("{} vertices", first + layout.count),
                },
            ));
        }
        for i in 0..layout.count {
            let at = layout.start + i * layout.stride;
            let mut xyz = [0.0; 3];
            for (axis, value) in xyz.iter_mut().enumerate() {
                // `layout` checked that every element lies inside the chunk.
                let x = read_u32(self.bin, at + 4 * axis).map_or(0.0, f32::from_bits);
                *value = f64::from(x);
            }
            let p = transform.transform_point3(GVec3::from_array(xyz));
            if !p.is_finite() {
                let value = [p.x, p.y, p.z].into_iter().find(|x| !x.is_finite());
                return Err((
                    None,
                    MeshReadErrorKind::NonFinite {
                        value: value.unwrap_or(f64::NAN),
                    },
                ));
            }
            out.positions.push(DVec3::new(p.x, p.y, p.z));
        }
        match attribute(&Semantic::Extras(CLASS_ATTRIBUTE.to_owned())) {
            Some(classes) => {
                let layout = self.layout(classes, Type::Scalar, &[ComponentType::U8], what)?;
                if layout.count != out.positions.len() - first {
                    return Err(in_json(format!(
                        "{what} has {} classes for {} positions",
                        layout.count,
                        out.positions.len() - first
                    )));
                }
                for i in 0..layout.count {
                    let code = self.bin.get(layout.start + i * layout.stride).copied();
                    let code = i64::from(code.unwrap_or(0));
                    let class = class_from_code(code).ok_or((
                        Some(Place::Offset((layout.start + i * layout.stride) as u64)),
                        MeshReadErrorKind::BadClass { code },
                    ))?;
                    out.classes.push(class);
                }
            }
            None => out
                .classes
                .resize(out.positions.len(), VertexClass::Contour),
        }

        let vertices = out.positions.len() - first;
        let indices: Vec<u32> = match primitive.indices {
            Some(indices) => {
                let integer = [ComponentType::U8, ComponentType::U16, ComponentType::U32];
                let layout = self.layout(indices, Type::Scalar, &integer, what)?;
                let mut out = Vec::with_capacity(layout.count);
                for i in 0..layout.count {
                    let at = layout.start + i * layout.stride;
                    let index = match layout.component {
                        ComponentType::U8 => self.bin.get(at).map(|&b| u32::from(b)),
                        ComponentType::U16 => self
                            .bin
                            .get(at..at + 2)
                            .map(|b| u32::from(u16::from_le_bytes([b[0], b[1]]))),
                        _ => read_u32(self.bin, at),
                    }
                    .unwrap_or(0);
                    if index as usize >= vertices {
                        return Err((
                            Some(Place::Offset(at as u64)),
                            MeshReadErrorKind::BadIndex {
                                index: i64::from(index),
                                vertices,
                            },
                        ));
                    }
                    out.push(index);
                }
                out
            }
            // Checked above: the count fits in u32.
            None => (0..vertices as u32).collect(),
        };
        let offset = first as u32;
        let shifted = |t: [u32; 3]| t.map(|v| v + offset);
        match mode {
            Mode::TriangleStrip => {
                for (i, w) in indices.windows(3).enumerate() {
                    // Every other triangle of a strip is wound the other way.
                    let t = if i % 2 == 0 {
                        [w[0], w[1], w[2]]
                    } else {
                        [w[1], w[0], w[2]]
                    };
                    out.triangles.push(shifted(t));
                }
            }
            Mode::TriangleFan => {
                if let Some((&hub, rest)) = indices.split_first() {
                    for w in rest.windows(2) {
                        out.triangles.push(shifted([hub, w[0], w[1]]));
                    }
                }
            }
            _ => {
                if !indices.len().is_multiple_of(3) {
                    return Err(in_json(format!(
                        "{what} has {} indices, not a multiple of 3",
                        indices.len()
                    )));
                }
                for t in indices.chunks_exact(3) {
                    out.triangles.push(shifted([t[0], t[1], t[2]]));
                }
            }
        }
        Ok(())
    }

    /// Checks that `accessor` has the type and one of the component types wanted, lies in the
    /// BIN chunk, and returns where its elements are.
    fn layout(
        &self,
        accessor: json::Index<json::Accessor>,
        type_: Type,
        components: &[ComponentType],
        what: &str,
    ) -> Result<Layout, ParseError> {
        let name = format!("accessor {} of {what}", accessor.value());
        let accessor = self
            .root
            .get(accessor)
            .ok_or_else(|| in_json(format!("{name} does not exist")))?;
        let component = match accessor.component_type {
            Checked::Valid(c) if components.contains(&c.0) && !accessor.normalized => c.0,
            _ => {
                return Err((
                    None,
                    MeshReadErrorKind::Unsupported {
                        what: format!(
                            "{name}'s component type (expected {})",
                            components
                                .iter()
                                .map(|c| format!("{c:?}"))
                                .collect::<Vec<_>>()
                                .join(" or ")
                        ),
                    },
                ));
            }
        };
        if accessor.type_ != Checked::Valid(type_) {
            return Err(in_json(format!("{name} is not of type {type_:?}")));
        }
        if accessor.sparse.is_some() {
            return Err((
                None,
                MeshReadErrorKind::Unsupported {
                    what: format!("{name}: sparse accessors"),
                },
            ));
        }
        let view_index = accessor.buffer_view.ok_or_else(|| {
            (
                None,
                MeshReadErrorKind::Unsupported {
                    what: format!("{name}: an accessor without a buffer view"),
                },
            )
        })?;
        let view = self
            .root
            .get(view_index)
            .ok_or_else(|| in_json(format!("{name} uses a buffer view that does not exist")))?;
        let buffer = self
            .root
            .get(view.buffer)
            .ok_or_else(|| in_json(format!("{name} uses a buffer that does not exist")))?;
        if view.buffer.value() != 0 || buffer.uri.is_some() {
            return Err((
                None,
                MeshReadErrorKind::Unsupported {
                    what: format!("{name}: data outside the glb's BIN chunk"),
                },
            ));
        }
        let component_bytes = match component {
            ComponentType::I8 | ComponentType::U8 => 1,
            ComponentType::I16 | ComponentType::U16 => 2,
            ComponentType::U32 | ComponentType::F32 => 4,
        };
        let element_bytes = component_bytes * type_.multiplicity() as u64;
        let stride = view.byte_stride.map_or(element_bytes, |s| s.0 as u64);
        let count = accessor.count.0;
        let view_start = view.byte_offset.map_or(0, |o| o.0);
        let view_length = view.byte_length.0;
        let start = view_start.checked_add(accessor.byte_offset.map_or(0, |o| o.0));
        // The last element ends at start + (count - 1) * stride + element_bytes.
        let end = start.and_then(|start| {
            if count == 0 {
                return Some(start);
            }
            (count - 1)
                .checked_mul(stride)?
                .checked_add(element_bytes)?
                .checked_add(start)
        });
        let fits = stride >= element_bytes
            && matches!((start, end), (Some(_), Some(end))
                if end <= view_start.saturating_add(view_length) && end <= self.bin.len() as u64);
        if !fits {
            return Err(in_json(format!(
                "{name} reaches past the end of its buffer view or of the BIN chunk"
            )));
        }
        // `end` fits in the chunk, so every number here fits in usize.
        Ok(Layout {
            start: start.unwrap_or(0) as usize,
            stride: stride as usize,
            count: count as usize,
            component,
        })
    }
}
