//! DICOM RTSTRUCT (RT Structure Set) input, through dicom-rs.
//!
//! One [`ContourObject`] per ROI: its name comes from the Structure Set ROI Sequence
//! (3006,0020), matched by ROI Number (3006,0022) to the Referenced ROI Number (3006,0084) of
//! the ROI Contour Sequence (3006,0039). Each `CLOSED_PLANAR` contour of the Contour Sequence
//! (3006,0040) becomes a ring; its Contour Data (3006,0050) is x\y\z triplets in patient
//! coordinates (mm). Contours are grouped into slices by **exact equality of the parsed z**: the
//! values are decimal strings, and equal strings parse to equal floats, so contours of one
//! image plane share a slice (`-0` and `0` are the same plane). A contour whose z values differ
//! is not axial-planar.
//!
//! Nothing is dropped silently: contours that are not `CLOSED_PLANAR`, not axial-planar or have
//! fewer than three distinct points (or only collinear ones), and ROIs left without contours,
//! are listed in [`RtstructRead::skipped`]. Structural damage (missing sequences, a point count
//! that is not a multiple of 3 or disagrees with Number of Contour Points, a file that is not
//! an RTSTRUCT) is an error.

mod prescan;

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use dicom_dictionary_std::{tags, uids};
use dicom_object::file::ReadPreamble;
use dicom_object::{InMemDicomObject, OpenFileOptions, Tag};
use strata_core::{
    ContourError, ContourObject, ContourStack, DVec2, Ring, Slice, ValidationLimits,
};
use thiserror::Error;

/// Which ROIs to read.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum RoiSelection {
    /// Every ROI of the structure set.
    #[default]
    All,
    /// Only the ROIs with these names (exact, case-sensitive), as `--roi NAME` gives them.
    /// Objects keep the file's order.
    Names(Vec<String>),
}

/// What [`read_rtstruct`] read.
#[derive(Debug, Clone, PartialEq)]
pub struct RtstructRead {
    /// One object per selected ROI that has usable contours; units `"mm"`. Validated with
    /// [`ContourStack::validate`].
    pub stack: ContourStack,
    /// Everything that was read but not used, in file order.
    pub skipped: Vec<SkippedItem>,
}

/// A contour or ROI that is in the file but not in the stack, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedItem {
    /// ROI name (or `ROI <number>` when the structure set does not name it).
    pub roi: String,
    /// Index of the contour within the ROI's Contour Sequence; `None` for the whole ROI.
    pub contour: Option<usize>,
    /// Why.
    pub reason: SkipReason,
}

/// Why a contour or ROI was not used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SkipReason {
    /// The Contour Geometric Type is not `CLOSED_PLANAR` (e.g. `POINT`, `OPEN_PLANAR`,
    /// `OPEN_NONPLANAR`).
    #[error("contour geometric type {0:?} is not CLOSED_PLANAR")]
    NotClosedPlanar(String),
    /// The contour's z values differ, so it does not lie in an axial plane.
    #[error("the contour is not axial-planar: z ranges from {min} to {max}")]
    NotAxialPlanar {
        /// Smallest z.
        min: f64,
        /// Largest z.
        max: f64,
    },
    /// Fewer than three distinct points.
    #[error("the contour has {0} distinct point(s); a contour needs at least 3")]
    TooFewPoints(usize),
    /// All points lie on one line (decided exactly).
    #[error("all points of the contour lie on one straight line")]
    Collinear,
    /// The ROI has no usable contour (none in the file, or all skipped).
    #[error("the ROI has no usable contour")]
    EmptyRoi,
    /// Contours reference an ROI number that the Structure Set ROI Sequence does not define.
    #[error("the contours reference ROI number {0}, which the structure set does not define")]
    UndefinedRoi(i64),
}

/// Why an RTSTRUCT file could not be read. Every variant names the file.
#[derive(Debug, Error)]
pub enum DicomError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// No `DICM` magic at offset 128.
    #[error("{source_name}: not a DICOM file (no \"DICM\" at byte 128)")]
    NotDicom {
        /// The file (or the name given for bytes).
        source_name: String,
    },
    /// dicom-rs could not parse the file.
    #[error("{source_name}: malformed DICOM: {message}")]
    Parse {
        /// The file.
        source_name: String,
        /// dicom-rs's error chain.
        message: String,
    },
    /// A DICOM file, but not an RT Structure Set.
    #[error(
        "{source_name}: not an RTSTRUCT (modality {modality:?}, SOP class {sop_class:?}; expected RTSTRUCT, {expected})",
        expected = uids::RT_STRUCTURE_SET_STORAGE
    )]
    NotRtstruct {
        /// The file.
        source_name: String,
        /// The Modality (0008,0060), if present.
        modality: Option<String>,
        /// The SOP Class UID, if present.
        sop_class: Option<String>,
    },
    /// A required attribute is missing or unreadable.
    #[error("{source_name}: {place}: {problem}")]
    Malformed {
        /// The file.
        source_name: String,
        /// Where: `ROI "liver" contour 3`, `Structure Set ROI Sequence item 2`, …
        place: String,
        /// What is wrong.
        problem: String,
    },
    /// `--roi` named an ROI the file does not have.
    #[error("{source_name}: no ROI named {name:?}; the file has: {}", available.join(", "))]
    UnknownRoi {
        /// The file.
        source_name: String,
        /// The name asked for.
        name: String,
        /// Every ROI name in the file, in file order.
        available: Vec<String>,
    },
    /// The contours read break a rule of the contour model (no objects, duplicate ROI names,
    /// coordinates out of range, …).
    #[error("{source_name}: {source}")]
    Invalid {
        /// The file.
        source_name: String,
        /// The rule broken, with its location.
        #[source]
        source: ContourError,
        /// What was skipped before validation (often the reason a stack is empty).
        skipped: Vec<SkippedItem>,
    },
}

/// Reads the RTSTRUCT at `path` (a DICOM Part 10 file).
pub fn read_rtstruct(path: &Path, select: &RoiSelection) -> Result<RtstructRead, DicomError> {
    let bytes = std::fs::read(path).map_err(|source| DicomError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_rtstruct(&bytes, &path.display().to_string(), select)
}

/// Offset of the `DICM` magic, after the preamble.
const PREAMBLE_BYTES: usize = 128;
/// The Modality of an RT Structure Set.
const RTSTRUCT_MODALITY: &str = "RTSTRUCT";
/// The contour type Strata reconstructs from.
const CLOSED_PLANAR: &str = "CLOSED_PLANAR";

/// Parses RTSTRUCT bytes (a whole DICOM Part 10 file); `source_name` names them in errors.
/// Never panics, whatever the bytes.
pub fn parse_rtstruct(
    bytes: &[u8],
    source_name: &str,
    select: &RoiSelection,
) -> Result<RtstructRead, DicomError> {
    if bytes.get(PREAMBLE_BYTES..PREAMBLE_BYTES + 4) != Some(b"DICM") {
        return Err(DicomError::NotDicom {
            source_name: source_name.to_owned(),
        });
    }
    let parse_error = |message: String| DicomError::Parse {
        source_name: source_name.to_owned(),
        message,
    };
    prescan::prescan(&bytes[PREAMBLE_BYTES + 4..]).map_err(parse_error)?;
    // dicom-rs is third-party code fed untrusted bytes; a panic inside it is reported as a
    // parse error rather than taking the caller down.
    let parsed = catch_unwind(AssertUnwindSafe(|| {
        OpenFileOptions::new()
            .read_preamble(ReadPreamble::Never)
            .from_reader(&bytes[PREAMBLE_BYTES..])
    }))
    .map_err(|_| parse_error("the DICOM parser failed on this input".into()))?
    .map_err(|e| parse_error(error_chain(&e)))?;

    let reader = Reader { source_name };
    let modality = reader.optional_text(&parsed, tags::MODALITY);
    let sop_class = reader
        .optional_text(&parsed, tags::SOP_CLASS_UID)
        .or_else(|| Some(trim_dicom(parsed.meta().media_storage_sop_class_uid()).to_owned()))
        .filter(|s| !s.is_empty());
    let modality_ok = modality.as_deref().is_none_or(|m| m == RTSTRUCT_MODALITY);
    let class_ok = sop_class.as_deref() == Some(uids::RT_STRUCTURE_SET_STORAGE);
    if !(modality_ok && class_ok) {
        return Err(DicomError::NotRtstruct {
            source_name: source_name.to_owned(),
            modality,
            sop_class,
        });
    }
    reader.read(&parsed, select)
}

/// The walk over one parsed data set.
struct Reader<'a> {
    source_name: &'a str,
}

/// One ROI as the structure set defines it.
struct RoiDefinition {
    number: i64,
    name: String,
}

impl Reader<'_> {
    fn malformed(&self, place: impl Into<String>, problem: impl Into<String>) -> DicomError {
        DicomError::Malformed {
            source_name: self.source_name.to_owned(),
            place: place.into(),
            problem: problem.into(),
        }
    }

    fn optional_text(&self, object: &InMemDicomObject, tag: Tag) -> Option<String> {
        let value = object.get(tag)?.to_str().ok()?;
        Some(trim_dicom(&value).to_owned())
    }

    fn sequence<'o>(
        &self,
        object: &'o InMemDicomObject,
        tag: Tag,
        what: &str,
        place: &str,
    ) -> Result<&'o [InMemDicomObject], DicomError> {
        let element = object
            .get(tag)
            .ok_or_else(|| self.malformed(place, format!("the {what} is missing")))?;
        element
            .items()
            .ok_or_else(|| self.malformed(place, format!("the {what} is not a sequence")))
    }

    fn integer(
        &self,
        object: &InMemDicomObject,
        tag: Tag,
        what: &str,
        place: &str,
    ) -> Result<i64, DicomError> {
        let element = object
            .get(tag)
            .ok_or_else(|| self.malformed(place, format!("the {what} is missing")))?;
        element
            .to_int::<i64>()
            .map_err(|e| self.malformed(place, format!("the {what} is not an integer ({e})")))
    }

    fn read(
        &self,
        object: &InMemDicomObject,
        select: &RoiSelection,
    ) -> Result<RtstructRead, DicomError> {
        let definitions = self.roi_definitions(object)?;
        let wanted = self.selected(&definitions, select)?;
        let contour_items = self.sequence(
            object,
            tags::ROI_CONTOUR_SEQUENCE,
            "ROI Contour Sequence (3006,0039)",
            "the data set",
        )?;

        // Contour sequences by ROI number, in file order.
        let mut contours_by_roi: BTreeMap<i64, Vec<&InMemDicomObject>> = BTreeMap::new();
        let mut skipped = Vec::new();
        for (index, item) in contour_items.iter().enumerate() {
            let place = format!("ROI Contour Sequence item {index}");
            let number = self.integer(
                item,
                tags::REFERENCED_ROI_NUMBER,
                "Referenced ROI Number (3006,0084)",
                &place,
            )?;
            if !definitions.iter().any(|d| d.number == number) {
                skipped.push(SkippedItem {
                    roi: format!("ROI {number}"),
                    contour: None,
                    reason: SkipReason::UndefinedRoi(number),
                });
                continue;
            }
            contours_by_roi.entry(number).or_default().push(item);
        }

        let mut objects = Vec::new();
        for definition in definitions.iter().filter(|d| wanted(d)) {
            let items = contours_by_roi
                .get(&definition.number)
                .map(Vec::as_slice)
                .unwrap_or_default();
            let object = self.roi_object(definition, items, &mut skipped)?;
            if object.slices.is_empty() {
                skipped.push(SkippedItem {
                    roi: definition.name.clone(),
                    contour: None,
                    reason: SkipReason::EmptyRoi,
                });
            } else {
                objects.push(object);
            }
        }
        let stack = ContourStack {
            units: Some("mm".into()),
            objects,
        };
        if let Err(source) = stack.validate(&ValidationLimits::default()) {
            return Err(DicomError::Invalid {
                source_name: self.source_name.to_owned(),
                source,
                skipped,
            });
        }
        Ok(RtstructRead { stack, skipped })
    }

    fn roi_definitions(&self, object: &InMemDicomObject) -> Result<Vec<RoiDefinition>, DicomError> {
        let items = self.sequence(
            object,
            tags::STRUCTURE_SET_ROI_SEQUENCE,
            "Structure Set ROI Sequence (3006,0020)",
            "the data set",
        )?;
        items
            .iter()
            .enumerate()
            .map(|(index, item)| {
                let place = format!("Structure Set ROI Sequence item {index}");
                let number =
                    self.integer(item, tags::ROI_NUMBER, "ROI Number (3006,0022)", &place)?;
                let name = self
                    .optional_text(item, tags::ROI_NAME)
                    .filter(|n| !n.is_empty())
                    .unwrap_or_else(|| format!("ROI {number}"));
                Ok(RoiDefinition { number, name })
            })
            .collect()
    }

    /// The filter for `select`, after checking that every name asked for exists.
    fn selected<'s>(
        &self,
        definitions: &[RoiDefinition],
        select: &'s RoiSelection,
    ) -> Result<impl Fn(&RoiDefinition) -> bool + 's, DicomError> {
        if let RoiSelection::Names(names) = select
            && let Some(missing) = names
                .iter()
                .find(|n| !definitions.iter().any(|d| &d.name == *n))
        {
            return Err(DicomError::UnknownRoi {
                source_name: self.source_name.to_owned(),
                name: missing.clone(),
                available: definitions.iter().map(|d| d.name.clone()).collect(),
            });
        }
        Ok(move |d: &RoiDefinition| match select {
            RoiSelection::All => true,
            RoiSelection::Names(names) => names.contains(&d.name),
        })
    }

    /// The object of one ROI from its ROI Contour Sequence items (usually one).
    fn roi_object(
        &self,
        definition: &RoiDefinition,
        items: &[&InMemDicomObject],
        skipped: &mut Vec<SkippedItem>,
    ) -> Result<ContourObject, DicomError> {
        // Rings by z; the key is the bit pattern of a z that is never -0.0 (see `plane_z`),
        // sorted numerically below.
        let mut by_z: BTreeMap<u64, (f64, Vec<Ring>)> = BTreeMap::new();
        let mut contour_index = 0usize;
        for item in items {
            let place = format!("ROI {:?}", definition.name);
            // An ROI without contours may leave the Contour Sequence out (it is type 3).
            let Some(element) = item.get(tags::CONTOUR_SEQUENCE) else {
                continue;
            };
            let contours = element.items().ok_or_else(|| {
                self.malformed(&place, "the Contour Sequence (3006,0040) is not a sequence")
            })?;
            for contour in contours {
                let index = contour_index;
                contour_index += 1;
                let place = format!("ROI {:?} contour {index}", definition.name);
                let mut skip = |reason| {
                    skipped.push(SkippedItem {
                        roi: definition.name.clone(),
                        contour: Some(index),
                        reason,
                    });
                };
                let geometry = self
                    .optional_text(contour, tags::CONTOUR_GEOMETRIC_TYPE)
                    .ok_or_else(|| {
                        self.malformed(&place, "the Contour Geometric Type (3006,0042) is missing")
                    })?;
                let points = self.contour_points(contour, &place)?;
                if geometry != CLOSED_PLANAR {
                    skip(SkipReason::NotClosedPlanar(geometry));
                    continue;
                }
                match planar_ring(&points) {
                    Ok((z, ring)) => by_z.entry(z.to_bits()).or_insert((z, vec![])).1.push(ring),
                    Err(reason) => skip(reason),
                }
            }
        }
        let mut slices: Vec<Slice> = by_z
            .into_values()
            .map(|(z, rings)| Slice { z, rings })
            .collect();
        slices.sort_by(|a, b| a.z.total_cmp(&b.z));
        Ok(ContourObject {
            name: definition.name.clone(),
            slices,
        })
    }

    /// The Contour Data of one contour as points, checked against Number of Contour Points.
    fn contour_points(
        &self,
        contour: &InMemDicomObject,
        place: &str,
    ) -> Result<Vec<[f64; 3]>, DicomError> {
        let data = contour
            .get(tags::CONTOUR_DATA)
            .ok_or_else(|| self.malformed(place, "the Contour Data (3006,0050) is missing"))?
            .to_multi_float64()
            .map_err(|e| {
                self.malformed(
                    place,
                    format!("the Contour Data (3006,0050) is not numeric ({e})"),
                )
            })?;
        if data.len() % 3 != 0 {
            return Err(self.malformed(
                place,
                format!(
                    "the Contour Data holds {} numbers, not a multiple of 3 (x\\y\\z triplets)",
                    data.len()
                ),
            ));
        }
        let points: Vec<[f64; 3]> = data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        if contour.get(tags::NUMBER_OF_CONTOUR_POINTS).is_some() {
            let declared = self.integer(
                contour,
                tags::NUMBER_OF_CONTOUR_POINTS,
                "Number of Contour Points (3006,0046)",
                place,
            )?;
            if usize::try_from(declared) != Ok(points.len()) {
                return Err(self.malformed(
                    place,
                    format!(
                        "Number of Contour Points says {declared}, the Contour Data holds {}",
                        points.len()
                    ),
                ));
            }
        }
        Ok(points)
    }
}

/// The ring and plane of an axial-planar closed contour, or why it is not usable.
fn planar_ring(points: &[[f64; 3]]) -> Result<(f64, Ring), SkipReason> {
    let Some(first) = points.first() else {
        return Err(SkipReason::TooFewPoints(0));
    };
    let z = plane_z(first[2]);
    let (min, max) = points.iter().fold((z, z), |(lo, hi), p| {
        (lo.min(plane_z(p[2])), hi.max(plane_z(p[2])))
    });
    // NaN never equals itself, so a NaN z also lands here (validation would reject it anyway).
    if points.iter().any(|p| plane_z(p[2]) != z) {
        return Err(SkipReason::NotAxialPlanar { min, max });
    }
    let mut ring: Vec<DVec2> = points.iter().map(|p| DVec2::new(p[0], p[1])).collect();
    // RTSTRUCT rings close implicitly; some writers repeat the first point anyway.
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    let ring = Ring::new(ring);
    let distinct = ring.distinct_point_count();
    if distinct < 3 {
        return Err(SkipReason::TooFewPoints(distinct));
    }
    if ring.is_collinear() {
        return Err(SkipReason::Collinear);
    }
    Ok((z, ring))
}

/// z as a slice key: `-0.0` and `0.0` are one plane.
fn plane_z(z: f64) -> f64 {
    z + 0.0
}

/// DICOM pads strings with spaces (and UIDs with NUL) to an even length.
fn trim_dicom(s: &str) -> &str {
    s.trim_matches(|c: char| c == '\0' || c.is_whitespace())
}

/// An error and its sources, joined by `: `.
fn error_chain(error: &dyn std::error::Error) -> String {
    let mut message = error.to_string();
    let mut source = error.source();
    while let Some(e) = source {
        message.push_str(": ");
        message.push_str(&e.to_string());
        source = e.source();
    }
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_rings_are_checked() {
        let square = [
            [0.0, 0.0, -0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let (z, ring) = planar_ring(&square).unwrap();
        assert_eq!(z.to_bits(), 0.0f64.to_bits());
        assert_eq!(ring.points.len(), 4, "the repeated first point is dropped");
        let mut tilted = square;
        tilted[2][2] = 0.5;
        assert_eq!(
            planar_ring(&tilted),
            Err(SkipReason::NotAxialPlanar { min: 0.0, max: 0.5 })
        );
        assert_eq!(planar_ring(&square[..2]), Err(SkipReason::TooFewPoints(2)));
        assert_eq!(planar_ring(&[]), Err(SkipReason::TooFewPoints(0)));
        let line = [[0.0, 0.0, 1.0], [1.0, 1.0, 1.0], [3.0, 3.0, 1.0]];
        assert_eq!(planar_ring(&line), Err(SkipReason::Collinear));
    }

    #[test]
    fn strings_lose_dicom_padding() {
        assert_eq!(trim_dicom("1.2.3\0"), "1.2.3");
        assert_eq!(trim_dicom("RTSTRUCT "), "RTSTRUCT");
    }
}
