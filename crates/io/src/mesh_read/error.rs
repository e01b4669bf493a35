//! What the mesh readers report.

use std::fmt;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::MeshInputFormat;

/// Why a mesh file could not be read.
///
/// Its `Display` is written for a person: the file, the line or byte offset, the format, what
/// is wrong, and on a second line what to do about it.
#[derive(Debug, Error)]
pub struct MeshReadError {
    /// The file.
    pub file: PathBuf,
    /// The format the file was read as, once it was recognised.
    pub format: Option<MeshInputFormat>,
    /// Where in the file, when the problem has a position.
    pub place: Option<Place>,
    /// What is wrong.
    pub kind: MeshReadErrorKind,
}

impl MeshReadError {
    pub(super) fn new(
        file: &Path,
        format: Option<MeshInputFormat>,
        place: Option<Place>,
        kind: MeshReadErrorKind,
    ) -> Self {
        MeshReadError {
            file: file.to_path_buf(),
            format,
            place,
            kind,
        }
    }
}

impl fmt::Display for MeshReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(place) = self.place {
            write!(f, ": {place}")?;
        }
        if let Some(format) = self.format {
            write!(f, ": {format}")?;
        }
        write!(f, ": {}\n  help: {}", self.kind, self.kind.hint())
    }
}

/// A position in a mesh file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// One-based line of a text format (or of a PLY header).
    Line(usize),
    /// Zero-based byte offset in a binary format.
    Offset(u64),
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Line(line) => write!(f, "line {line}"),
            Place::Offset(offset) => write!(f, "byte {offset}"),
        }
    }
}

/// The classes of bad mesh input. [`MeshReadErrorKind::hint`] says what to do.
#[derive(Debug, Error)]
pub enum MeshReadErrorKind {
    /// The file could not be read at all.
    #[error("cannot read the file: {0}")]
    Io(#[source] std::io::Error),
    /// The content fits none of the formats read.
    #[error("this is not a mesh file strata can read (glb, OBJ, PLY or STL)")]
    UnknownFormat,
    /// The file ends before something it announced.
    #[error("the file ends inside {what}")]
    Truncated {
        /// What was being read.
        what: String,
    },
    /// The bytes or text do not follow the format.
    #[error("{detail}")]
    Syntax {
        /// What was expected and what was found.
        detail: String,
    },
    /// A text that should be a number is not one.
    #[error("{text:?} is not a number")]
    BadNumber {
        /// The text found.
        text: String,
    },
    /// A coordinate is NaN or infinite.
    #[error("a coordinate is {value}, not a finite number")]
    NonFinite {
        /// The value read.
        value: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("a face uses vertex {index}, but there are {vertices} vertices")]
    BadIndex {
        /// The index as the file gives it (OBJ: one-based or negative).
        index: i64,
        /// How many vertices there are to refer to.
        vertices: usize,
    },
    /// A face has fewer than three corners.
    #[error("a face has {corners} corners; a face needs at least 3")]
    TooFewCorners {
        /// Corners found.
        corners: usize,
    },
    /// A vertex class number other than 0–3.
    #[error("vertex class {code} is none of 0 (contour), 1 (split), 2 (steiner), 3 (optimiser)")]
    BadClass {
        /// The number found.
        code: i64,
    },
    /// A valid file using a feature these readers do not have.
    #[error("{what} is not supported")]
    Unsupported {
        /// The feature.
        what: String,
    },
    /// More vertices than a mesh can index (`u32`).
    #[error("{what} is more than a mesh can hold")]
    TooLarge {
        /// What overflowed.
        what: String,
    },
}

impl MeshReadErrorKind {
    /// What the user can do about it, in one line.
    pub fn hint(&self) -> &'static str {
        match self {
            MeshReadErrorKind::Io(_) => "check that the path is right and the file is readable",
            MeshReadErrorKind::UnknownFormat => {
                "give a .glb, .obj, .ply or .stl file (strata build writes all four)"
            }
            MeshReadErrorKind::Truncated { .. } => {
                "the file was probably cut short (an interrupted copy or download); write it again"
            }
            MeshReadErrorKind::Syntax { .. }
            | MeshReadErrorKind::BadNumber { .. }
            | MeshReadErrorKind::BadIndex { .. }
            | MeshReadErrorKind::TooFewCorners { .. }
            | MeshReadErrorKind::BadClass { .. } => {
                "the file is damaged or was written by a program that breaks the format; \
                 export it again, or convert it with another tool"
            }
            MeshReadErrorKind::NonFinite { .. } => {
                "the program that wrote the file produced invalid coordinates; fix or re-export it"
            }
            MeshReadErrorKind::Unsupported { .. } => {
                "export the mesh without that feature (for glb: embedded buffer, float \
                 positions), or convert it to PLY or OBJ"
            }
            MeshReadErrorKind::TooLarge { .. } => "split the mesh into several files",
        }
    }
}

/// Shorthand for a syntax error.
pub(super) fn syntax(detail: impl Into<String>) -> MeshReadErrorKind {
    MeshReadErrorKind::Syntax {
        detail: detail.into(),
    }
}

/// Shorthand for a truncation.
pub(super) fn truncated(what: impl Into<String>) -> MeshReadErrorKind {
    MeshReadErrorKind::Truncated { what: what.into() }
}
