//! Mesh readers: binary glTF (`.glb`), Wavefront OBJ, binary and ASCII PLY, binary and ASCII STL.
//!
//! [`read_meshes`] reads a file and [`parse_meshes`] a byte string; both choose the format by
//! content ([`sniff_mesh_format`]), falling back on the extension only where the content cannot
//! tell (OBJ has no magic). They read what the strata-io writers write, and the common subset of
//! what other programs write:
//!
//! - **glb**: every node of the default scene (or every root node) that has a mesh is one object,
//!   named after the node (else its mesh, else `object-N`), with the node transforms applied.
//!   Primitives in triangle, strip and fan mode are read (points and lines are skipped);
//!   `POSITION` must be `f32` `VEC3`, indices `u8`/`u16`/`u32`. Classes come from the
//!   `_STRATA_CLASS` attribute; `COLOR_0` is colour, not class, and is ignored. Buffers must be
//!   the file's BIN chunk (no external or `data:` URIs).
//! - **OBJ**: one object per `o NAME` (vertices and faces before the first `o` make an object
//!   named after the file). Faces with more than three corners are split into a fan (right for
//!   the convex polygons OBJ files hold in practice); `vt`/`vn` parts of face corners, groups,
//!   materials and smoothing are ignored. `# class WORD` comments (as the writer emits them) set
//!   the class of the vertices that follow.
//! - **PLY**: `ascii`, `binary_little_endian` and `binary_big_endian`; `vertex` needs `x y z`,
//!   may have an integer `class`; `face` needs a `vertex_indices` (or `vertex_index`) list.
//!   `comment strata object …` lines, as the writer emits them, split the file into objects;
//!   without them the file is one object named after the file.
//! - **STL**: each ASCII `solid` block is one object (named by its `solid` line, else after the
//!   file); a binary STL is one object named after the file. STL stores every triangle's corners
//!   on their own, so corners are **welded by identity of the stored `f32` coordinates**: two
//!   corners become one vertex exactly when their three coordinates are the same `f32` values
//!   (`-0` and `+0` count as the same), never by a distance. That is what makes a closed STL
//!   read back as a closed, connected mesh for rendering and the dihedral checks.
//!
//! Formats that store no vertex class (STL, OBJ and PLY without it, glb without
//! `_STRATA_CLASS`) give every vertex [`VertexClass::Contour`]: the mesh is then read as if it
//! had no Steiner points.
//!
//! Every reader checks every index, count and length against the bytes it has, so no input makes
//! it panic or allocate more than the file justifies; bad input is a [`MeshReadError`] naming the
//! file, the line or byte offset, and what is wrong. Coordinates must be finite.

mod assemble;
mod error;
mod glb;
mod obj;
mod ply;
mod stl;

use std::fmt;
use std::path::Path;

use strata_core::{NamedMesh, VertexClass};

pub use error::{MeshReadError, MeshReadErrorKind, Place};

/// The formats [`read_meshes`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeshInputFormat {
    /// Binary glTF 2.0.
    Glb,
    /// Wavefront OBJ.
    Obj,
    /// PLY (ASCII or binary).
    Ply,
    /// Binary STL.
    StlBinary,
    /// ASCII STL.
    StlAscii,
}

impl fmt::Display for MeshInputFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MeshInputFormat::Glb => "glb",
            MeshInputFormat::Obj => "OBJ",
            MeshInputFormat::Ply => "PLY",
            MeshInputFormat::StlBinary => "binary STL",
            MeshInputFormat::StlAscii => "ASCII STL",
        })
    }
}

/// Reads every object of the mesh file at `path`, in file order.
pub fn read_meshes(path: &Path) -> Result<Vec<NamedMesh>, MeshReadError> {
    let bytes = std::fs::read(path)
        .map_err(|error| MeshReadError::new(path, None, None, MeshReadErrorKind::Io(error)))?;
    parse_meshes(&bytes, path)
}

/// Parses a mesh file held in memory. `path` names it in errors, gives its extension to the
/// format guess, and its stem names objects the file leaves unnamed.
pub fn parse_meshes(bytes: &[u8], path: &Path) -> Result<Vec<NamedMesh>, MeshReadError> {
    let format = sniff_mesh_format(bytes, path)
        .ok_or_else(|| MeshReadError::new(path, None, None, MeshReadErrorKind::UnknownFormat))?;
    let fallback_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "mesh".to_owned());
    let parsed = match format {
        MeshInputFormat::Glb => glb::parse(bytes),
        MeshInputFormat::Obj => obj::parse(bytes, &fallback_name),
        MeshInputFormat::Ply => ply::parse(bytes, &fallback_name),
        MeshInputFormat::StlBinary => stl::parse_binary(bytes, &fallback_name),
        MeshInputFormat::StlAscii => stl::parse_ascii(bytes, &fallback_name),
    };
    parsed.map_err(|(place, kind)| MeshReadError::new(path, Some(format), place, kind))
}

/// The format of a mesh file, decided by its content: glb by its `glTF` magic, PLY by its
/// `ply` first line, ASCII STL by a `solid` line followed by a `facet` (or `endsolid`) line,
/// binary STL by its length matching the triangle count in its header (binary STL headers may
/// also start with `solid`, so the word alone decides nothing), and OBJ by its `.obj`
/// extension or by a first statement that only OBJ has. When the content fits no format, a
/// `.glb`, `.ply` or `.stl` extension picks the reader that can say what is wrong (for `.stl`,
/// ASCII when the file starts with `solid` and looks like text, else binary). `None` when
/// nothing fits.
pub fn sniff_mesh_format(bytes: &[u8], path: &Path) -> Option<MeshInputFormat> {
    if bytes.starts_with(glb::MAGIC) {
        return Some(MeshInputFormat::Glb);
    }
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        return Some(MeshInputFormat::Ply);
    }
    if stl::looks_like_ascii(bytes) {
        return Some(MeshInputFormat::StlAscii);
    }
    if stl::binary_length_matches(bytes) {
        return Some(MeshInputFormat::StlBinary);
    }
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match extension.as_str() {
        "obj" => return Some(MeshInputFormat::Obj),
        "glb" => return Some(MeshInputFormat::Glb),
        "ply" => return Some(MeshInputFormat::Ply),
        "stl" if stl::starts_with_solid(bytes) && stl::starts_like_text(bytes) => {
            return Some(MeshInputFormat::StlAscii);
        }
        "stl" => return Some(MeshInputFormat::StlBinary),
        _ => {}
    }
    obj::looks_like_obj(bytes).then_some(MeshInputFormat::Obj)
}

/// The class a stored number stands for (PLY `class`, glb `_STRATA_CLASS`): Contour 0, Split 1,
/// Steiner 2, Optimiser 3 — the writers' numbering.
fn class_from_code(code: i64) -> Option<VertexClass> {
    match code {
        0 => Some(VertexClass::Contour),
        1 => Some(VertexClass::Split),
        2 => Some(VertexClass::Steiner),
        3 => Some(VertexClass::Optimiser),
        _ => None,
    }
}

/// The file as text (a text format), without a leading byte-order mark.
fn utf8_text(bytes: &[u8]) -> Result<&str, ParseError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let offset = e.valid_up_to();
        let line = 1 + bytes[..offset].iter().filter(|&&b| b == b'\n').count();
        (
            Some(Place::Line(line)),
            error::syntax(format!(
                "the file is not UTF-8 text (the first invalid byte is at offset {offset})"
            )),
        )
    })?;
    // Editors on some systems start UTF-8 files with a byte-order mark; it carries no meaning.
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

/// What a format parser returns on failure: where (when known) and what.
type ParseError = (Option<Place>, MeshReadErrorKind);

#[cfg(test)]
mod tests;
