//! STL, binary and ASCII.
//!
//! STL is a triangle soup with `f32` coordinates and no object structure, so every object's
//! triangles go into one solid. Binary: an 80-byte header `strata-io: NAME, NAME, …` (cut at 80
//! bytes, never starting with `solid`, which would make readers take it for ASCII), the `u32`
//! triangle count, then per facet the unit normal, the three corners (`f32`, little-endian) and
//! a zero attribute word. ASCII: one `solid NAMES … endsolid NAMES` block, numbers in the
//! shortest form that parses back to the written `f32` exactly (zmij).
//! Normals are computed in `f64` from the corners (zero for a degenerate triangle).

use std::io::{self, Write};

use strata_core::{DVec3, NamedMesh};

use super::{
    f32x3_bytes, face_normal, line_safe_name, put, put_items, put_xyz, write_blocks, write_records,
};

const HEADER_BYTES: usize = 80;
/// A typical ASCII facet's length (seven lines, twelve numbers).
const FACET_TEXT_BYTES: usize = 250;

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
        write_records(out, mesh.triangle_count(), |t| {
            let corners = mesh.corners(t);
            let mut facet = [0u8; 50];
            let vectors = std::iter::once(face_normal(corners)).chain(corners);
            for (slot, v) in facet.chunks_exact_mut(12).zip(vectors) {
                slot.copy_from_slice(&f32x3_bytes(v.as_vec3().to_array()));
            }
            // The last two bytes are the attribute byte count, zero.
            facet
        })?;
    }
    Ok(())
}

pub(super) fn write_ascii<W: Write>(out: &mut W, meshes: &[NamedMesh]) -> io::Result<()> {
    let name = solid_name(meshes);
    writeln!(out, "solid {name}")?;
    for named in meshes {
        let mesh = &named.mesh;
        write_blocks(
            out,
            mesh.triangle_count(),
            FACET_TEXT_BYTES,
            |range, text| {
                let mut number = zmij::Buffer::new();
                put_items::<FACET_MAX>(text, range, |t, facet| {
                    let corners = mesh.corners(t);
                    let normal = face_normal(corners);
                    let mut end = put_vector(facet, 0, FACET_START, normal, &mut number);
                    end = put(facet, end, OUTER_LOOP);
                    for corner in corners {
                        end = put_vector(facet, end, VERTEX, corner, &mut number);
                    }
                    put(facet, end, FACET_END)
                });
            },
        )?;
    }
    writeln!(out, "endsolid {name}")?;
    Ok(())
}

const FACET_START: &[u8] = b"  facet normal";
const OUTER_LOOP: &[u8] = b"    outer loop\n";
const VERTEX: &[u8] = b"      vertex";
const FACET_END: &[u8] = b"    endloop\n  endfacet\n";
/// The longest facet: the four lines with a vector (keyword, three numbers of at most 24 bytes
/// each, zmij's buffer size, with their spaces, newline) and the two without.
const FACET_MAX: usize = 4 * (16 + 3 * 25 + 1) + OUTER_LOOP.len() + FACET_END.len();

/// Puts `keyword x y z` and a newline into `facet` at `at`; returns the index after them.
fn put_vector(
    facet: &mut [u8; FACET_MAX],
    at: usize,
    keyword: &[u8],
    v: DVec3,
    number: &mut zmij::Buffer,
) -> usize {
    let start = put(facet, at, keyword);
    let end = put_xyz(facet, start, v.as_vec3().to_array(), number);
    facet[end] = b'\n';
    end + 1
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
