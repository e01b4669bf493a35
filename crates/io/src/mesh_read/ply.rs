//! PLY, ASCII and binary (either byte order).
//!
//! The header declares elements and their properties; the body holds them in that order. The
//! reader keeps `x y z` (and `class`) of `vertex` and the index list of `face`, and steps over
//! every other property and element. `comment strata object I vertices F N faces F N name NAME`
//! lines (the writer's) split the file into objects.

use strata_core::{DVec3, NamedMesh, VertexClass};

use super::assemble::{PooledObject, fan, split_pool};
use super::error::{MeshReadErrorKind, syntax, truncated};
use super::{ParseError, Place, class_from_code};

/// How the body is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn bytes(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// A declared property.
#[derive(Debug, Clone)]
enum Property {
    Scalar {
        name: String,
        ty: Scalar,
    },
    List {
        name: String,
        count: Scalar,
        item: Scalar,
    },
}

impl Property {
    /// The fewest bytes one value of this property takes in a binary body.
    fn min_binary_bytes(&self) -> usize {
        match self {
            Property::Scalar { ty, .. } => ty.bytes(),
            Property::List { count, .. } => count.bytes(),
        }
    }
}

/// A declared element.
#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
    /// Header line of the declaration, for errors.
    line: usize,
}

/// One `comment strata object` line.
#[derive(Debug, Clone)]
struct ObjectComment {
    name: String,
    vertices: (u64, u64),
    faces: (u64, u64),
    line: usize,
}

/// Everything the header says.
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    objects: Vec<ObjectComment>,
    /// Byte offset of the body.
    body: usize,
    /// Lines in the header, so that ASCII body lines are numbered in the file.
    lines: usize,
}

pub(super) fn parse(bytes: &[u8], fallback_name: &str) -> Result<Vec<NamedMesh>, ParseError> {
    let header = parse_header(bytes)?;
    let vertex_layout = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .map(VertexLayout::of)
        .transpose()?;
    let face_list = header
        .elements
        .iter()
        .find(|e| e.name == "face")
        .map(face_list_of)
        .transpose()?;

    let mut body = Body::new(bytes, &header);
    let mut positions: Vec<DVec3> = Vec::new();
    let mut classes: Vec<VertexClass> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // For each face, the index of its first triangle, so that faces can be shared out to objects.
    let mut face_starts: Vec<usize> = Vec::new();
    let mut seen_vertex = false;
    let mut seen_face = false;
    let mut corners: Vec<u32> = Vec::new();
    for element in &header.elements {
        let is_vertex = element.name == "vertex" && !seen_vertex;
        let is_face = element.name == "face" && !seen_face;
        seen_vertex |= is_vertex;
        seen_face |= is_face;
        if is_face && !seen_vertex {
            // Faces must be checked against the vertex count, so vertices must come first.
            return Err((
                Some(Place::Line(element.line)),
                MeshReadErrorKind::Unsupported {
                    what: "a PLY file whose faces come before its vertices".to_owned(),
                },
            ));
        }
        if element.properties.is_empty() {
            // Records without properties hold no bytes (and no meaning).
            continue;
        }
        body.check_room(element)?;
        if is_vertex && u32::try_from(element.count).is_err() {
            return Err((
                Some(Place::Line(element.line)),
                MeshReadErrorKind::TooLarge {
                    what: format!("{} vertices", element.count),
                },
            ));
        }
        for _ in 0..element.count {
            let mut xyz = [0.0; 3];
            let mut class = VertexClass::Contour;
            corners.clear();
            for (p, property) in element.properties.iter().enumerate() {
                match property {
                    Property::Scalar { ty, .. } => {
                        let (place, value) = body.scalar(*ty)?;
                        if let (true, Some(layout)) = (is_vertex, &vertex_layout) {
                            if let Some(axis) = layout.axes.iter().position(|&a| a == p) {
                                if !value.is_finite() {
                                    return Err((
                                        Some(place),
                                        MeshReadErrorKind::NonFinite { value },
                                    ));
                                }
                                xyz[axis] = value;
                            } else if layout.class == Some(p) {
                                // An integer property, so the value is a whole number.
                                let code = value as i64;
                                class = class_from_code(code)
                                    .ok_or((Some(place), MeshReadErrorKind::BadClass { code }))?;
                            }
                        }
                    }
                    Property::List { count, item, .. } => {
                        let (place, n) = body.scalar(*count)?;
                        let wanted = is_face && face_list == Some(p);
                        if n < 0.0 {
                            return Err((Some(place), syntax(format!("a list of {n} items"))));
                        }
                        for _ in 0..n as u64 {
                            let (place, index) = body.scalar(*item)?;
                            if wanted {
                                corners.push(vertex_index(index, positions.len(), place)?);
                            }
                        }
                        if wanted && corners.len() < 3 {
                            return Err((
                                Some(place),
                                MeshReadErrorKind::TooFewCorners {
                                    corners: corners.len(),
                                },
                            ));
                        }
                    }
                }
            }
            if is_vertex {
                positions.push(DVec3::from_array(xyz));
                classes.push(class);
            } else if is_face {
                face_starts.push(triangles.len());
                fan(&corners, &mut triangles);
            }
        }
    }
    body.finish()?;
    face_starts.push(triangles.len());
    let objects = share_out(
        &header.objects,
        fallback_name,
        positions.len(),
        &face_starts,
    )?;
    let objects = objects
        .into_iter()
        .map(|(name, vertices, faces)| PooledObject {
            name,
            vertices,
            triangles: triangles[face_starts[faces.start]..face_starts[faces.end]].to_vec(),
        })
        .collect();
    Ok(split_pool(&positions, &classes, objects))
}

/// Which properties of `vertex` are x, y, z and class.
struct VertexLayout {
    axes: [usize; 3],
    class: Option<usize>,
}

impl VertexLayout {
    fn of(element: &Element) -> Result<VertexLayout, ParseError> {
        let scalar = |wanted: &str| {
            element
                .properties
                .iter()
                .position(|p| matches!(p, Property::Scalar { name, .. } if name == wanted))
        };
        let mut axes = [0; 3];
        for (axis, name) in axes.iter_mut().zip(["x", "y", "z"]) {
            *axis = scalar(name).ok_or((
                Some(Place::Line(element.line)),
                syntax(format!(
                    "the vertex element has no scalar property {name:?}"
                )),
            ))?;
        }
        let class = scalar("class");
        if let Some(p) = class
            && let Property::Scalar { ty, .. } = &element.properties[p]
            && !ty.is_integer()
        {
            return Err((
                Some(Place::Line(element.line)),
                syntax("the vertex property \"class\" must be an integer type"),
            ));
        }
        Ok(VertexLayout { axes, class })
    }
}

/// Which property of `face` is the index list.
fn face_list_of(element: &Element) -> Result<usize, ParseError> {
    element
        .properties
        .iter()
        .position(|p| {
            matches!(p, Property::List { name, item, .. }
                if (name == "vertex_indices" || name == "vertex_index") && item.is_integer())
        })
        .ok_or((
            Some(Place::Line(element.line)),
            syntax("the face element has no integer list property \"vertex_indices\""),
        ))
}

fn vertex_index(value: f64, vertices: usize, place: Place) -> Result<u32, ParseError> {
    // List items are integers of at most 32 bits, so the value is whole and fits in i64.
    let index = value as i64;
    if index < 0 || index as u64 >= vertices as u64 {
        return Err((Some(place), MeshReadErrorKind::BadIndex { index, vertices }));
    }
    Ok(index as u32)
}

/// Per object: its name, its vertex range and its face range. Without object comments, the
/// whole file is one object; with them, their ranges must follow each other and cover every
/// vertex and face, as the writer lays them out.
#[allow(clippy::type_complexity)]
fn share_out(
    comments: &[ObjectComment],
    fallback_name: &str,
    vertices: usize,
    face_starts: &[usize],
) -> Result<Vec<(String, std::ops::Range<usize>, std::ops::Range<usize>)>, ParseError> {
    let faces = face_starts.len() - 1;
    if comments.is_empty() {
        return Ok(vec![(fallback_name.to_owned(), 0..vertices, 0..faces)]);
    }
    let mut next = (0u64, 0u64);
    let mut out = Vec::with_capacity(comments.len());
    for comment in comments {
        let (v_start, v_count) = comment.vertices;
        let (f_start, f_count) = comment.faces;
        let v_end = v_start.checked_add(v_count);
        let f_end = f_start.checked_add(f_count);
        match (v_end, f_end) {
            (Some(v_end), Some(f_end))
                if (v_start, f_start) == next
                    && v_end <= vertices as u64
                    && f_end <= faces as u64 =>
            {
                out.push((
                    comment.name.clone(),
                    v_start as usize..v_end as usize,
                    f_start as usize..f_end as usize,
                ));
                next = (v_end, f_end);
            }
            _ => {
                return Err((
                    Some(Place::Line(comment.line)),
                    syntax(format!(
                        "the strata object comment for {:?} does not fit the file: objects must \
                         follow each other over the {vertices} vertices and {faces} faces",
                        comment.name
                    )),
                ));
            }
        }
    }
    if next != (vertices as u64, faces as u64) {
        let line = comments.last().map_or(1, |c| c.line);
        return Err((
            Some(Place::Line(line)),
            syntax(format!(
                "the strata object comments cover {} of {vertices} vertices and {} of {faces} faces",
                next.0, next.1
            )),
        ));
    }
    Ok(out)
}

fn parse_header(bytes: &[u8]) -> Result<Header, ParseError> {
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut objects = Vec::new();
    let mut offset = 0;
    let mut number = 0;
    loop {
        number += 1;
        let at = |kind| (Some(Place::Line(number)), kind);
        let rest = &bytes[offset..];
        let Some(end) = rest.iter().position(|&b| b == b'\n') else {
            return Err(at(truncated("the PLY header (no `end_header` line)")));
        };
        offset += end + 1;
        let line = std::str::from_utf8(&rest[..end])
            .map_err(|_| at(syntax("a PLY header line is not text")))?;
        let line = line.strip_suffix('\r').unwrap_or(line);
        let mut words = line.split_whitespace();
        let keyword = words.next().unwrap_or("");
        match keyword {
            "ply" if number == 1 => {}
            _ if number == 1 => return Err(at(syntax("a PLY file starts with a `ply` line"))),
            "format" => {
                let kind = match words.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::LittleEndian,
                    Some("binary_big_endian") => Encoding::BigEndian,
                    other => {
                        return Err(at(syntax(format!(
                            "unknown PLY format {:?}",
                            other.unwrap_or("")
                        ))));
                    }
                };
                if words.next() != Some("1.0") {
                    return Err(at(MeshReadErrorKind::Unsupported {
                        what: "a PLY version other than 1.0".to_owned(),
                    }));
                }
                encoding = Some(kind);
            }
            "comment" => {
                let words: Vec<&str> = words.collect();
                if let Some(object) = object_comment(&words, line, number) {
                    objects.push(object);
                }
            }
            "obj_info" | "" => {}
            "element" => {
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next())
                else {
                    return Err(at(syntax("an element line reads `element NAME COUNT`")));
                };
                let count: u64 = count.parse().map_err(|_| {
                    at(MeshReadErrorKind::BadNumber {
                        text: count.to_owned(),
                    })
                })?;
                elements.push(Element {
                    name: name.to_owned(),
                    count,
                    properties: Vec::new(),
                    line: number,
                });
            }
            "property" => {
                let words: Vec<&str> = words.collect();
                let type_of = |name: &str| {
                    Scalar::from_name(name)
                        .ok_or_else(|| at(syntax(format!("unknown PLY type {name:?}"))))
                };
                let property = match words.as_slice() {
                    ["list", count, item, name] => Property::List {
                        name: (*name).to_owned(),
                        count: type_of(count)?,
                        item: type_of(item)?,
                    },
                    [ty, name] => Property::Scalar {
                        name: (*name).to_owned(),
                        ty: type_of(ty)?,
                    },
                    _ => {
                        return Err(at(syntax(
                            "a property line reads `property TYPE NAME` or \
                             `property list COUNT_TYPE ITEM_TYPE NAME`",
                        )));
                    }
                };
                if let Property::List { count, .. } = &property
                    && !count.is_integer()
                {
                    return Err(at(syntax("a list count must have an integer type")));
                }
                let Some(element) = elements.last_mut() else {
                    return Err(at(syntax("a property line before any element line")));
                };
                element.properties.push(property);
            }
            "end_header" => break,
            other => return Err(at(syntax(format!("{other:?} is not a PLY header keyword")))),
        }
    }
    let encoding = encoding.ok_or((
        Some(Place::Line(1)),
        syntax("the PLY header has no `format` line"),
    ))?;
    Ok(Header {
        encoding,
        elements,
        objects,
        body: offset,
        lines: number,
    })
}

/// Parses `strata object I vertices F N faces F N name NAME` (the words after `comment`).
fn object_comment(words: &[&str], line: &str, number: usize) -> Option<ObjectComment> {
    let [
        "strata",
        "object",
        _,
        "vertices",
        v0,
        v1,
        "faces",
        f0,
        f1,
        "name",
        ..,
    ] = words
    else {
        return None;
    };
    let number_of = |s: &str| s.parse::<u64>().ok();
    // The name is the rest of the line after the `name` keyword, spaces and all.
    let name_at = line.find(" name ")? + " name ".len();
    Some(ObjectComment {
        name: line[name_at..].to_owned(),
        vertices: (number_of(v0)?, number_of(v1)?),
        faces: (number_of(f0)?, number_of(f1)?),
        line: number,
    })
}

/// The body, read value by value.
struct Body<'a> {
    bytes: &'a [u8],
    encoding: Encoding,
    /// Binary: the next byte. ASCII: the start of the rest of the text.
    position: usize,
    /// ASCII: the line of `position`.
    line: usize,
}

impl<'a> Body<'a> {
    fn new(bytes: &'a [u8], header: &Header) -> Body<'a> {
        Body {
            bytes,
            encoding: header.encoding,
            position: header.body,
            line: header.lines + 1,
        }
    }

    fn place(&self) -> Place {
        match self.encoding {
            Encoding::Ascii => Place::Line(self.line),
            _ => Place::Offset(self.position as u64),
        }
    }

    /// Fails early when the rest of the file cannot hold `element.count` records, so that a
    /// forged count costs nothing.
    fn check_room(&self, element: &Element) -> Result<(), ParseError> {
        let per_record: usize = match self.encoding {
            Encoding::Ascii => element.properties.len().max(1) * 2 - 1,
            _ => element
                .properties
                .iter()
                .map(Property::min_binary_bytes)
                .sum(),
        };
        let room = (self.bytes.len() - self.position) as u64;
        if element.count.saturating_mul(per_record as u64) > room {
            return Err((
                Some(self.place()),
                truncated(format!(
                    "the {} {:?} elements the header announces",
                    element.count, element.name
                )),
            ));
        }
        Ok(())
    }

    /// The next value, with where it was read.
    fn scalar(&mut self, ty: Scalar) -> Result<(Place, f64), ParseError> {
        let place = self.place();
        let value = match self.encoding {
            Encoding::Ascii => self.ascii(ty)?,
            Encoding::LittleEndian | Encoding::BigEndian => self.binary(ty)?,
        };
        Ok((place, value))
    }

    fn binary(&mut self, ty: Scalar) -> Result<f64, ParseError> {
        let n = ty.bytes();
        let Some(raw) = self.bytes.get(self.position..self.position + n) else {
            return Err((Some(self.place()), truncated("the PLY body")));
        };
        self.position += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(raw);
        if self.encoding == Encoding::BigEndian {
            b[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }

    fn ascii(&mut self, ty: Scalar) -> Result<f64, ParseError> {
        // Skip white space, counting lines.
        while let Some(&b) = self.bytes.get(self.position) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.position += 1;
        }
        let start = self.position;
        while self
            .bytes
            .get(self.position)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.position += 1;
        }
        if start == self.position {
            return Err((Some(self.place()), truncated("the PLY body")));
        }
        let word = String::from_utf8_lossy(&self.bytes[start..self.position]);
        let bad = || {
            (
                Some(Place::Line(self.line)),
                MeshReadErrorKind::BadNumber {
                    text: word.to_string(),
                },
            )
        };
        if ty.is_integer() {
            let value: i64 = word.parse().map_err(|_| bad())?;
            let fits = match ty {
                Scalar::I8 => i8::try_from(value).is_ok(),
                Scalar::U8 => u8::try_from(value).is_ok(),
                Scalar::I16 => i16::try_from(value).is_ok(),
                Scalar::U16 => u16::try_from(value).is_ok(),
                Scalar::I32 => i32::try_from(value).is_ok(),
                _ => u32::try_from(value).is_ok(),
            };
            if !fits {
                return Err(bad());
            }
            Ok(value as f64)
        } else {
            let value: f64 = word.parse().map_err(|_| bad())?;
            Ok(if ty == Scalar::F32 {
                f64::from(value as f32)
            } else {
                value
            })
        }
    }

    /// Binary bodies must end where the last element ends; ASCII ones may have trailing blanks.
    fn finish(&self) -> Result<(), ParseError> {
        let rest = &self.bytes[self.position..];
        let done = match self.encoding {
            Encoding::Ascii => rest.iter().all(u8::is_ascii_whitespace),
            _ => rest.is_empty(),
        };
        if done {
            Ok(())
        } else {
            Err((
                Some(self.place()),
                syntax(format!(
                    "{} bytes follow the last element the header declares",
                    rest.len()
                )),
            ))
        }
    }
}
