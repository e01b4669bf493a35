//! What the JSON reader reports: typed errors that say where and what, and the repairs it made.

use std::fmt;
use std::path::PathBuf;

use strata_core::{ContourProblem, Location};
use thiserror::Error;

/// Why a `strata-contours/1` file could not be read.
///
/// Its `Display` is written for a person: the file, the line and column, the object, slice and
/// contour, what is wrong, and on a second line what to do about it.
#[derive(Debug, Error)]
pub struct ReadError {
    /// The file (or the source name given to [`parse_contours_json`](crate::parse_contours_json)).
    pub file: PathBuf,
    /// What is wrong.
    pub kind: ReadErrorKind,
    /// Where in the contour model: object, slice, contour and point, as far as they are known
    /// (boxed to keep `Result`s small). An object whose name was not read yet has an empty name.
    pub location: Box<Location>,
    /// One-based line and column (in bytes) in the file, when the problem has a position there.
    pub line_column: Option<(usize, usize)>,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.line_column {
            write!(f, ":{line}:{column}")?;
        }
        if !self.location.is_empty() {
            write!(f, ": {}", DisplayLocation(&self.location))?;
        }
        write!(f, ": {}\n  help: {}", self.kind, self.kind.hint())
    }
}

/// Shows a [`Location`] like core does, but as `object #3` while the object's name is unknown
/// (the reader streams, and a name may come after the slices in the file).
pub(crate) struct DisplayLocation<'a>(pub(crate) &'a Location);

impl fmt::Display for DisplayLocation<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0.object {
            Some((index, name)) if name.is_empty() => {
                write!(f, "object #{index}")?;
                let rest = Location {
                    object: None,
                    ..self.0.clone()
                };
                if rest.is_empty() {
                    Ok(())
                } else {
                    write!(f, ", {rest}")
                }
            }
            _ => write!(f, "{}", self.0),
        }
    }
}

/// The classes of bad input, one variant each. [`ReadErrorKind::hint`] says what to do.
#[derive(Debug, Error)]
pub enum ReadErrorKind {
    /// The file could not be read at all.
    #[error("cannot read the file: {0}")]
    Io(#[source] std::io::Error),
    /// The file is empty or holds only white space.
    #[error("the file is empty")]
    Empty,
    /// The file is not UTF-8 text.
    #[error("the file is not UTF-8 text (the first invalid byte is at offset {offset})")]
    NotUtf8 {
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
    /// The text is not well-formed JSON (including a file that ends early).
    #[error("the JSON is malformed: {detail}")]
    Syntax {
        /// serde_json's description, without its position.
        detail: String,
    },
    /// There is no `"format"` field, so this is probably not a `strata-contours` file.
    #[error("{}", missing_format_message(.unknown_field.as_deref()))]
    MissingFormat {
        /// The first unknown top-level field seen before any `"format"`, if any.
        unknown_field: Option<String>,
    },
    /// The `"format"` field names another format or version.
    #[error("the format is {found:?}, but this reader reads \"strata-contours/1\"")]
    WrongFormat {
        /// The format found.
        found: String,
    },
    /// A required field is missing.
    #[error("{within} has no {field:?} field")]
    MissingField {
        /// The missing field.
        field: &'static str,
        /// What lacks it: `"the document"`, `"the object"`, `"the slice"`.
        within: &'static str,
    },
    /// A field this format does not have (often a typo; typos are never ignored).
    #[error(
        "{within} has an unknown field {field:?}{}",
        did_you_mean(field, expected)
    )]
    UnknownField {
        /// The field found.
        field: String,
        /// What has it: `"the document"`, `"the object"`, `"the slice"`.
        within: &'static str,
        /// The fields allowed there.
        expected: &'static [&'static str],
    },
    /// A field appears twice in one JSON object.
    #[error("the field {field:?} appears twice")]
    DuplicateField {
        /// The repeated field.
        field: &'static str,
    },
    /// Two fields that exclude each other are both present.
    #[error("the document has both {first:?} and {second:?}")]
    ConflictingFields {
        /// The field seen first.
        first: &'static str,
        /// The field seen second.
        second: &'static str,
    },
    /// A value has the wrong JSON type (a string where a number belongs, ...).
    #[error("{}: {detail}", wrong_type_subject(*.field))]
    WrongType {
        /// The field whose value it is; `None` for the document itself.
        field: Option<&'static str>,
        /// serde_json's description of what was found and expected.
        detail: String,
    },
    /// A contour point is not a pair of numbers `[x, y]`.
    #[error("a point must be a pair of numbers [x, y]: {detail}")]
    NotAPoint {
        /// What the point is instead.
        detail: String,
    },
    /// An object's name is the empty string.
    #[error("the object's name is empty")]
    EmptyObjectName,
    /// The contour model's rules are broken (see [`ContourProblem`]).
    #[error("{0}")]
    Invalid(ContourProblem),
}

fn wrong_type_subject(field: Option<&str>) -> String {
    match field {
        Some(field) => format!("wrong type in field {field:?}"),
        None => "the document is not a JSON object".to_owned(),
    }
}

fn missing_format_message(unknown_field: Option<&str>) -> String {
    let mut message = String::from(
        "this is not a strata-contours file: it has no \"format\": \"strata-contours/1\" field",
    );
    if let Some(field) = unknown_field {
        message.push_str(&format!(" (its first field is {field:?})"));
    }
    message
}

fn did_you_mean(field: &str, expected: &[&str]) -> String {
    let best = expected
        .iter()
        .map(|candidate| (edit_distance(field, candidate), *candidate))
        .min();
    let allowed = expected
        .iter()
        .map(|f| format!("{f:?}"))
        .collect::<Vec<_>>()
        .join(", ");
    match best {
        Some((distance, candidate)) if distance <= 2 => {
            format!("; did you mean {candidate:?}? (allowed: {allowed})")
        }
        _ => format!(" (allowed: {allowed})"),
    }
}

/// Levenshtein distance over chars, for "did you mean" suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitute = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitute.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

impl ReadErrorKind {
    /// What to do about it, in one sentence.
    pub fn hint(&self) -> &'static str {
        use ContourProblem as P;
        match self {
            ReadErrorKind::Io(_) => "check the path and that the file is readable",
            ReadErrorKind::Empty => {
                "a strata-contours/1 file is a JSON object: {\"format\": \"strata-contours/1\", \"objects\": [...]} (see docs/FORMATS.md)"
            }
            ReadErrorKind::NotUtf8 { .. } => {
                "save the file as UTF-8 text (it may be a binary file, such as a DICOM file, passed by mistake)"
            }
            ReadErrorKind::Syntax { .. } => {
                "fix the JSON at that position: a missing comma, bracket or quote is the usual cause, or the file was cut off"
            }
            ReadErrorKind::MissingFormat { .. } => {
                "start the file with \"format\": \"strata-contours/1\" if it is one (see docs/FORMATS.md for the layout)"
            }
            ReadErrorKind::WrongFormat { .. } => {
                "convert the file to strata-contours/1, or set \"format\": \"strata-contours/1\" if it already follows that layout"
            }
            ReadErrorKind::MissingField { .. } => {
                "add the field; every object needs \"name\" and \"slices\", every slice \"z\" and \"contours\""
            }
            ReadErrorKind::UnknownField { .. } => {
                "fix the field's spelling or remove it; unknown fields are refused so that typos are not ignored"
            }
            ReadErrorKind::DuplicateField { .. } => "keep only one of the two",
            ReadErrorKind::ConflictingFields { .. } => {
                "use either \"objects\" (any number of named objects) or the one-object shorthand \"slices\" with an optional \"name\", not both"
            }
            ReadErrorKind::WrongType { .. } => {
                "write the value with the expected JSON type (numbers unquoted, names as strings)"
            }
            ReadErrorKind::NotAPoint { .. } => {
                "write every point as [x, y]; a contour is a list of points: [[x0, y0], [x1, y1], ...]"
            }
            ReadErrorKind::EmptyObjectName => {
                "give every object a non-empty, unique name (it names the mesh in the output)"
            }
            ReadErrorKind::Invalid(problem) => match problem {
                P::NoObjects => "add at least one object to \"objects\"",
                P::NoSlices => "give the object at least one slice, or remove the object",
                P::DuplicateObjectName { .. } => "rename one of the objects",
                P::NonFinite { .. } => {
                    "write every coordinate as a finite number; a huge literal such as 1e999 overflows to infinity"
                }
                P::TooLarge { .. } => {
                    "check the units and the coordinate; values this large are usually a unit or export mistake"
                }
                P::ZNotIncreasing { .. } => {
                    "sort each object's slices by z; put all contours of one z into one slice"
                }
                P::TooFewPoints { .. } => {
                    "remove the contour or give it at least three distinct points"
                }
                P::Collinear => "remove the contour: a contour must enclose an area",
            },
        }
    }
}

/// One change the reader made to the input while reading it. Every one is reported.
#[derive(Debug, Clone, PartialEq)]
pub struct ReaderRepair {
    /// The contour it concerns.
    pub location: Location,
    /// What was done.
    pub kind: ReaderRepairKind,
}

/// The kinds of [`ReaderRepair`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum ReaderRepairKind {
    /// The contour ended with a copy of its first point, which was dropped: rings close
    /// implicitly.
    #[error("dropped the repeated closing point (contours close implicitly)")]
    DroppedClosingPoint,
}

impl fmt::Display for ReaderRepair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", DisplayLocation(&self.location), self.kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_pick_the_nearest_field() {
        assert_eq!(edit_distance("contour", "contours"), 1);
        assert_eq!(edit_distance("", "z"), 1);
        assert_eq!(edit_distance("slcies", "slices"), 2);
        assert_eq!(
            did_you_mean("contour", &["z", "contours"]),
            "; did you mean \"contours\"? (allowed: \"z\", \"contours\")"
        );
        assert_eq!(
            did_you_mean("colour", &["z", "contours"]),
            " (allowed: \"z\", \"contours\")"
        );
    }

    #[test]
    fn unnamed_objects_show_their_index() {
        let location = Location::object(2, "").with_slice(1, Some(0.5));
        assert_eq!(
            DisplayLocation(&location).to_string(),
            "object #2, slice 1 (z = 0.5)"
        );
        let named = Location::object(2, "liver").with_contour(0);
        assert_eq!(
            DisplayLocation(&named).to_string(),
            "object \"liver\" (#2), contour 0"
        );
    }
}
