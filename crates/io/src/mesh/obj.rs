//! Wavefront OBJ.
//!
//! ```text
//! # strata-io 0.1.0
//! o liver
//! # class contour
//! v 1.5 2.0 -0.25
//! ...
//! # class steiner
//! v ...
//! f 1 2 3
//! ```
//! One `o NAME` group per object, its `v` lines and then its `f` lines; face indices are 1-based
//! and global over the file. Coordinates are written in the shortest form that parses back to
//! the same `f64` bits (zmij, the algorithm behind serde_json's floats: `1.5`, `-0.0`,
//! `1e-300`). A `# class WORD` comment starts
//! every run of vertices of one class (omitted without [`WriteOptions::vertex_classes`]).

use std::io::{self, Write};

use strata_core::{NamedMesh, VertexClass};

use super::{RECORD_CHUNK_BYTES, WriteOptions, class_word, line_safe_name};

pub(super) fn write<W: Write>(
    out: &mut W,
    meshes: &[NamedMesh],
    options: &WriteOptions,
) -> io::Result<()> {
    writeln!(out, "# strata-io {}", env!("CARGO_PKG_VERSION"))?;
    // OBJ indices are 1-based and count every `v` line before them in the file.
    let mut first_index: u64 = 1;
    let mut chunk = Vec::with_capacity(RECORD_CHUNK_BYTES + 256);
    let mut number = zmij::Buffer::new();
    for (index, named) in meshes.iter().enumerate() {
        writeln!(out, "o {}", line_safe_name(index, &named.name))?;
        let mesh = &named.mesh;
        let mut current_class: Option<VertexClass> = None;
        for (p, &class) in mesh.positions.iter().zip(&mesh.classes) {
            if options.vertex_classes && current_class != Some(class) {
                chunk.extend_from_slice(b"# class ");
                chunk.extend_from_slice(class_word(class).as_bytes());
                chunk.push(b'\n');
                current_class = Some(class);
            }
            chunk.push(b'v');
            for value in p.to_array() {
                chunk.push(b' ');
                // write_meshes checked that every coordinate is finite.
                chunk.extend_from_slice(number.format_finite(value).as_bytes());
            }
            chunk.push(b'\n');
            flush_full(out, &mut chunk)?;
        }
        for t in &mesh.triangles {
            chunk.push(b'f');
            for &v in t {
                chunk.push(b' ');
                push_decimal(&mut chunk, first_index + u64::from(v));
            }
            chunk.push(b'\n');
            flush_full(out, &mut chunk)?;
        }
        out.write_all(&chunk)?;
        chunk.clear();
        first_index += mesh.positions.len() as u64;
    }
    Ok(())
}

/// Writes `chunk` out once it is full.
#[inline]
fn flush_full<W: Write>(out: &mut W, chunk: &mut Vec<u8>) -> io::Result<()> {
    if chunk.len() >= RECORD_CHUNK_BYTES {
        out.write_all(chunk)?;
        chunk.clear();
    }
    Ok(())
}

/// Appends the decimal digits of `n` (faster than `write!`, which goes through `fmt`).
fn push_decimal(line: &mut Vec<u8>, mut n: u64) {
    let mut digits = [0u8; 20];
    let mut start = digits.len();
    loop {
        start -= 1;
        digits[start] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    line.extend_from_slice(&digits[start..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_plain_digits() {
        for n in [0u64, 7, 10, 12345, u64::MAX] {
            let mut line = Vec::new();
            push_decimal(&mut line, n);
            assert_eq!(String::from_utf8(line).unwrap(), n.to_string());
        }
    }
}
