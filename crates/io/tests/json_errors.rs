//! Every class of bad `strata-contours/1` input gets its typed error, with the object, slice,
//! contour (and point) it concerns and the line and column in the file.

use strata_core::{ContourProblem, Location};
use strata_io::{ReadError, ReadErrorKind, parse_contours_json, read_contours_json};

fn error(text: &str) -> ReadError {
    match parse_contours_json(text.as_bytes(), "input.json") {
        Ok(read) => panic!("expected an error, read {:?}", read.stack),
        Err(error) => error,
    }
}

/// A one-object document whose only slice has the given contours (JSON text).
fn with_contours(contours: &str) -> String {
    format!(
        "{{\"format\": \"strata-contours/1\", \"objects\": [\n{{\"name\": \"liver\", \"slices\": [\n{{\"z\": 1.5, \"contours\": [\n{contours}\n]}}]}}]}}"
    )
}

const TRIANGLE: &str = "[[0, 0], [4, 0], [0, 3]]";

fn at_contour(contour: usize) -> Location {
    Location::object(0, "liver")
        .with_slice(0, Some(1.5))
        .with_contour(contour)
}

#[test]
fn unreadable_empty_and_non_utf8_files() {
    let missing = read_contours_json("no/such/file.json".as_ref()).unwrap_err();
    assert!(matches!(missing.kind, ReadErrorKind::Io(_)));
    assert_eq!(missing.file.to_str(), Some("no/such/file.json"));

    for empty in ["", "  \n\t\n"] {
        let e = error(empty);
        assert!(matches!(e.kind, ReadErrorKind::Empty), "{e}");
        assert_eq!(e.line_column, None);
    }

    let mut bytes = b"{\"format\": \"strata-contours/1\",\n \"name\": \"li".to_vec();
    bytes.extend([0xC3, 0x28]); // an invalid two-byte sequence
    bytes.extend(b"ver\"}");
    let e = parse_contours_json(&bytes, "latin1.json").unwrap_err();
    assert!(
        matches!(e.kind, ReadErrorKind::NotUtf8 { offset: 44 }),
        "{:?}",
        e.kind
    );
    assert_eq!(e.line_column, Some((2, 13)));
}

#[test]
fn malformed_json_has_a_position() {
    let e = error("{\"format\": \"strata-contours/1\",\n \"objects\": [}");
    assert!(matches!(e.kind, ReadErrorKind::Syntax { .. }), "{e}");
    assert_eq!(e.line_column, Some((2, 14)));

    let cut = error("{\"format\": \"strata-contours/1\", \"objects\": [");
    assert!(matches!(cut.kind, ReadErrorKind::Syntax { .. }), "{cut}");

    let trailing = error(&(with_contours(TRIANGLE) + " ]"));
    assert!(
        matches!(trailing.kind, ReadErrorKind::Syntax { .. }),
        "{trailing}"
    );

    let not_an_object = error("[1, 2]");
    assert!(
        matches!(
            not_an_object.kind,
            ReadErrorKind::WrongType { field: None, .. }
        ),
        "{not_an_object}"
    );
}

#[test]
fn format_tag_missing_or_wrong() {
    let e = error("{\"objects\": []}");
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::MissingFormat {
                unknown_field: None
            }
        ),
        "{e}"
    );
    let geojson = error("{\"type\": \"FeatureCollection\", \"features\": []}");
    match &geojson.kind {
        ReadErrorKind::MissingFormat {
            unknown_field: Some(field),
        } => assert_eq!(field, "type"),
        other => panic!("{other:?}"),
    }
    let e = error("{\"format\": \"strata-contours/2\", \"objects\": []}");
    match &e.kind {
        ReadErrorKind::WrongFormat { found } => assert_eq!(found, "strata-contours/2"),
        other => panic!("{other:?}"),
    }
    assert_eq!(e.line_column, Some((1, 30)));
    let e = error("{\"format\": 1}");
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::WrongType {
                field: Some("format"),
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn missing_fields_name_the_field_and_place() {
    let e = error("{\"format\": \"strata-contours/1\"}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::MissingField {
            field: "objects",
            within: "the document"
        }
    ));
    let e = error("{\"format\": \"strata-contours/1\", \"objects\": [{\"slices\": []}]}");
    // The missing name is found at the end of the object; its empty slice list is found first.
    assert!(
        matches!(e.kind, ReadErrorKind::Invalid(ContourProblem::NoSlices)),
        "{e}"
    );
    let e = error(
        "{\"format\": \"strata-contours/1\", \"objects\": [{\"slices\": [{\"z\": 0, \"contours\": []}]}]}",
    );
    assert!(matches!(
        e.kind,
        ReadErrorKind::MissingField {
            field: "name",
            within: "the object"
        }
    ));
    assert_eq!(*e.location, Location::object(0, ""));
    let e = error("{\"format\": \"strata-contours/1\", \"objects\": [{\"name\": \"a\"}]}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::MissingField {
            field: "slices",
            ..
        }
    ));
    assert_eq!(*e.location, Location::object(0, "a"));
    let e = error(
        "{\"format\": \"strata-contours/1\", \"objects\": [{\"name\": \"a\", \"slices\": [{\"z\": 0}, {\"contours\": []}]}]}",
    );
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::MissingField {
                field: "contours",
                within: "the slice"
            }
        ),
        "{e}"
    );
    assert_eq!(
        *e.location,
        Location::object(0, "a").with_slice(0, Some(0.0))
    );
    let e = error(
        "{\"format\": \"strata-contours/1\", \"slices\": [{\"z\": 0, \"contours\": []}, {\"contours\": []}]}",
    );
    assert!(matches!(
        e.kind,
        ReadErrorKind::MissingField { field: "z", .. }
    ));
    assert_eq!(
        *e.location,
        Location::object(0, "input").with_slice(1, None)
    );
}

#[test]
fn unknown_duplicate_and_conflicting_fields() {
    let e =
        error("{\"format\": \"strata-contours/1\",\n\"slices\": [{\"z\": 0, \"contour\": []}]}");
    match &e.kind {
        ReadErrorKind::UnknownField {
            field,
            within: "the slice",
            ..
        } => assert_eq!(field, "contour"),
        other => panic!("{other:?}"),
    }
    assert_eq!(e.line_column, Some((2, 29)));
    assert!(e.to_string().contains("did you mean \"contours\"?"), "{e}");

    let e = error("{\"format\": \"strata-contours/1\", \"unit\": \"mm\", \"objects\": []}");
    assert!(
        matches!(&e.kind, ReadErrorKind::UnknownField { field, .. } if field == "unit"),
        "{e}"
    );

    let e = error(
        "{\"format\": \"strata-contours/1\", \"slices\": [{\"z\": 0, \"z\": 1, \"contours\": []}]}",
    );
    assert!(
        matches!(e.kind, ReadErrorKind::DuplicateField { field: "z" }),
        "{e}"
    );

    let e = error("{\"format\": \"strata-contours/1\", \"objects\": [], \"slices\": []}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::ConflictingFields {
            first: "objects",
            second: "slices"
        }
    ));
    let e = error("{\"format\": \"strata-contours/1\", \"name\": \"a\", \"objects\": []}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::ConflictingFields {
            first: "name",
            second: "objects"
        }
    ));
}

#[test]
fn wrong_types_name_the_field() {
    let e = error(
        "{\"format\": \"strata-contours/1\", \"slices\": [{\"z\": \"1.5\", \"contours\": []}]}",
    );
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::WrongType {
                field: Some("z"),
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        *e.location,
        Location::object(0, "input").with_slice(0, None)
    );
    let e = error(&with_contours("5"));
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::WrongType {
                field: Some("contours"),
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(*e.location, at_contour(0));
    let e = error("{\"format\": \"strata-contours/1\", \"objects\": [{\"name\": 7}]}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::WrongType {
            field: Some("name"),
            ..
        }
    ));
}

#[test]
fn points_must_be_pairs_of_numbers() {
    for (ring, detail) in [
        ("[[0, 0], [4, 0, 1], [0, 3]]", "it has 3 values"),
        ("[[0, 0], [4], [0, 3]]", "it has only one number"),
        ("[[0, 0], [], [0, 3]]", "it is empty"),
        ("[[0, 0], \"4, 0\", [0, 3]]", "invalid type: string"),
        ("[[0, 0], [4, null], [0, 3]]", "invalid type: null"),
        (
            "[[0, 0], {\"x\": 4, \"y\": 0}, [0, 3]]",
            "invalid type: map",
        ),
    ] {
        let e = error(&with_contours(ring));
        match &e.kind {
            ReadErrorKind::NotAPoint { detail: found } => {
                assert!(found.starts_with(detail), "{ring}: {found}")
            }
            other => panic!("{ring}: {other:?}"),
        }
        assert_eq!(*e.location, at_contour(0).with_point(1), "{ring}");
        assert_eq!(e.line_column.map(|(line, _)| line), Some(4), "{ring}");
    }
}

#[test]
fn non_finite_and_too_large_coordinates() {
    let e = error(&with_contours("[[0, 0], [4, 1e999], [0, 3]]"));
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::Invalid(ContourProblem::NonFinite { axis: "y", value })
                if value == f64::INFINITY
        ),
        "{e}"
    );
    assert_eq!(*e.location, at_contour(0).with_point(1));
    assert_eq!(e.line_column.map(|(line, _)| line), Some(4));

    let e = error(
        "{\"format\": \"strata-contours/1\", \"slices\": [{\"z\": -1e400, \"contours\": []}]}",
    );
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::Invalid(ContourProblem::NonFinite { axis: "z", value })
                if value == f64::NEG_INFINITY
        ),
        "{e}"
    );

    let e = error(&with_contours(&format!(
        "{TRIANGLE}, [[0, 0], [2e9, 0], [0, 3]]"
    )));
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::Invalid(ContourProblem::TooLarge { axis: "x", .. })
        ),
        "{e}"
    );
    assert_eq!(*e.location, at_contour(1).with_point(1));

    // The limit itself is allowed.
    parse_contours_json(
        with_contours("[[0, 0], [1e9, 0], [0, -1e9]]").as_bytes(),
        "edge.json",
    )
    .unwrap();
}

#[test]
fn degenerate_rings() {
    let e = error(&with_contours(&format!(
        "{TRIANGLE}, [[0, 0], [1, 1], [0, 0]]"
    )));
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::Invalid(ContourProblem::TooFewPoints { distinct: 2 })
        ),
        "{e}"
    );
    assert_eq!(*e.location, at_contour(1));

    let e = error(&with_contours("[[0, 0], [1, 2], [3, 6], [-1, -2]]"));
    assert!(
        matches!(e.kind, ReadErrorKind::Invalid(ContourProblem::Collinear)),
        "{e}"
    );
    assert_eq!(*e.location, at_contour(0));
    assert_eq!(e.line_column.map(|(line, _)| line), Some(4));
}

#[test]
fn z_must_strictly_increase() {
    let text = "{\"format\": \"strata-contours/1\", \"objects\": [{\"name\": \"a\", \"slices\": [\n{\"z\": 0, \"contours\": []},\n{\"z\": 2, \"contours\": []},\n{\"z\": 2, \"contours\": []}]}]}";
    let e = error(text);
    assert!(
        matches!(
            e.kind,
            ReadErrorKind::Invalid(ContourProblem::ZNotIncreasing {
                previous: 2.0,
                z: 2.0
            })
        ),
        "{e}"
    );
    assert_eq!(
        *e.location,
        Location::object(0, "a").with_slice(2, Some(2.0))
    );
    assert_eq!(e.line_column.map(|(line, _)| line), Some(4));
}

#[test]
fn object_rules() {
    let e = error("{\"format\": \"strata-contours/1\", \"objects\": []}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::Invalid(ContourProblem::NoObjects)
    ));

    let e = error(
        "{\"format\": \"strata-contours/1\", \"objects\": [{\"name\": \"a\", \"slices\": []}]}",
    );
    assert!(matches!(
        e.kind,
        ReadErrorKind::Invalid(ContourProblem::NoSlices)
    ));
    assert_eq!(*e.location, Location::object(0, "a"));

    let e = error("{\"format\": \"strata-contours/1\", \"slices\": []}");
    assert!(matches!(
        e.kind,
        ReadErrorKind::Invalid(ContourProblem::NoSlices)
    ));

    let one_slice = "[{\"z\": 0, \"contours\": []}]";
    let e = error(&format!(
        "{{\"format\": \"strata-contours/1\", \"objects\": [{{\"name\": \"a\", \"slices\": {one_slice}}}, {{\"name\": \"b\", \"slices\": {one_slice}}},\n{{\"name\": \"a\", \"slices\": {one_slice}}}]}}"
    ));
    assert!(matches!(
        e.kind,
        ReadErrorKind::Invalid(ContourProblem::DuplicateObjectName { first: 0 })
    ));
    assert_eq!(*e.location, Location::object(2, "a"));
    assert_eq!(e.line_column.map(|(line, _)| line), Some(2));

    let e = error(&format!(
        "{{\"format\": \"strata-contours/1\", \"objects\": [{{\"name\": \"\", \"slices\": {one_slice}}}]}}"
    ));
    assert!(matches!(e.kind, ReadErrorKind::EmptyObjectName));
}
