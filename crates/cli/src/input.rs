//! Reading contour input by content: `strata-contours/1` JSON or DICOM RTSTRUCT.

use std::io::Read;
use std::path::Path;

use strata::core::ContourStack;
use strata::io::{ContourFormat, RoiSelection, SNIFF_BYTES, sniff_contour_format};

use crate::Failure;
use crate::check::{Outcome, RepairNote};

/// A contour stack read from a file, with what the reader changed or left out.
pub struct Input {
    /// The stack.
    pub stack: ContourStack,
    /// Reader repairs and skipped items, for printing.
    pub notes: Vec<RepairNote>,
    /// The format it was read as.
    pub format: ContourFormat,
}

/// Reads `path` as JSON or RTSTRUCT, chosen by the file's first bytes, keeping only the objects
/// named in `rois` (all when empty). Every failure is bad input (exit status 1) with a message
/// that names the file and says what to do.
pub fn read_input(path: &Path, rois: &[String]) -> Result<Input, Failure> {
    let mut head = Vec::with_capacity(SNIFF_BYTES);
    std::fs::File::open(path)
        .and_then(|f| f.take(SNIFF_BYTES as u64).read_to_end(&mut head))
        .map_err(|e| {
            Failure::BadInput(format!(
                "error: {}: cannot read the file: {e}\n  help: check the path and that the file is readable",
                path.display()
            ))
        })?;
    let format = sniff_contour_format(&head).ok_or_else(|| {
        Failure::BadInput(format!(
            "error: {}: neither strata-contours/1 JSON (a JSON object) nor a DICOM file (DICM at byte 128)\n  help: see docs/FORMATS.md for the input formats Strata reads",
            path.display()
        ))
    })?;
    match format {
        ContourFormat::Json => {
            let read = strata::io::read_contours_json(path)
                .map_err(|error| Failure::BadInput(format!("error: {error}")))?;
            let notes = read.repairs.iter().map(RepairNote::from).collect();
            let stack = select_objects(read.stack, rois, path)?;
            Ok(Input {
                stack,
                notes,
                format,
            })
        }
        ContourFormat::Dicom => {
            let selection = if rois.is_empty() {
                RoiSelection::All
            } else {
                RoiSelection::Names(rois.to_vec())
            };
            let read = strata::io::read_rtstruct(path, &selection)
                .map_err(|error| Failure::BadInput(format!("error: {error}")))?;
            let notes = read
                .skipped
                .iter()
                .map(|item| RepairNote {
                    location: strata::core::Location {
                        contour: item.contour,
                        ..strata::core::Location::default()
                    },
                    outcome: Outcome::Rejected,
                    what: format!("ROI {:?}: {}", item.roi, item.reason),
                })
                .collect();
            Ok(Input {
                stack: read.stack,
                notes,
                format,
            })
        }
    }
}

/// Keeps the objects named in `rois` (in file order); an unknown name is an error listing the
/// names there are.
fn select_objects(
    mut stack: ContourStack,
    rois: &[String],
    path: &Path,
) -> Result<ContourStack, Failure> {
    if rois.is_empty() {
        return Ok(stack);
    }
    if let Some(missing) = rois
        .iter()
        .find(|name| !stack.objects.iter().any(|o| &o.name == *name))
    {
        let names: Vec<String> = stack
            .objects
            .iter()
            .map(|o| format!("{:?}", o.name))
            .collect();
        return Err(Failure::BadInput(format!(
            "error: {}: no object named {missing:?}\n  help: the objects are {}",
            path.display(),
            names.join(", ")
        )));
    }
    stack.objects.retain(|o| rois.contains(&o.name));
    Ok(stack)
}
