//! Wavefront OBJ: `v`, `f` and `o` statements, and the writer's `# class WORD` comments.

use strata_core::{DVec3, NamedMesh, VertexClass};

use super::assemble::{PooledObject, fan, split_pool};
use super::error::{MeshReadErrorKind, syntax};
use super::{ParseError, Place, utf8_text};

/// Statements that carry nothing a triangle mesh needs: texture and normal vertices, groups,
/// smoothing, materials, lines, points and the free-form geometry statements.
const IGNORED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "g",
    "s",
    "mg",
    "usemtl",
    "mtllib",
    "usemap",
    "maplib",
    "l",
    "p",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "call",
    "csh",
];

/// Statements that only OBJ files start with, for recognising an OBJ file without extension.
const TELLING: &[&str] = &["v", "vt", "vn", "f", "o", "g", "mtllib", "usemtl"];

/// True when the first statement of `bytes` (past blank lines and comments) is one that OBJ
/// files start with.
pub(super) fn looks_like_obj(bytes: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return false;
    };
    text.lines()
        .map(str::trim)
        .find(|line| !line.is_empty() && !line.starts_with('#'))
        .and_then(|line| line.split_whitespace().next())
        .is_some_and(|keyword| TELLING.contains(&keyword))
}

/// The class a `# class WORD` comment names (the writer's words).
fn class_from_word(word: &str) -> Option<VertexClass> {
    match word {
        "contour" => Some(VertexClass::Contour),
        "split" => Some(VertexClass::Split),
        "steiner" => Some(VertexClass::Steiner),
        "optimiser" => Some(VertexClass::Optimiser),
        _ => None,
    }
}

pub(super) fn parse(bytes: &[u8], fallback_name: &str) -> Result<Vec<NamedMesh>, ParseError> {
    let text = utf8_text(bytes)?;

    let mut positions: Vec<DVec3> = Vec::new();
    let mut classes: Vec<VertexClass> = Vec::new();
    let mut objects: Vec<PooledObject> = Vec::new();
    // The object being read: `None` until the first `o` or the first vertex or face.
    let mut current: Option<PooledObject> = None;
    let mut class = VertexClass::Contour;
    let mut corners: Vec<u32> = Vec::new();

    for (number, line) in text.lines().enumerate() {
        let at = |kind| (Some(Place::Line(number + 1)), kind);
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        if let Some(comment) = keyword.strip_prefix('#') {
            // `# class WORD`; any other comment is just a comment.
            let mut rest = std::iter::once(comment)
                .filter(|c| !c.is_empty())
                .chain(words);
            if rest.next() == Some("class")
                && let Some(named) = rest.next().and_then(class_from_word)
            {
                class = named;
            }
            continue;
        }
        match keyword {
            "o" => {
                let name = line.trim_start()[1..].trim();
                let name = if name.is_empty() {
                    format!("object-{}", objects.len() + usize::from(current.is_some()))
                } else {
                    name.to_owned()
                };
                objects.extend(current.take());
                current = Some(PooledObject {
                    name,
                    vertices: positions.len()..positions.len(),
                    triangles: Vec::new(),
                });
                class = VertexClass::Contour;
            }
            "v" => {
                let mut xyz = [0.0; 3];
                for value in &mut xyz {
                    let word = words.next().ok_or_else(|| {
                        at(syntax("a `v` line needs three coordinates: `v x y z`"))
                    })?;
                    *value = parse_coordinate(word).map_err(at)?;
                }
                if u32::try_from(positions.len() + 1).is_err() {
                    return Err(at(MeshReadErrorKind::TooLarge {
                        what: "more than 2^32 - 1 vertices".to_owned(),
                    }));
                }
                positions.push(DVec3::from_array(xyz));
                classes.push(class);
                current
                    .get_or_insert_with(|| unnamed(fallback_name, positions.len() - 1))
                    .vertices
                    .end = positions.len();
            }
            "f" => {
                corners.clear();
                for word in words {
                    corners.push(vertex_reference(word, positions.len()).map_err(at)?);
                }
                if corners.len() < 3 {
                    return Err(at(MeshReadErrorKind::TooFewCorners {
                        corners: corners.len(),
                    }));
                }
                let object = current.get_or_insert_with(|| unnamed(fallback_name, positions.len()));
                fan(&corners, &mut object.triangles);
            }
            _ if IGNORED.contains(&keyword) => {}
            _ => {
                return Err(at(syntax(format!("{keyword:?} is not an OBJ statement"))));
            }
        }
    }
    objects.extend(current);
    Ok(split_pool(&positions, &classes, objects))
}

/// The object that vertices and faces before the first `o` belong to.
fn unnamed(fallback_name: &str, first_vertex: usize) -> PooledObject {
    PooledObject {
        name: fallback_name.to_owned(),
        vertices: first_vertex..first_vertex,
        triangles: Vec::new(),
    }
}

fn parse_coordinate(word: &str) -> Result<f64, MeshReadErrorKind> {
    let value: f64 = word.parse().map_err(|_| MeshReadErrorKind::BadNumber {
        text: word.to_owned(),
    })?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MeshReadErrorKind::NonFinite { value })
    }
}

/// The vertex a face corner (`i`, `i/t`, `i//n`, `i/t/n`) refers to, as a zero-based index.
/// Positive indices count from 1, negative ones back from the latest vertex; both must name a
/// vertex defined before the face.
fn vertex_reference(word: &str, defined: usize) -> Result<u32, MeshReadErrorKind> {
    let index_text = word.split('/').next().unwrap_or(word);
    let index: i64 = index_text
        .parse()
        .map_err(|_| MeshReadErrorKind::BadNumber {
            text: index_text.to_owned(),
        })?;
    let zero_based = if index > 0 {
        index - 1
    } else {
        // Negative: relative to the end. Zero is never valid, and maps below 0 here.
        defined as i64 + index
    };
    if index == 0 || zero_based < 0 || zero_based >= defined as i64 {
        return Err(MeshReadErrorKind::BadIndex {
            index,
            vertices: defined,
        });
    }
    // Below `defined`, which is below u32::MAX (checked when vertices are added).
    Ok(zero_based as u32)
}
