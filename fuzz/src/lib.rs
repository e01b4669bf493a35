//! The fuzz entry points. The reader targets feed arbitrary bytes to one strata-io reader: it
//! may return any error, but must never panic, hang or allocate without bound. The pipeline
//! target decodes the bytes into a small valid stack (`strata_tests::decode`), reconstructs it
//! and checks every invariant: a typed error is fine only where the input cannot be built, a
//! broken invariant is a crash like a panic.

/// The RTSTRUCT reader, on every ROI and on a selection by name.
pub fn rtstruct(data: &[u8]) {
    use strata_io::{RoiSelection, parse_rtstruct};
    let _ = parse_rtstruct(data, "fuzz", &RoiSelection::All);
    let _ = parse_rtstruct(data, "fuzz", &RoiSelection::Names(vec!["liver".into()]));
    let _ = strata_io::sniff_contour_format(data);
}

/// The `strata-contours/1` JSON reader; what it accepts must survive a round trip through the
/// writer bit for bit.
pub fn json(data: &[u8]) {
    let _ = strata_io::sniff_contour_format(data);
    let Ok(read) = strata_io::parse_contours_json(data, "fuzz") else {
        return;
    };
    let text = strata_io::contours_to_json(&read.stack)
        .unwrap_or_else(|e| panic!("an accepted stack cannot be written back: {e}"));
    let again = strata_io::parse_contours_json(text.as_bytes(), "fuzz")
        .unwrap_or_else(|e| panic!("the writer's output is refused: {e}\n{text}"));
    assert!(
        again.stack == read.stack,
        "the JSON round trip changed the stack:\n{text}"
    );
}

/// The whole pipeline: bytes → small stack → reconstruct → every invariant (failures of the
/// known open bugs excepted).
pub fn pipeline(data: &[u8]) {
    let Some((stack, config)) = strata_tests::decode::stack_from_bytes(data) else {
        return;
    };
    let outcome = strata_tests::case::run(&stack, &config);
    // A failure of an open bug (`strata_tests::known::OPEN_BUGS`, each with its fixture and
    // ignored test) is not news; stopping on it would keep the fuzzer from finding the next one.
    if outcome.is_failure() && strata_tests::known::known(&outcome).is_none() {
        panic!(
            "{} ({config:?}):\n{}\ninput:\n{}",
            outcome.class(),
            outcome.details(),
            strata_io::contours_to_json(&stack).unwrap_or_default()
        );
    }
}

/// A target: its name (the directory name under `seeds/`, `regressions/` and `corpus/`) and
/// entry point.
pub type Target = (&'static str, fn(&[u8]));

/// Every target by name, for the replay harness.
pub fn targets() -> Vec<Target> {
    vec![("rtstruct", rtstruct), ("json", json), ("pipeline", pipeline)]
}
