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

use strata_core::NamedMesh;

use super::{WriteOptions, class_word, line_safe_name, write_blocks};

/// A typical `v` line's length (three shortest round-trip doubles).
const VERTEX_TEXT_BYTES: usize = 60;
/// A typical `f` line's length.
const FACE_TEXT_BYTES: usize = 25;

pub(super) fn write<W: Write>(
    out: &mut W,
    meshes: &[NamedMesh],
    options: &WriteOptions,
) -> io::Result<()> {
    writeln!(out, "# strata-io {}", env!("CARGO_PKG_VERSION"))?;
    // OBJ indices are 1-based and count every `v` line before them in the file.
    let mut first_index: u64 = 1;
    for (index, named) in meshes.iter().enumerate() {
        writeln!(out, "o {}", line_safe_name(index, &named.name))?;
        let mesh = &named.mesh;
        write_blocks(
            out,
            mesh.positions.len(),
            VERTEX_TEXT_BYTES,
            |range, text| {
                let mut number = zmij::Buffer::new();
                // A block continues the class run of the vertex before it.
                let mut current_class = range.start.checked_sub(1).map(|v| mesh.classes[v]);
                for v in range {
                    let class = mesh.classes[v];
                    if options.vertex_classes && current_class != Some(class) {
                        text.extend_from_slice(b"# class ");
                        text.extend_from_slice(class_word(class).as_bytes());
                        text.push(b'\n');
                        current_class = Some(class);
                    }
                    text.push(b'v');
                    for value in mesh.positions[v].to_array() {
                        text.push(b' ');
                        // write_meshes checked that every coordinate is finite.
                        text.extend_from_slice(number.format_finite(value).as_bytes());
                    }
                    text.push(b'\n');
                }
            },
        )?;
        let first = first_index;
        write_blocks(out, mesh.triangles.len(), FACE_TEXT_BYTES, |range, text| {
            for t in &mesh.triangles[range] {
                text.push(b'f');
                for &v in t {
                    text.push(b' ');
                    push_decimal(text, first + u64::from(v));
                }
                text.push(b'\n');
            }
        })?;
        first_index += mesh.positions.len() as u64;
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
