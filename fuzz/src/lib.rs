//! The fuzz entry points: each feeds arbitrary bytes to one strata-io reader. A reader may
//! return any error; it must never panic, hang or allocate without bound.

/// The RTSTRUCT reader, on every ROI and on a selection by name.
pub fn rtstruct(data: &[u8]) {
    use strata_io::{RoiSelection, parse_rtstruct};
    let _ = parse_rtstruct(data, "fuzz", &RoiSelection::All);
    let _ = parse_rtstruct(data, "fuzz", &RoiSelection::Names(vec!["liver".into()]));
    let _ = strata_io::sniff_contour_format(data);
}

/// The `strata-contours/1` JSON reader.
#[cfg(feature = "json")]
pub fn json(data: &[u8]) {
    let _ = strata_io::parse_contours_json(data, "fuzz");
    let _ = strata_io::sniff_contour_format(data);
}

/// A target: its name (the directory name under `seeds/`, `regressions/` and `corpus/`) and
/// entry point.
pub type Target = (&'static str, fn(&[u8]));

/// Every target by name, for the replay harness.
pub fn targets() -> Vec<Target> {
    let targets: Vec<Target> = vec![("rtstruct", rtstruct)];
    #[cfg(feature = "json")]
    let targets = {
        let mut targets = targets;
        targets.push(("json", json));
        targets
    };
    targets
}
