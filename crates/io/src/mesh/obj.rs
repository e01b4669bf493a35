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

use super::{WriteOptions, class_word, line_safe_name, put, put_items, put_xyz, write_blocks};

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
                put_items::<VERTEX_ITEM_MAX>(text, range, |v, line| {
                    let mut end = 0;
                    let class = mesh.classes[v];
                    if options.vertex_classes && current_class != Some(class) {
                        end = put(line, end, b"# class ");
                        end = put(line, end, class_word(class).as_bytes());
                        line[end] = b'\n';
                        end += 1;
                        current_class = Some(class);
                    }
                    line[end] = b'v';
                    end = put_xyz(line, end + 1, mesh.positions[v].to_array(), &mut number);
                    line[end] = b'\n';
                    end + 1
                });
            },
        )?;
        let first = first_index;
        write_blocks(out, mesh.triangles.len(), FACE_TEXT_BYTES, |range, text| {
            put_items::<FACE_LINE_MAX>(text, range, |t, line| {
                line[0] = b'f';
                let mut end = 1;
                for &v in &mesh.triangles[t] {
                    line[end] = b' ';
                    end = put_decimal(line, end + 1, first + u64::from(v));
                }
                line[end] = b'\n';
                end + 1
            });
        })?;
        first_index += mesh.positions.len() as u64;
    }
    Ok(())
}

/// The longest `v` line: three shortest round-trip doubles (at most 24 bytes each: zmij's
/// buffer size, so the line cannot overflow), their spaces, `v` and the newline.
const VERTEX_LINE_MAX: usize = 2 + 3 * 25;

/// The longest text of one vertex: a `# class optimiser` line (the longest class word) and
/// its `v` line.
const VERTEX_ITEM_MAX: usize = "# class optimiser\n".len() + VERTEX_LINE_MAX;

/// The longest `f` line: three 20-digit indices, their spaces, `f` and the newline.
const FACE_LINE_MAX: usize = 2 + 3 * 21;

/// Writes the decimal digits of `n` into `line` from `at`; returns the index after them.
/// (Two digits per division, from a table of "00".."99": faster than `write!`; in 32 bits
/// while the number fits, as every index of a mesh under 4 billion vertices does.)
#[inline]
fn put_decimal(line: &mut [u8; FACE_LINE_MAX], at: usize, n: u64) -> usize {
    match u32::try_from(n) {
        Ok(n) => put_digits(line, at, n),
        Err(_) => put_digits(line, at, n),
    }
}

/// The digits of `n` (`u32` or `u64`) for [`put_decimal`].
#[inline(always)]
fn put_digits<N>(line: &mut [u8; FACE_LINE_MAX], at: usize, mut n: N) -> usize
where
    N: Copy + PartialOrd + From<u8> + TryInto<usize> + Digits,
    N: std::ops::Div<Output = N> + std::ops::Rem<Output = N>,
{
    const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
        2021222324252627282930313233343536373839\
        4041424344454647484950515253545556575859\
        6061626364656667686970717273747576777879\
        8081828384858687888990919293949596979899";
    let hundred = N::from(100);
    // Only ever called with values below 100, which fit in any usize.
    let small = |n: N| n.try_into().unwrap_or(0);
    let digits = n.digits();
    let mut end = at + digits;
    while n >= hundred {
        let pair = small(n % hundred) * 2;
        n = n / hundred;
        end -= 2;
        line[end..end + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
    }
    let n = small(n);
    if n >= 10 {
        line[end - 2..end].copy_from_slice(&PAIRS[n * 2..n * 2 + 2]);
    } else {
        line[end - 1] = b'0' + n as u8;
    }
    at + digits
}

/// The number of decimal digits of an unsigned integer (1 for zero).
trait Digits {
    fn digits(self) -> usize;
}

impl Digits for u32 {
    #[inline(always)]
    fn digits(self) -> usize {
        self.checked_ilog10().map_or(1, |log| log as usize + 1)
    }
}

impl Digits for u64 {
    #[inline(always)]
    fn digits(self) -> usize {
        self.checked_ilog10().map_or(1, |log| log as usize + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_plain_digits() {
        for n in [
            0u64,
            7,
            10,
            99,
            100,
            12345,
            1_000_000,
            4_294_967_295,
            4_294_967_296,
            u64::MAX,
        ] {
            let mut line = [b'x'; FACE_LINE_MAX];
            let end = put_decimal(&mut line, 3, n);
            assert_eq!(&line[..3], b"xxx");
            assert_eq!(
                String::from_utf8(line[3..end].to_vec()).unwrap(),
                n.to_string()
            );
            assert_eq!(line[end], b'x');
        }
    }
}
