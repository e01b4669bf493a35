//! The RTSTRUCT reader on structure sets this suite writes itself with dicom-object (no patient
//! data in the repository), on malformed ones, and on random and mutated bytes.
#![cfg(feature = "dicom")]
#![allow(clippy::unwrap_used)] // test helpers, outside #[test] functions

use std::path::{Path, PathBuf};

use dicom_core::value::{DataSetSequence, PrimitiveValue};
use dicom_core::{DataElement, Length, VR};
use dicom_dictionary_std::{tags, uids};
use dicom_object::InMemDicomObject;
use dicom_object::meta::FileMetaTableBuilder;
use proptest::prelude::*;
use strata_io::{
    ContourFormat, DicomError, RoiSelection, SkipReason, SkippedItem, parse_rtstruct,
    read_rtstruct, sniff_contour_format,
};

type Point = [f64; 3];

/// A contour item: geometric type and points, with a correct Number of Contour Points.
fn contour(geometry: &str, points: &[Point]) -> InMemDicomObject {
    contour_raw(
        geometry,
        points.iter().flatten().map(|v| v.to_string()).collect(),
        Some(points.len()),
    )
}

/// A contour item from the Contour Data strings as they stand in the file.
fn contour_raw(
    geometry: &str,
    data: Vec<String>,
    declared_points: Option<usize>,
) -> InMemDicomObject {
    let mut item = InMemDicomObject::from_element_iter([
        DataElement::new(tags::CONTOUR_GEOMETRIC_TYPE, VR::CS, geometry),
        DataElement::new(
            tags::CONTOUR_DATA,
            VR::DS,
            PrimitiveValue::Strs(data.into()),
        ),
    ]);
    if let Some(n) = declared_points {
        item.put(DataElement::new(
            tags::NUMBER_OF_CONTOUR_POINTS,
            VR::IS,
            n.to_string(),
        ));
    }
    item
}

fn square(x: f64, y: f64, size: f64, z: f64) -> Vec<Point> {
    vec![
        [x, y, z],
        [x + size, y, z],
        [x + size, y + size, z],
        [x, y + size, z],
    ]
}

fn sequence(tag: dicom_core::Tag, items: Vec<InMemDicomObject>) -> DataElement<InMemDicomObject> {
    DataElement::new(tag, VR::SQ, DataSetSequence::new(items, Length::UNDEFINED))
}

fn roi_definition(number: i64, name: &str) -> InMemDicomObject {
    InMemDicomObject::from_element_iter([
        DataElement::new(tags::ROI_NUMBER, VR::IS, number.to_string()),
        DataElement::new(tags::ROI_NAME, VR::LO, name),
    ])
}

fn roi_contours(number: i64, contours: Vec<InMemDicomObject>) -> InMemDicomObject {
    let mut item = InMemDicomObject::from_element_iter([DataElement::new(
        tags::REFERENCED_ROI_NUMBER,
        VR::IS,
        number.to_string(),
    )]);
    if !contours.is_empty() {
        item.put(sequence(tags::CONTOUR_SEQUENCE, contours));
    }
    item
}

/// A structure set: the given ROI definitions and ROI contour items.
fn structure_set(
    definitions: Vec<InMemDicomObject>,
    contours: Vec<InMemDicomObject>,
) -> InMemDicomObject {
    InMemDicomObject::from_element_iter([
        DataElement::new(tags::SOP_CLASS_UID, VR::UI, uids::RT_STRUCTURE_SET_STORAGE),
        DataElement::new(tags::SOP_INSTANCE_UID, VR::UI, "2.25.1234567890"),
        DataElement::new(tags::MODALITY, VR::CS, "RTSTRUCT"),
        DataElement::new(tags::STRUCTURE_SET_LABEL, VR::SH, "test"),
        sequence(tags::STRUCTURE_SET_ROI_SEQUENCE, definitions),
        sequence(tags::ROI_CONTOUR_SEQUENCE, contours),
    ])
}

/// [`sample`] saved as `rs.dcm` in explicit VR little endian.
fn save_sample(dir: &Path) -> PathBuf {
    save(dir, "rs.dcm", sample(), uids::EXPLICIT_VR_LITTLE_ENDIAN)
}

/// A structure set with one ROI, "liver" (number 1), holding `contours`.
fn liver_only(contours: Vec<InMemDicomObject>) -> InMemDicomObject {
    structure_set(
        vec![roi_definition(1, "liver")],
        vec![roi_contours(1, contours)],
    )
}

fn save(dir: &Path, name: &str, object: InMemDicomObject, transfer_syntax: &str) -> PathBuf {
    let path = dir.join(name);
    object
        .with_meta(FileMetaTableBuilder::new().transfer_syntax(transfer_syntax))
        .unwrap()
        .write_to_file(&path)
        .unwrap();
    path
}

/// liver (ROI 1): three planes given out of order, two rings at z = 2.5 (one written "2.50"),
/// a repeated closing point; heart (ROI 7): one good plane plus a POINT, an OPEN_PLANAR and a
/// non-planar contour; empty (ROI 3): no contours; contours for an undefined ROI 99.
fn sample() -> InMemDicomObject {
    let mut closed = square(0.0, 0.0, 10.0, 0.0);
    closed.push(closed[0]);
    let liver = vec![
        contour("CLOSED_PLANAR", &square(1.0, 1.0, 8.0, 2.5)),
        contour("CLOSED_PLANAR", &closed),
        contour_raw(
            "CLOSED_PLANAR",
            square(20.0, 20.0, 3.0, 2.5)
                .iter()
                .flat_map(|p| [p[0].to_string(), p[1].to_string(), "2.50".to_string()])
                .collect(),
            Some(4),
        ),
        contour("CLOSED_PLANAR", &square(0.0, 0.0, 9.0, -2.5)),
    ];
    let mut tilted = square(0.0, 0.0, 5.0, 10.0);
    tilted[2][2] = 11.0;
    let heart = vec![
        contour("POINT", &[[5.0, 5.0, 10.0]]),
        contour("CLOSED_PLANAR", &square(0.0, 0.0, 5.0, 10.0)),
        contour("OPEN_PLANAR", &square(0.0, 0.0, 5.0, 12.0)),
        contour("CLOSED_PLANAR", &tilted),
    ];
    structure_set(
        vec![
            roi_definition(1, "liver"),
            roi_definition(3, "empty"),
            roi_definition(7, "heart"),
        ],
        vec![
            roi_contours(7, heart),
            roi_contours(
                99,
                vec![contour("CLOSED_PLANAR", &square(0.0, 0.0, 1.0, 0.0))],
            ),
            roi_contours(1, liver),
            roi_contours(3, vec![]),
        ],
    )
}

fn skipped(roi: &str, contour: Option<usize>, reason: SkipReason) -> SkippedItem {
    SkippedItem {
        roi: roi.into(),
        contour,
        reason,
    }
}

#[test]
fn a_structure_set_becomes_one_object_per_roi_with_every_skip_reported() {
    let dir = tempfile::tempdir().unwrap();
    for syntax in [
        uids::EXPLICIT_VR_LITTLE_ENDIAN,
        uids::IMPLICIT_VR_LITTLE_ENDIAN,
    ] {
        let path = save(dir.path(), "rs.dcm", sample(), syntax);
        let read = read_rtstruct(&path, &RoiSelection::All).unwrap();
        let stack = &read.stack;
        assert_eq!(stack.units.as_deref(), Some("mm"));
        let names: Vec<&str> = stack.objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["liver", "heart"]);

        let liver = &stack.objects[0];
        let zs: Vec<f64> = liver.slices.iter().map(|s| s.z).collect();
        assert_eq!(zs, [-2.5, 0.0, 2.5]);
        let rings: Vec<usize> = liver.slices.iter().map(|s| s.rings.len()).collect();
        assert_eq!(rings, [1, 1, 2], "\"2.5\" and \"2.50\" are one plane");
        assert_eq!(
            liver.slices[1].rings[0].points.len(),
            4,
            "closing point dropped"
        );
        assert_eq!(
            liver.slices[2].rings[1].points[1],
            strata_core::DVec2::new(23.0, 20.0)
        );

        let heart = &stack.objects[1];
        assert_eq!(heart.slices.len(), 1);
        assert_eq!(heart.slices[0].z, 10.0);

        assert_eq!(
            read.skipped,
            [
                skipped("ROI 99", None, SkipReason::UndefinedRoi(99)),
                skipped("empty", None, SkipReason::EmptyRoi),
                skipped(
                    "heart",
                    Some(0),
                    SkipReason::NotClosedPlanar("POINT".into())
                ),
                skipped(
                    "heart",
                    Some(2),
                    SkipReason::NotClosedPlanar("OPEN_PLANAR".into())
                ),
                skipped(
                    "heart",
                    Some(3),
                    SkipReason::NotAxialPlanar {
                        min: 10.0,
                        max: 11.0
                    }
                ),
            ]
        );
        assert_eq!(
            sniff_contour_format(&std::fs::read(&path).unwrap()),
            Some(ContourFormat::Dicom)
        );
    }
}

#[test]
fn roi_selection_picks_by_name_and_lists_the_names_on_a_miss() {
    let dir = tempfile::tempdir().unwrap();
    let path = save_sample(dir.path());
    let read = read_rtstruct(&path, &RoiSelection::Names(vec!["heart".into()])).unwrap();
    let names: Vec<&str> = read.stack.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["heart"]);
    assert!(
        read.skipped
            .iter()
            .all(|s| s.roi == "heart" || s.roi == "ROI 99")
    );

    let err = read_rtstruct(
        &path,
        &RoiSelection::Names(vec!["liver".into(), "lung".into()]),
    )
    .unwrap_err();
    match &err {
        DicomError::UnknownRoi {
            name, available, ..
        } => {
            assert_eq!(name, "lung");
            assert_eq!(available, &["liver", "empty", "heart"]);
        }
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("rs.dcm"), "{err}");

    // Selecting only an empty ROI leaves nothing: an error that still carries the skips.
    let err = read_rtstruct(&path, &RoiSelection::Names(vec!["empty".into()])).unwrap_err();
    match err {
        DicomError::Invalid { skipped, .. } => {
            assert_eq!(skipped.last().unwrap().reason, SkipReason::EmptyRoi)
        }
        other => panic!("{other:?}"),
    }
}

fn read_error(dir: &Path, object: InMemDicomObject) -> DicomError {
    let path = save(dir, "bad.dcm", object, uids::EXPLICIT_VR_LITTLE_ENDIAN);
    let err = read_rtstruct(&path, &RoiSelection::All).unwrap_err();
    assert!(err.to_string().contains("bad.dcm"), "{err}");
    err
}

fn malformed_message(err: DicomError) -> String {
    match err {
        DicomError::Malformed { place, problem, .. } => format!("{place}: {problem}"),
        other => panic!("expected Malformed, got {other:?}"),
    }
}

#[test]
fn malformed_structure_sets_are_errors_that_say_where() {
    let dir = tempfile::tempdir().unwrap();

    let mut object = sample();
    object.remove_element(tags::STRUCTURE_SET_ROI_SEQUENCE);
    let message = malformed_message(read_error(dir.path(), object));
    assert!(message.contains("Structure Set ROI Sequence"), "{message}");

    let mut object = sample();
    object.remove_element(tags::ROI_CONTOUR_SEQUENCE);
    let message = malformed_message(read_error(dir.path(), object));
    assert!(message.contains("ROI Contour Sequence"), "{message}");

    let odd = liver_only(vec![
        contour("CLOSED_PLANAR", &square(0.0, 0.0, 1.0, 0.0)),
        contour_raw(
            "CLOSED_PLANAR",
            ["0", "0", "0", "1", "0", "0", "1"]
                .map(String::from)
                .to_vec(),
            None,
        ),
    ]);
    let message = malformed_message(read_error(dir.path(), odd));
    assert!(message.contains("ROI \"liver\" contour 1"), "{message}");
    assert!(
        message.contains("7 numbers, not a multiple of 3"),
        "{message}"
    );

    let miscounted = liver_only(vec![contour_raw(
        "CLOSED_PLANAR",
        square(0.0, 0.0, 1.0, 0.0)
            .iter()
            .flatten()
            .map(|v| v.to_string())
            .collect(),
        Some(5),
    )]);
    let message = malformed_message(read_error(dir.path(), miscounted));
    assert!(message.contains("says 5"), "{message}");

    let not_numbers = liver_only(vec![contour_raw(
        "CLOSED_PLANAR",
        ["a", "b", "c"].map(String::from).to_vec(),
        None,
    )]);
    let message = malformed_message(read_error(dir.path(), not_numbers));
    assert!(message.contains("not numeric"), "{message}");

    let mut no_number = sample();
    no_number.put(sequence(
        tags::STRUCTURE_SET_ROI_SEQUENCE,
        vec![InMemDicomObject::from_element_iter([DataElement::new(
            tags::ROI_NAME,
            VR::LO,
            "nameless",
        )])],
    ));
    let message = malformed_message(read_error(dir.path(), no_number));
    assert!(message.contains("ROI Number"), "{message}");
}

#[test]
fn other_dicom_files_and_other_bytes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut ct = sample();
    ct.put(DataElement::new(tags::MODALITY, VR::CS, "CT"));
    ct.put(DataElement::new(
        tags::SOP_CLASS_UID,
        VR::UI,
        uids::CT_IMAGE_STORAGE,
    ));
    match read_error(dir.path(), ct) {
        DicomError::NotRtstruct {
            modality,
            sop_class,
            ..
        } => {
            assert_eq!(modality.as_deref(), Some("CT"));
            assert_eq!(sop_class.as_deref(), Some(uids::CT_IMAGE_STORAGE));
        }
        other => panic!("{other:?}"),
    }
    let mut wrong_modality = sample();
    wrong_modality.put(DataElement::new(tags::MODALITY, VR::CS, "RTPLAN"));
    assert!(matches!(
        read_error(dir.path(), wrong_modality),
        DicomError::NotRtstruct { .. }
    ));

    let json = dir.path().join("c.json");
    std::fs::write(&json, b"{\"format\": \"strata-contours/1\"}").unwrap();
    assert!(matches!(
        read_rtstruct(&json, &RoiSelection::All),
        Err(DicomError::NotDicom { .. })
    ));
    assert!(matches!(
        read_rtstruct(&dir.path().join("missing.dcm"), &RoiSelection::All),
        Err(DicomError::Io { .. })
    ));
}

#[test]
fn a_truncated_file_is_an_error_at_every_length() {
    let dir = tempfile::tempdir().unwrap();
    let path = save_sample(dir.path());
    let bytes = std::fs::read(&path).unwrap();
    // Every cut point shorter than the whole file: the reader must fail cleanly or (when the cut
    // falls between complete elements) read a consistent prefix, and never panic.
    for length in 0..bytes.len() {
        let outcome = parse_rtstruct(&bytes[..length], "cut", &RoiSelection::All);
        if let Ok(read) = outcome {
            assert!(read.stack.objects.len() <= 2);
        }
    }
    let cut = dir.path().join("cut.dcm");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(read_rtstruct(&cut, &RoiSelection::All).is_err());
}

/// A valid file to mutate: small, so that mutations hit structure rather than coordinates.
fn seed_bytes() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = save(
        dir.path(),
        "seed.dcm",
        sample(),
        uids::EXPLICIT_VR_LITTLE_ENDIAN,
    );
    std::fs::read(path).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5742_7a7a),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_bytes_with_a_dicom_preamble_never_panic(
        body in proptest::collection::vec(any::<u8>(), 0..512)
    ) {
        let mut bytes = vec![0u8; 128];
        bytes.extend_from_slice(b"DICM");
        bytes.extend_from_slice(&body);
        let _ = parse_rtstruct(&bytes, "random", &RoiSelection::All);
        let _ = parse_rtstruct(&body, "random", &RoiSelection::All);
    }

    #[test]
    fn mutated_structure_sets_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..4), 1..8)
    ) {
        let mut bytes = SEED.with(|seed| seed.clone());
        for (at, byte, kind) in edits {
            if bytes.is_empty() {
                break;
            }
            let i = at.index(bytes.len());
            match kind {
                0 => bytes[i] = byte,
                1 => bytes[i] ^= 1 << (byte % 8),
                2 => bytes.insert(i, byte),
                _ => { bytes.remove(i); }
            }
        }
        let _ = parse_rtstruct(&bytes, "mutated", &RoiSelection::All);
        let _ = parse_rtstruct(&bytes, "mutated", &RoiSelection::Names(vec!["liver".into()]));
    }
}

thread_local! {
    static SEED: Vec<u8> = seed_bytes();
}

/// Inputs fuzzing found (fuzz/regressions/rtstruct/, see the README there): each must be
/// refused with an error, promptly and without a large allocation.
#[test]
fn fuzz_regressions_are_refused() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/rtstruct");
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "dcm"))
        .collect();
    inputs.sort();
    assert!(inputs.len() >= 3, "{}", dir.display());
    for input in inputs {
        let err = read_rtstruct(&input, &RoiSelection::All).unwrap_err();
        let message = err.to_string();
        assert!(
            message.contains("declares") || message.contains("nest"),
            "{}: {message}",
            input.display()
        );
    }
    let seed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/rtstruct/sample.dcm");
    let read = read_rtstruct(&seed, &RoiSelection::All).unwrap();
    assert_eq!(read.stack.objects.len(), 2);
}
