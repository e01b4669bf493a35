//! STL, binary and ASCII.
//!
//! STL is a triangle soup with `f32` coordinates and no object structure, so every object's
//! triangles go into one solid. Binary: an 80-byte header `strata-io: NAME, NAME, …` (cut at 80
//! bytes, never starting with `solid`, which would make readers take it for ASCII), the `u32`
//! triangle count, then per facet the unit normal, the three corners (`f32`, little-endian) and
//! a zero attribute word. ASCII: one `solid NAMES … endsolid NAMES` block, numbers in Rust's
//! shortest round-trip `f32` exponent form, so they parse back to the written `f32` exactly.
//! Normals are computed in `f64` from the corners (zero for a degenerate triangle).

use std::io::{self, Write};

use strata_core::{DVec3, NamedMesh};

use super::{face_normal, line_safe_name};

const HEADER_BYTES: usize = 80;

pub(super) fn write_binary<W: Write>(out: &mut W, meshes: &[NamedMesh]) -> io::Result<()> {
    let mut header = [0u8; HEADER_BYTES];
    let text = format!("strata-io: {}", solid_name(meshes));
    let text = text.as_bytes();
    let kept = text.len().min(HEADER_BYTES);
    header[..kept].copy_from_slice(&text[..kept]);
    out.write_all(&header)?;
    let triangles: usize = meshes.iter().map(|m| m.mesh.triangle_count()).sum();
    // write_meshes checked that the count fits in u32.
    let count = u32::try_from(triangles).unwrap_or(u32::MAX);
    out.write_all(&count.to_le_bytes())?;
    for named in meshes {
        let mesh = &named.mesh;
        for t in 0..mesh.triangle_count() {
            let corners = mesh.corners(t);
            let mut facet = [0u8; 50];
            let vectors = std::iter::once(face_normal(corners)).chain(corners);
            for (slot, v) in facet.chunks_exact_mut(12).zip(vectors) {
                for (bytes, value) in slot.chunks_exact_mut(4).zip(v.as_vec3().to_array()) {
                    bytes.copy_from_slice(&value.to_le_bytes());
                }
            }
            // The last two bytes are the attribute byte count, zero.
            out.write_all(&facet)?;
        }
    }
    Ok(())
}

pub(super) fn write_ascii<W: Write>(out: &mut W, meshes: &[NamedMesh]) -> io::Result<()> {
    let name = solid_name(meshes);
    writeln!(out, "solid {name}")?;
    let mut text = Vec::with_capacity(512);
    for named in meshes {
        let mesh = &named.mesh;
        for t in 0..mesh.triangle_count() {
            let corners = mesh.corners(t);
            text.clear();
            // Writing into a Vec cannot fail.
            let _ = write_vector(&mut text, "  facet normal", face_normal(corners));
            text.extend_from_slice(b"    outer loop\n");
            for corner in corners {
                let _ = write_vector(&mut text, "      vertex", corner);
            }
            text.extend_from_slice(b"    endloop\n  endfacet\n");
            out.write_all(&text)?;
        }
    }
    writeln!(out, "endsolid {name}")?;
    Ok(())
}

fn write_vector(text: &mut Vec<u8>, keyword: &str, v: DVec3) -> io::Result<()> {
    let v = v.as_vec3();
    writeln!(text, "{keyword} {:e} {:e} {:e}", v.x, v.y, v.z)
}

/// The object names, comma-separated (STL has one solid and no object names of its own).
fn solid_name(meshes: &[NamedMesh]) -> String {
    let names: Vec<_> = meshes
        .iter()
        .enumerate()
        .map(|(i, m)| line_safe_name(i, &m.name))
        .collect();
    names.join(", ")
}
