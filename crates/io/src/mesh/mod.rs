//! Mesh writers: binary glTF (`.glb`), Wavefront OBJ, STL (binary and ASCII) and binary PLY.
//!
//! [`write_meshes`] checks every mesh, then encodes all of them into one file through
//! [`write_atomically`](crate::write_atomically), so a failure never leaves a half-written file.
//! Each format lives in its own module; `docs/FORMATS.md` describes what each file holds.

mod glb;
mod obj;
mod ply;
mod stl;

use std::borrow::Cow;
use std::fmt;
use std::io::{self, IoSlice, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use rayon::prelude::*;
use strata_core::{DVec3, NamedMesh, TriMesh, VertexClass};
use thiserror::Error;

use crate::atomic::{self, AtomicWriteError, write_atomically};

/// An output mesh format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeshFormat {
    /// Binary glTF 2.0 (`.glb`): one named node and mesh per object, `f32` positions.
    Glb,
    /// Wavefront OBJ (`.obj`): `o name` per object, full `f64` precision.
    Obj,
    /// Binary STL (`.stl`): one solid, `f32` positions, no object names.
    Stl,
    /// ASCII STL: one solid, `f32` positions written exactly. Chosen by `--format stl-ascii`
    /// only; the `.stl` extension means binary.
    StlAscii,
    /// Binary little-endian PLY (`.ply`): `f64` positions and a `uchar class` per vertex.
    Ply,
}

impl MeshFormat {
    /// Every format, in the order `--format` lists them.
    pub const ALL: [MeshFormat; 5] = [
        MeshFormat::Glb,
        MeshFormat::Obj,
        MeshFormat::Stl,
        MeshFormat::StlAscii,
        MeshFormat::Ply,
    ];

    /// The name `--format` accepts (and [`fmt::Display`] prints).
    pub fn name(self) -> &'static str {
        match self {
            MeshFormat::Glb => "glb",
            MeshFormat::Obj => "obj",
            MeshFormat::Stl => "stl",
            MeshFormat::StlAscii => "stl-ascii",
            MeshFormat::Ply => "ply",
        }
    }

    /// The usual file extension (without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Glb => "glb",
            MeshFormat::Obj => "obj",
            MeshFormat::Stl | MeshFormat::StlAscii => "stl",
            MeshFormat::Ply => "ply",
        }
    }

    /// The format a path's extension names (case-insensitive): `.glb`, `.obj`, `.stl` (binary)
    /// or `.ply`.
    pub fn from_path(path: &Path) -> Result<MeshFormat, UnknownMeshFormat> {
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match extension.as_str() {
            "glb" => Ok(MeshFormat::Glb),
            "obj" => Ok(MeshFormat::Obj),
            "stl" => Ok(MeshFormat::Stl),
            "ply" => Ok(MeshFormat::Ply),
            _ => Err(UnknownMeshFormat {
                given: format!("the extension of {}", path.display()),
            }),
        }
    }
}

impl fmt::Display for MeshFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MeshFormat {
    type Err = UnknownMeshFormat;

    /// Parses a `--format` value: `glb`, `obj`, `stl`, `stl-ascii` (or `stl_ascii`), `ply`,
    /// case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.to_ascii_lowercase().replace('_', "-");
        MeshFormat::ALL
            .into_iter()
            .find(|f| f.name() == wanted)
            .ok_or_else(|| UnknownMeshFormat {
                given: format!("{s:?}"),
            })
    }
}

/// A format name or extension that names no mesh format.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{given} names no mesh format; known formats: glb, obj, stl, stl-ascii, ply")]
pub struct UnknownMeshFormat {
    /// What was given (quoted name, or "the extension of PATH").
    pub given: String,
}

/// Choices for [`write_meshes`]. Options a format cannot express are ignored by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    /// glb: write a per-vertex `NORMAL` (area-weighted mean of the adjacent face normals).
    pub normals: bool,
    /// glb: write `COLOR_0`, a fixed colour per vertex class (see [`class_colour`]).
    pub vertex_colours: bool,
    /// Write the vertex class: glb `_STRATA_CLASS`, OBJ `# class` lines, PLY `class` property.
    pub vertex_classes: bool,
    /// glb: store positions relative to an origin near each object's centre, put in the node's
    /// translation, so that objects far from 0 (say at 1e6 mm) keep `f32` precision.
    pub recentre: bool,
    /// Sync the file to stable storage before renaming it into place.
    pub durable: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            normals: false,
            vertex_colours: true,
            vertex_classes: true,
            recentre: true,
            durable: true,
        }
    }
}

/// What [`write_meshes`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteSummary {
    /// The file written.
    pub path: PathBuf,
    /// Its format.
    pub format: MeshFormat,
    /// Number of objects.
    pub objects: usize,
    /// Total vertices over all objects.
    pub vertices: usize,
    /// Total triangles over all objects.
    pub triangles: usize,
    /// File size in bytes.
    pub bytes: u64,
}

/// What is wrong with a mesh handed to a writer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshProblem {
    /// `classes` and `positions` differ in length.
    #[error("{classes} vertex classes for {positions} positions")]
    ClassCount {
        /// Number of positions.
        positions: usize,
        /// Number of classes.
        classes: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {vertex}, but the mesh has {vertices} vertices")]
    IndexOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The bad vertex index.
        vertex: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A position is NaN or infinite.
    #[error("vertex {vertex} is at {position}, not a finite point")]
    NonFinite {
        /// Vertex index.
        vertex: usize,
        /// Its position.
        position: DVec3,
    },
}

/// A mesh file that was not written. Whatever the error, an existing file at the path is
/// untouched and no temporary file is left behind.
#[derive(Debug, Error)]
pub enum WriteError {
    /// A mesh breaks a rule every writer relies on; nothing was written.
    #[error("{}: object {name:?} (#{object}): {problem}", path.display())]
    InvalidMesh {
        /// The target path.
        path: PathBuf,
        /// Object index.
        object: usize,
        /// Object name.
        name: String,
        /// What is wrong.
        problem: MeshProblem,
    },
    /// The meshes do not fit the format's size fields; nothing was written.
    #[error("{}: {what} exceeds what {format} can hold", path.display())]
    TooLarge {
        /// The target path.
        path: PathBuf,
        /// The format.
        format: MeshFormat,
        /// What overflowed.
        what: String,
    },
    /// The file system refused (missing directory, full disk, …).
    #[error(transparent)]
    Io(#[from] AtomicWriteError),
}

/// Writes `meshes` to `path` in `format`, atomically (temporary sibling, then rename).
///
/// Every mesh is checked first (classes per vertex, indices in range, finite positions), so a
/// bad mesh is reported with its object index and name and nothing is written.
pub fn write_meshes(
    path: &Path,
    meshes: &[NamedMesh],
    format: MeshFormat,
    options: &WriteOptions,
) -> Result<WriteSummary, WriteError> {
    for (object, named) in meshes.iter().enumerate() {
        check_mesh_for_writing(&named.mesh).map_err(|problem| WriteError::InvalidMesh {
            path: path.to_owned(),
            object,
            name: named.name.clone(),
            problem,
        })?;
    }
    let too_large = |what: String| WriteError::TooLarge {
        path: path.to_owned(),
        format,
        what,
    };
    let vertices: usize = meshes.iter().map(|m| m.mesh.vertex_count()).sum();
    let triangles: usize = meshes.iter().map(|m| m.mesh.triangle_count()).sum();
    // Checked before any byte is written, so that an overflow cannot surface mid-file.
    let glb_plan = match format {
        MeshFormat::Glb => Some(glb::plan(meshes, options).map_err(too_large)?),
        MeshFormat::Stl | MeshFormat::StlAscii if u32::try_from(triangles).is_err() => {
            return Err(too_large(format!("{triangles} triangles")));
        }
        MeshFormat::Stl | MeshFormat::StlAscii => {
            if let Some(name) = meshes
                .iter()
                .find(|m| m.mesh.positions.iter().any(|p| !p.as_vec3().is_finite()))
            {
                return Err(too_large(format!(
                    "a coordinate of object {:?} (beyond the f32 range)",
                    name.name
                )));
            }
            None
        }
        MeshFormat::Ply if u32::try_from(vertices).is_err() => {
            return Err(too_large(format!("{vertices} vertices")));
        }
        _ => None,
    };

    let bytes = write_atomically(path, options.durable, |file| {
        let mut out = CountingWriter {
            inner: file,
            bytes: 0,
        };
        match (format, &glb_plan) {
            (MeshFormat::Glb, Some(plan)) => glb::write(&mut out, meshes, plan, options)?,
            (MeshFormat::Obj, _) => obj::write(&mut out, meshes, options)?,
            (MeshFormat::Stl, _) => stl::write_binary(&mut out, meshes)?,
            (MeshFormat::StlAscii, _) => stl::write_ascii(&mut out, meshes)?,
            (MeshFormat::Ply, _) => ply::write(&mut out, meshes, options)?,
            // The plan is made above whenever the format is glb.
            (MeshFormat::Glb, None) => {
                return Err(io::Error::other("internal error: no glb layout"));
            }
        }
        Ok(out.bytes)
    })?;
    Ok(WriteSummary {
        path: path.to_owned(),
        format,
        objects: meshes.len(),
        vertices,
        triangles,
        bytes,
    })
}

/// The rules every writer relies on: one class per vertex, every index in range, every
/// position finite.
fn check_mesh_for_writing(mesh: &TriMesh) -> Result<(), MeshProblem> {
    let vertices = mesh.positions.len();
    if mesh.classes.len() != vertices {
        return Err(MeshProblem::ClassCount {
            positions: vertices,
            classes: mesh.classes.len(),
        });
    }
    for (triangle, corners) in mesh.triangles.iter().enumerate() {
        if let Some(&vertex) = corners.iter().find(|&&v| v as usize >= vertices) {
            return Err(MeshProblem::IndexOutOfRange {
                triangle,
                vertex,
                vertices,
            });
        }
    }
    if let Some((vertex, &position)) = mesh
        .positions
        .iter()
        .enumerate()
        .find(|(_, p)| !p.is_finite())
    {
        return Err(MeshProblem::NonFinite { vertex, position });
    }
    Ok(())
}

/// The number a vertex class is stored as (PLY `class`, glb `_STRATA_CLASS`):
/// Contour 0, Split 1, Steiner 2, Optimiser 3.
pub fn class_code(class: VertexClass) -> u8 {
    match class {
        VertexClass::Contour => 0,
        VertexClass::Split => 1,
        VertexClass::Steiner => 2,
        VertexClass::Optimiser => 3,
    }
}

/// The class a stored number stands for (the inverse of [`class_code`]).
pub fn class_from_code(code: u8) -> Option<VertexClass> {
    match code {
        0 => Some(VertexClass::Contour),
        1 => Some(VertexClass::Split),
        2 => Some(VertexClass::Steiner),
        3 => Some(VertexClass::Optimiser),
        _ => None,
    }
}

/// The word OBJ `# class` lines use: `contour`, `split`, `steiner`, `optimiser`.
pub fn class_word(class: VertexClass) -> &'static str {
    match class {
        VertexClass::Contour => "contour",
        VertexClass::Split => "split",
        VertexClass::Steiner => "steiner",
        VertexClass::Optimiser => "optimiser",
    }
}

/// The fixed RGBA colour of a class in glb `COLOR_0`: contour vertices blue, split points
/// (junction copies and points inserted on a contour edge) red, Steiner points green (as in the
/// paper's figures), optimiser points amber. The paper's red/blue mean upper/lower slice of one
/// layer, which a contour vertex is for its two layers at once, so a fixed colour cannot say it.
pub fn class_colour(class: VertexClass) -> [u8; 4] {
    match class {
        VertexClass::Contour => [40, 90, 230, 255],
        VertexClass::Split => [220, 40, 40, 255],
        VertexClass::Steiner => [40, 180, 70, 255],
        VertexClass::Optimiser => [240, 180, 20, 255],
    }
}

/// An object name fit for a one-line text field (OBJ `o`, ASCII STL `solid`, PLY comments):
/// control characters become `_`, and an empty name becomes `object-N`.
fn line_safe_name(index: usize, name: &str) -> Cow<'_, str> {
    if name.is_empty() {
        Cow::Owned(format!("object-{index}"))
    } else if name.chars().any(char::is_control) {
        Cow::Owned(
            name.chars()
                .map(|c| if c.is_control() { '_' } else { c })
                .collect(),
        )
    } else {
        Cow::Borrowed(name)
    }
}

/// The unit normal of a triangle (`f64` cross product, then normalised), or zero for a
/// degenerate triangle.
fn face_normal([a, b, c]: [DVec3; 3]) -> DVec3 {
    (b - a).cross(c - a).normalize_or_zero()
}

/// Copies `bytes` into `line` at `at`; returns the index after them.
///
/// Up to 32 bytes (a number's digits, a keyword) are copied by two overlapping fixed-size
/// moves: a call to `memcpy` for each short string cost more than formatting the number.
#[inline(always)]
fn put(line: &mut [u8], at: usize, bytes: &[u8]) -> usize {
    let n = bytes.len();
    let to = &mut line[at..at + n];
    match n {
        16..=32 => {
            to[..16].copy_from_slice(&bytes[..16]);
            to[n - 16..n].copy_from_slice(&bytes[n - 16..n]);
        }
        8..=15 => {
            to[..8].copy_from_slice(&bytes[..8]);
            to[n - 8..n].copy_from_slice(&bytes[n - 8..n]);
        }
        4..=7 => {
            to[..4].copy_from_slice(&bytes[..4]);
            to[n - 4..n].copy_from_slice(&bytes[n - 4..n]);
        }
        1..=3 => {
            to[0] = bytes[0];
            to[n / 2] = bytes[n / 2];
            to[n - 1] = bytes[n - 1];
        }
        0 => {}
        _ => to.copy_from_slice(bytes),
    }
    at + n
}

/// Appends the text of `items` to `text` by writing each item straight into `text`'s tail:
/// `text` is first grown by `MAX` bytes per item (the longest any item can be), `encode` writes
/// item `i` into the `MAX` bytes it is given and returns how many it wrote, and the unused tail
/// is cut off at the end. (No line is assembled elsewhere and copied; the fixed size lets the
/// compiler drop the bounds checks inside a line.)
#[inline]
fn put_items<const MAX: usize>(
    text: &mut Vec<u8>,
    items: Range<usize>,
    mut encode: impl FnMut(usize, &mut [u8; MAX]) -> usize,
) {
    let mut end = text.len();
    text.resize(end + items.len() * MAX, 0);
    for i in items {
        let (slot, _) = text[end..]
            .split_first_chunk_mut::<MAX>()
            .expect("text was grown by MAX bytes for every item");
        end += encode(i, slot);
    }
    text.truncate(end);
}

/// Puts ` x y z` into `line` at `at`, each number in its shortest round-trip form (at most 24
/// bytes: zmij's buffer size, which callers size their lines by); returns the index after them.
/// The values must be finite (write_meshes checks that before any byte is written).
#[inline]
fn put_xyz<F: zmij::Float>(
    line: &mut [u8],
    at: usize,
    values: [F; 3],
    number: &mut zmij::Buffer,
) -> usize {
    let mut end = at;
    for value in values {
        line[end] = b' ';
        end = put(line, end + 1, number.format_finite(value).as_bytes());
    }
    end
}

/// Bytes of encoded items per block: small enough to stay in cache while it is encoded.
const BLOCK_BYTES: usize = 1 << 16;

/// Encodes `count` items in blocks of about [`BLOCK_BYTES`] (`item_bytes` is a typical
/// item's size) on rayon's threads and writes the blocks in order: while one batch of blocks is
/// written on this thread, the next batch is encoded. `encode` appends the bytes of a range of
/// items; the file is the one a serial loop over the items would write, whatever the thread
/// count, and memory stays at two batches.
fn write_blocks<W: Write>(
    out: &mut W,
    count: usize,
    item_bytes: usize,
    encode: impl Fn(Range<usize>, &mut Vec<u8>) + Sync,
) -> io::Result<()> {
    if count == 0 {
        return Ok(());
    }
    let block_items = (BLOCK_BYTES / item_bytes.max(1)).max(1);
    let blocks = count.div_ceil(block_items);
    // Enough blocks per batch to keep every thread busy while one batch is written, and about
    // twice the atomic writer's buffer, so that `BufWriter` passes the batch straight to the
    // file in one vectored write instead of copying it into its buffer first.
    let batch = (4 * rayon::current_num_threads()).max(2 * atomic::BUFFER_BYTES / BLOCK_BYTES);
    let encode_batch = |first: usize, buffers: &mut Vec<Vec<u8>>| {
        buffers.resize_with(batch.min(blocks - first), Vec::new);
        buffers.par_iter_mut().enumerate().for_each(|(i, buffer)| {
            let start = (first + i) * block_items;
            buffer.clear();
            encode(start..(start + block_items).min(count), buffer);
        });
    };
    let mut ready = Vec::new();
    encode_batch(0, &mut ready);
    let mut next = ready.len();
    let mut spare: Vec<Vec<u8>> = Vec::new();
    loop {
        let more = next < blocks;
        let mut written = Ok(());
        // The writer stays on this thread (it need not be Send); the encoding is spawned.
        rayon::in_place_scope(|scope| {
            if more {
                scope.spawn(|_| encode_batch(next, &mut spare));
            }
            written = write_all_vectored(out, &ready);
        });
        written?;
        if !more {
            return Ok(());
        }
        std::mem::swap(&mut ready, &mut spare);
        next += ready.len();
    }
}

/// Writes every block, in order, with as few `write_vectored` calls as the writer takes
/// (`Write::write_all_vectored` is not stable yet).
fn write_all_vectored<W: Write>(out: &mut W, blocks: &[Vec<u8>]) -> io::Result<()> {
    let mut slices: Vec<IoSlice<'_>> = blocks.iter().map(|b| IoSlice::new(b)).collect();
    let mut rest = &mut slices[..];
    // Skips leading empty blocks, so that a write of 0 bytes below means the writer is full.
    IoSlice::advance_slices(&mut rest, 0);
    while !rest.is_empty() {
        match out.write_vectored(rest) {
            Ok(0) => return Err(io::ErrorKind::WriteZero.into()),
            Ok(written) => IoSlice::advance_slices(&mut rest, written),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Writes one fixed-size record per item `0..count` with [`write_blocks`].
fn write_records<W: Write, const N: usize>(
    out: &mut W,
    count: usize,
    encode: impl Fn(usize) -> [u8; N] + Sync,
) -> io::Result<()> {
    write_blocks(out, count, N, |range, buffer| {
        buffer.reserve(range.len() * N);
        for i in range {
            buffer.extend_from_slice(&encode(i));
        }
    })
}

/// Little-endian bytes of three `f32`s.
fn f32x3_bytes(v: [f32; 3]) -> [u8; 12] {
    let mut bytes = [0u8; 12];
    for (chunk, value) in bytes.chunks_exact_mut(4).zip(v) {
        chunk.copy_from_slice(&value.to_le_bytes());
    }
    bytes
}

/// Little-endian bytes of three `u32`s.
fn u32x3_bytes(v: [u32; 3]) -> [u8; 12] {
    let mut bytes = [0u8; 12];
    for (chunk, value) in bytes.chunks_exact_mut(4).zip(v) {
        chunk.copy_from_slice(&value.to_le_bytes());
    }
    bytes
}

/// Counts the bytes passed through, for [`WriteSummary::bytes`].
struct CountingWriter<W> {
    inner: W,
    bytes: u64,
}

impl<W: Write> Write for CountingWriter<W> {
    #[inline]
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let written = self.inner.write(buf)?;
        self.bytes += written as u64;
        Ok(written)
    }

    #[inline]
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.inner.write_all(buf)?;
        self.bytes += buf.len() as u64;
        Ok(())
    }

    #[inline]
    fn write_vectored(&mut self, bufs: &[IoSlice<'_>]) -> io::Result<usize> {
        let written = self.inner.write_vectored(bufs)?;
        self.bytes += written as u64;
        Ok(written)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_from_names_and_extensions() {
        for format in MeshFormat::ALL {
            assert_eq!(format.name().parse::<MeshFormat>(), Ok(format));
            assert_eq!(format.to_string(), format.name());
        }
        assert_eq!("STL_ASCII".parse::<MeshFormat>(), Ok(MeshFormat::StlAscii));
        assert!("gltf".parse::<MeshFormat>().is_err());
        assert_eq!(
            MeshFormat::from_path(Path::new("a/b.GLB")),
            Ok(MeshFormat::Glb)
        );
        assert_eq!(
            MeshFormat::from_path(Path::new("x.stl")),
            Ok(MeshFormat::Stl)
        );
        let err = MeshFormat::from_path(Path::new("x.vtk")).unwrap_err();
        assert!(err.to_string().contains("x.vtk"), "{err}");
        assert!(MeshFormat::from_path(Path::new("noext")).is_err());
    }

    #[test]
    fn class_codes_round_trip() {
        for class in [
            VertexClass::Contour,
            VertexClass::Split,
            VertexClass::Steiner,
            VertexClass::Optimiser,
        ] {
            assert_eq!(class_from_code(class_code(class)), Some(class));
        }
        assert_eq!(class_from_code(4), None);
    }

    #[test]
    fn names_are_made_line_safe() {
        assert_eq!(line_safe_name(3, ""), "object-3");
        assert_eq!(line_safe_name(0, "a\nb\tc"), "a_b_c");
        assert_eq!(line_safe_name(0, "left lung"), "left lung");
    }

    #[test]
    fn put_copies_every_length_exactly() {
        let source: Vec<u8> = (b'a'..=b'z').chain(b'A'..=b'Z').collect();
        for n in 0..=source.len() {
            let mut line = [b'.'; 64];
            let end = put(&mut line, 5, &source[..n]);
            assert_eq!(end, 5 + n);
            assert_eq!(&line[5..end], &source[..n], "length {n}");
            assert!(
                line[..5].iter().chain(&line[end..]).all(|&b| b == b'.'),
                "length {n}"
            );
        }
    }

    #[test]
    fn put_items_cuts_the_unused_tail() {
        let mut text = b"head ".to_vec();
        put_items::<10>(&mut text, 1..4, |i, slot| put(slot, 0, &b"xyz"[..i]));
        assert_eq!(text, b"head xxyxyz");
    }
}
