//! Binary glTF 2.0 (`.glb`).
//!
//! The JSON chunk is a `gltf_json::Root`: one scene, one named node per object, one named mesh
//! per non-empty object with one indexed triangle primitive. The BIN chunk is streamed straight
//! from the meshes (positions, optional normals, optional colours, optional classes, `u32`
//! indices per object, every view a multiple of 4 bytes long), rather than assembled in memory
//! for `gltf::binary::Glb::to_writer`, so writing needs no second copy of the mesh. The container
//! is the one `Glb` writes: 12-byte header, JSON chunk padded with spaces, BIN chunk.

use std::io::{self, Write};

use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::buffer::{Stride, Target};
use json::mesh::{Mode, Primitive, Semantic};
use json::validation::Checked::Valid;
use json::validation::USize64;
use strata_core::{DVec3, NamedMesh, TriMesh};

use super::{WriteOptions, class_code, class_colour, f32x3_bytes, u32x3_bytes, write_records};

const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_VERSION: u32 = 2;
const CHUNK_JSON: &[u8; 4] = b"JSON";
const CHUNK_BIN: &[u8; 4] = b"BIN\0";
const HEADER_BYTES: u64 = 12;
const CHUNK_HEADER_BYTES: u64 = 8;
/// `_STRATA_CLASS` elements are one byte, but vertex attribute elements must start on 4-byte
/// boundaries (glTF 2.0 §3.6.2.4), so the view is strided.
const CLASS_STRIDE: usize = 4;

/// Everything decided before the first byte is written.
pub(super) struct Plan {
    /// The JSON chunk, padded with spaces to a multiple of 4.
    json: Vec<u8>,
    /// Length of the BIN chunk (a multiple of 4; 0 when no object has triangles).
    bin_bytes: u64,
    /// Per object: the origin its positions are stored relative to (`None` when the object is
    /// empty and has no glTF mesh).
    origins: Vec<Option<DVec3>>,
}

/// Builds the JSON and checks that the file fits the `u32` length fields of the container.
pub(super) fn plan(meshes: &[NamedMesh], options: &WriteOptions) -> Result<Plan, String> {
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("strata-io {}", env!("CARGO_PKG_VERSION"))),
            ..json::Asset::default()
        },
        ..json::Root::default()
    };
    let mut bin_bytes: u64 = 0;
    let mut nodes = Vec::with_capacity(meshes.len());
    let mut origins = Vec::with_capacity(meshes.len());
    let buffer = json::Index::<json::Buffer>::new(0);
    for named in meshes {
        let mesh = &named.mesh;
        if mesh.positions.is_empty() || mesh.triangles.is_empty() {
            // glTF accessors hold at least one element: an empty object is a node without mesh.
            origins.push(None);
            nodes.push(root.push(json::Node {
                name: Some(named.name.clone()),
                ..json::Node::default()
            }));
            continue;
        }
        let origin = if options.recentre {
            object_origin(mesh)
        } else {
            DVec3::ZERO
        };
        origins.push(Some(origin));
        let (min, max) = local_bounds(mesh, origin);
        if !min.iter().chain(&max).all(|x| x.is_finite()) {
            return Err(format!(
                "a coordinate of object {:?} (beyond the f32 range)",
                named.name
            ));
        }
        let vertices = mesh.positions.len() as u64;

        let mut view = |root: &mut json::Root,
                        element_bytes: u64,
                        count: u64,
                        stride: Option<usize>,
                        target: Target| {
            let byte_length = element_bytes * count;
            let index = root.push(json::buffer::View {
                buffer,
                byte_length: USize64(byte_length),
                byte_offset: Some(USize64(bin_bytes)),
                byte_stride: stride.map(Stride),
                name: None,
                target: Some(Valid(target)),
                extensions: None,
                extras: Default::default(),
            });
            bin_bytes += byte_length;
            index
        };
        let accessor = |root: &mut json::Root,
                        view: json::Index<json::buffer::View>,
                        count: u64,
                        component: ComponentType,
                        type_: Type,
                        normalized: bool,
                        bounds: Option<([f32; 3], [f32; 3])>| {
            root.push(json::Accessor {
                buffer_view: Some(view),
                byte_offset: None,
                count: USize64(count),
                component_type: Valid(GenericComponentType(component)),
                extensions: None,
                extras: Default::default(),
                type_: Valid(type_),
                min: bounds.map(|(lo, _)| json::Value::from(lo.to_vec())),
                max: bounds.map(|(_, hi)| json::Value::from(hi.to_vec())),
                name: None,
                normalized,
                sparse: None,
            })
        };

        let mut attributes = std::collections::BTreeMap::new();
        let positions = view(&mut root, 12, vertices, None, Target::ArrayBuffer);
        let positions = accessor(
            &mut root,
            positions,
            vertices,
            ComponentType::F32,
            Type::Vec3,
            false,
            Some((min, max)),
        );
        attributes.insert(Valid(Semantic::Positions), positions);
        if options.normals {
            let normals = view(&mut root, 12, vertices, None, Target::ArrayBuffer);
            let normals = accessor(
                &mut root,
                normals,
                vertices,
                ComponentType::F32,
                Type::Vec3,
                false,
                None,
            );
            attributes.insert(Valid(Semantic::Normals), normals);
        }
        if options.vertex_colours {
            let colours = view(&mut root, 4, vertices, None, Target::ArrayBuffer);
            let colours = accessor(
                &mut root,
                colours,
                vertices,
                ComponentType::U8,
                Type::Vec4,
                true,
                None,
            );
            attributes.insert(Valid(Semantic::Colors(0)), colours);
        }
        if options.vertex_classes {
            let classes = view(
                &mut root,
                CLASS_STRIDE as u64,
                vertices,
                Some(CLASS_STRIDE),
                Target::ArrayBuffer,
            );
            let classes = accessor(
                &mut root,
                classes,
                vertices,
                ComponentType::U8,
                Type::Scalar,
                false,
                None,
            );
            attributes.insert(Valid(Semantic::Extras("STRATA_CLASS".into())), classes);
        }
        let index_count = 3 * mesh.triangles.len() as u64;
        let indices = view(&mut root, 4, index_count, None, Target::ElementArrayBuffer);
        let indices = accessor(
            &mut root,
            indices,
            index_count,
            ComponentType::U32,
            Type::Scalar,
            false,
            None,
        );

        let mesh_index = root.push(json::Mesh {
            name: Some(named.name.clone()),
            primitives: vec![Primitive {
                attributes,
                indices: Some(indices),
                material: None,
                mode: Valid(Mode::Triangles),
                targets: None,
                extensions: None,
                extras: Default::default(),
            }],
            weights: None,
            extensions: None,
            extras: Default::default(),
        });
        let translation = (origin != DVec3::ZERO).then(|| origin.as_vec3().to_array());
        nodes.push(root.push(json::Node {
            name: Some(named.name.clone()),
            mesh: Some(mesh_index),
            translation,
            ..json::Node::default()
        }));
    }
    if bin_bytes > 0 {
        root.push(json::Buffer {
            byte_length: USize64(bin_bytes),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
    }
    let scene = root.push(json::Scene {
        name: None,
        nodes,
        extensions: None,
        extras: Default::default(),
    });
    root.scene = Some(scene);

    let mut json = json::serialize::to_vec(&root).map_err(|e| format!("the glTF JSON ({e})"))?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let plan = Plan {
        json,
        bin_bytes,
        origins,
    };
    if u32::try_from(plan.file_bytes()).is_err() {
        return Err(format!("a file of {} bytes", plan.file_bytes()));
    }
    Ok(plan)
}

impl Plan {
    fn file_bytes(&self) -> u64 {
        let bin_chunk = if self.bin_bytes > 0 {
            CHUNK_HEADER_BYTES + self.bin_bytes
        } else {
            0
        };
        HEADER_BYTES + CHUNK_HEADER_BYTES + self.json.len() as u64 + bin_chunk
    }
}

/// Writes the container, the JSON chunk and the BIN chunk laid out as `plan` says.
pub(super) fn write<W: Write>(
    out: &mut W,
    meshes: &[NamedMesh],
    plan: &Plan,
    options: &WriteOptions,
) -> io::Result<()> {
    // `plan` checked that these lengths fit in u32.
    let u32_len = |n: u64| u32::try_from(n).unwrap_or(u32::MAX).to_le_bytes();
    out.write_all(GLB_MAGIC)?;
    out.write_all(&GLB_VERSION.to_le_bytes())?;
    out.write_all(&u32_len(plan.file_bytes()))?;
    out.write_all(&u32_len(plan.json.len() as u64))?;
    out.write_all(CHUNK_JSON)?;
    out.write_all(&plan.json)?;
    if plan.bin_bytes == 0 {
        return Ok(());
    }
    out.write_all(&u32_len(plan.bin_bytes))?;
    out.write_all(CHUNK_BIN)?;
    for (named, origin) in meshes.iter().zip(&plan.origins) {
        let Some(origin) = *origin else { continue };
        write_object(out, &named.mesh, origin, options)?;
    }
    Ok(())
}

/// One object's views, in the order `plan` laid them out.
fn write_object<W: Write>(
    out: &mut W,
    mesh: &TriMesh,
    origin: DVec3,
    options: &WriteOptions,
) -> io::Result<()> {
    let vertices = mesh.positions.len();
    write_records(out, vertices, |v| {
        f32x3_bytes(local_position(mesh.positions[v], origin))
    })?;
    if options.normals {
        let normals = vertex_normals(mesh);
        write_records(out, vertices, |v| {
            f32x3_bytes(normals[v].as_vec3().to_array())
        })?;
    }
    if options.vertex_colours {
        write_records(out, vertices, |v| class_colour(mesh.classes[v]))?;
    }
    if options.vertex_classes {
        write_records(out, vertices, |v| {
            let mut element = [0u8; CLASS_STRIDE];
            element[0] = class_code(mesh.classes[v]);
            element
        })?;
    }
    write_records(out, mesh.triangles.len(), |t| {
        u32x3_bytes(mesh.triangles[t])
    })
}

/// The origin of an object's positions: the centre of its bounds rounded to `f32`, so that the
/// node translation (an `f32` triple in glTF) holds it exactly.
fn object_origin(mesh: &TriMesh) -> DVec3 {
    match mesh.bounds() {
        Some((lo, hi)) => ((lo + hi) * 0.5).as_vec3().as_dvec3(),
        None => DVec3::ZERO,
    }
}

/// The stored (`f32`) position of `p`: the difference to the origin is formed in `f64` and
/// rounded once.
#[inline]
fn local_position(p: DVec3, origin: DVec3) -> [f32; 3] {
    (p - origin).as_vec3().to_array()
}

/// Component-wise bounds of the stored positions (the accessor's `min`/`max` must be exactly
/// those of the `f32` values in the buffer).
fn local_bounds(mesh: &TriMesh, origin: DVec3) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &p in &mesh.positions {
        let local = local_position(p, origin);
        for axis in 0..3 {
            lo[axis] = lo[axis].min(local[axis]);
            hi[axis] = hi[axis].max(local[axis]);
        }
    }
    (lo, hi)
}

/// Unit vertex normals: the sum of the adjacent faces' area-weighted normals, normalised. A
/// vertex in no triangle (or only in degenerate ones) gets +Z, because glTF requires every
/// normal to be a unit vector.
fn vertex_normals(mesh: &TriMesh) -> Vec<DVec3> {
    let mut sums = vec![DVec3::ZERO; mesh.positions.len()];
    for (t, corners) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = mesh.corners(t);
        // Twice the area times the unit normal.
        let weighted = (b - a).cross(c - a);
        for &v in corners {
            sums[v as usize] += weighted;
        }
    }
    sums.into_iter()
        .map(|n| {
            let unit = n.normalize_or_zero();
            if unit == DVec3::ZERO { DVec3::Z } else { unit }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_normals_of_a_cube_point_outwards() {
        let cube = strata_core::checks::samples::cuboid(DVec3::ZERO, DVec3::ONE);
        let centre = DVec3::splat(0.5);
        for (p, n) in cube.positions.iter().zip(vertex_normals(&cube)) {
            assert!((n.length() - 1.0).abs() < 1e-12);
            assert!(n.dot(*p - centre) > 0.0);
        }
        // face_normal is what STL uses: same convention.
        assert!(super::super::face_normal(cube.corners(0)).z < 0.0);
    }
}
