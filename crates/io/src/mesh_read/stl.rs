//! STL, binary and ASCII. Corners are welded by identity of their `f32` coordinates
//! ([`weld_soup`]).

use strata_core::NamedMesh;

use super::assemble::weld_soup;
use super::error::{MeshReadErrorKind, syntax, truncated};
use super::{ParseError, Place, utf8_text};

const HEADER_BYTES: usize = 80;
const FACET_BYTES: usize = 50;

/// True when `bytes` start like text (no control characters but white space in the first
/// bytes), as an ASCII STL does and a binary one, with its counts and floats, hardly ever does.
pub(super) fn starts_like_text(bytes: &[u8]) -> bool {
    bytes[..bytes.len().min(512)]
        .iter()
        .all(|&b| b >= 0x20 || b.is_ascii_whitespace())
}

/// True when `bytes` (past leading white space) start with the word `solid`.
pub(super) fn starts_with_solid(bytes: &[u8]) -> bool {
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace());
    start.is_some_and(|s| {
        let rest = &bytes[s..];
        rest.starts_with(b"solid") && rest.get(5).is_none_or(|b| b.is_ascii_whitespace())
    })
}

/// True for an ASCII STL: a `solid` line followed by a line starting with `facet` or
/// `endsolid`. Binary headers may start with `solid` too, but are not followed by such a line.
pub(super) fn looks_like_ascii(bytes: &[u8]) -> bool {
    if !starts_with_solid(bytes) {
        return false;
    }
    // Look at the first words of the lines after the `solid` line (a few hundred bytes suffice).
    let head = &bytes[..bytes.len().min(1024)];
    let mut lines = head.split(|&b| b == b'\n').skip(1);
    lines
        .find_map(|line| {
            let word = line
                .split(|b| b.is_ascii_whitespace())
                .find(|w| !w.is_empty())?;
            Some(word == b"facet" || word == b"endsolid")
        })
        .unwrap_or(false)
}

/// The triangle count a binary header gives.
fn binary_count(bytes: &[u8]) -> Option<u32> {
    let count = bytes.get(HEADER_BYTES..HEADER_BYTES + 4)?;
    Some(u32::from_le_bytes([count[0], count[1], count[2], count[3]]))
}

/// True when the file is exactly as long as its binary header's triangle count says.
pub(super) fn binary_length_matches(bytes: &[u8]) -> bool {
    binary_count(bytes).is_some_and(|n| {
        (HEADER_BYTES as u64 + 4 + FACET_BYTES as u64 * u64::from(n)) == bytes.len() as u64
    })
}

pub(super) fn parse_binary(bytes: &[u8], name: &str) -> Result<Vec<NamedMesh>, ParseError> {
    let count = binary_count(bytes).ok_or((
        Some(Place::Offset(bytes.len() as u64)),
        truncated("the 84-byte binary STL header"),
    ))?;
    let expected = HEADER_BYTES as u64 + 4 + FACET_BYTES as u64 * u64::from(count);
    if expected != bytes.len() as u64 {
        let length = bytes.len();
        return Err(if expected > length as u64 {
            (
                Some(Place::Offset(length as u64)),
                truncated(format!(
                    "the {count} triangles the header announces ({expected} bytes; the file \
                     has {length})"
                )),
            )
        } else {
            (
                Some(Place::Offset(expected)),
                syntax(format!(
                    "the header announces {count} triangles, {expected} bytes, but the file \
                     has {length} bytes"
                )),
            )
        });
    }
    let facets = &bytes[HEADER_BYTES + 4..];
    let mut corners: Vec<[f32; 3]> = Vec::with_capacity(3 * count as usize);
    for (t, facet) in facets.chunks_exact(FACET_BYTES).enumerate() {
        // Skip the normal (12 bytes); then three corners of three f32.
        for (k, corner) in facet[12..48].chunks_exact(12).enumerate() {
            let mut xyz = [0f32; 3];
            for (axis, value) in corner.chunks_exact(4).enumerate() {
                let x = f32::from_le_bytes([value[0], value[1], value[2], value[3]]);
                if !x.is_finite() {
                    let offset = HEADER_BYTES + 4 + t * FACET_BYTES + 12 + k * 12 + axis * 4;
                    return Err((
                        Some(Place::Offset(offset as u64)),
                        MeshReadErrorKind::NonFinite {
                            value: f64::from(x),
                        },
                    ));
                }
                xyz[axis] = x;
            }
            corners.push(xyz);
        }
    }
    let mesh = weld_soup(&corners).map_err(|kind| (None, kind))?;
    Ok(vec![NamedMesh {
        name: name.to_owned(),
        mesh,
    }])
}

/// Where the ASCII parser is in the facet grammar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    /// `solid NAME` (or the end of the file, after a first solid).
    Solid,
    /// `facet normal …` or `endsolid`.
    Facet,
    /// `outer loop`.
    Loop,
    /// The `n`th `vertex x y z` of the loop (0, 1, 2), or `endloop` after three.
    Vertex(u8),
    /// `endfacet`.
    EndFacet,
}

pub(super) fn parse_ascii(bytes: &[u8], fallback_name: &str) -> Result<Vec<NamedMesh>, ParseError> {
    let text = utf8_text(bytes)?;
    let mut meshes = Vec::new();
    let mut name = String::new();
    let mut corners: Vec<[f32; 3]> = Vec::new();
    let mut expect = Expect::Solid;
    let mut last_line = 0;
    for (number, line) in text.lines().enumerate() {
        last_line = number + 1;
        let at = |kind| (Some(Place::Line(number + 1)), kind);
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let expected = |what: &str| {
            at(syntax(format!(
                "expected {what} but found {:?}",
                line.trim()
            )))
        };
        expect = match (expect, keyword) {
            (Expect::Solid, "solid") => {
                let rest = line.trim_start()["solid".len()..].trim();
                name = if rest.is_empty() {
                    fallback_name.to_owned()
                } else {
                    rest.to_owned()
                };
                Expect::Facet
            }
            (Expect::Solid, _) => return Err(expected("`solid NAME`")),
            (Expect::Facet, "facet") => Expect::Loop,
            (Expect::Facet, "endsolid") => {
                let mesh = weld_soup(&corners).map_err(at)?;
                corners.clear();
                meshes.push(NamedMesh {
                    name: std::mem::take(&mut name),
                    mesh,
                });
                Expect::Solid
            }
            (Expect::Facet, _) => return Err(expected("`facet normal NX NY NZ` or `endsolid`")),
            (Expect::Loop, "outer") if words.next() == Some("loop") => Expect::Vertex(0),
            (Expect::Loop, _) => return Err(expected("`outer loop`")),
            (Expect::Vertex(k), "vertex") if k < 3 => {
                let mut xyz = [0f32; 3];
                for value in &mut xyz {
                    let word = words
                        .next()
                        .ok_or_else(|| at(syntax("a vertex line reads `vertex X Y Z`")))?;
                    let x: f32 = word.parse().map_err(|_| {
                        at(MeshReadErrorKind::BadNumber {
                            text: word.to_owned(),
                        })
                    })?;
                    if !x.is_finite() {
                        return Err(at(MeshReadErrorKind::NonFinite {
                            value: f64::from(x),
                        }));
                    }
                    *value = x;
                }
                corners.push(xyz);
                Expect::Vertex(k + 1)
            }
            (Expect::Vertex(3), "endloop") => Expect::EndFacet,
            (Expect::Vertex(k), _) if k < 3 => return Err(expected("`vertex X Y Z`")),
            (Expect::Vertex(_), _) => {
                return Err(expected("`endloop` (a facet has exactly three vertices)"));
            }
            (Expect::EndFacet, "endfacet") => Expect::Facet,
            (Expect::EndFacet, _) => return Err(expected("`endfacet`")),
        };
    }
    if expect != Expect::Solid || meshes.is_empty() {
        return Err((
            Some(Place::Line(last_line.max(1))),
            truncated("the solid (no `endsolid` line)"),
        ));
    }
    Ok(meshes)
}
