//! Every shipped fixture reads cleanly, and every file in `fixtures/bad/` fails with exactly the
//! error kind it is named after.

use std::path::{Path, PathBuf};

use strata_core::{ContourProblem, ValidationLimits};
use strata_io::{ReadErrorKind, read_contours_json};

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn files(dir: &Path, extension: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("fixtures directory is readable")
        .map(|entry| entry.expect("directory entry is readable").path())
        .filter(|path| path.extension().is_some_and(|e| e == extension))
        .collect();
    files.sort();
    files
}

#[test]
fn every_fixture_reads() {
    let fixtures = files(&fixtures_dir(), "json");
    assert!(fixtures.len() >= 11, "{fixtures:?}");
    for path in fixtures {
        let read = read_contours_json(&path).unwrap_or_else(|e| panic!("{e}"));
        read.stack.validate(&ValidationLimits::default()).unwrap();
        // The generator writes no closing points, so the reader has nothing to repair.
        assert!(
            read.repairs.is_empty(),
            "{}: {:?}",
            path.display(),
            read.repairs
        );
        assert!(read.stack.vertex_count() > 0);
    }
}

/// The error class each bad fixture is named after.
fn expected(stem: &str, kind: &ReadErrorKind) -> bool {
    use ContourProblem as P;
    use ReadErrorKind as K;
    match stem {
        "empty" => matches!(kind, K::Empty),
        "not-utf8" => matches!(kind, K::NotUtf8 { .. }),
        "malformed-json" => matches!(kind, K::Syntax { .. }),
        "missing-format" => matches!(kind, K::MissingFormat { .. }),
        "wrong-format" => matches!(kind, K::WrongFormat { .. }),
        "missing-field" => matches!(kind, K::MissingField { field: "z", .. }),
        "unknown-field" => matches!(kind, K::UnknownField { field, .. } if field == "contour"),
        "duplicate-field" => matches!(kind, K::DuplicateField { field: "z" }),
        "conflicting-fields" => matches!(kind, K::ConflictingFields { .. }),
        "wrong-type" => matches!(
            kind,
            K::WrongType {
                field: Some("z"),
                ..
            }
        ),
        "not-a-point" => matches!(kind, K::NotAPoint { .. }),
        "empty-name" => matches!(kind, K::EmptyObjectName),
        "no-objects" => matches!(kind, K::Invalid(P::NoObjects)),
        "no-slices" => matches!(kind, K::Invalid(P::NoSlices)),
        "duplicate-name" => matches!(kind, K::Invalid(P::DuplicateObjectName { first: 0 })),
        "non-finite" => matches!(kind, K::Invalid(P::NonFinite { axis: "y", .. })),
        "too-large" => matches!(kind, K::Invalid(P::TooLarge { axis: "x", .. })),
        "z-not-increasing" => matches!(kind, K::Invalid(P::ZNotIncreasing { .. })),
        "too-few-points" => matches!(kind, K::Invalid(P::TooFewPoints { distinct: 2 })),
        "collinear" => matches!(kind, K::Invalid(P::Collinear)),
        other => panic!("fixtures/bad/{other}.json has no expected error class in this test"),
    }
}

#[test]
fn every_bad_fixture_fails_with_its_class() {
    let bad = files(&fixtures_dir().join("bad"), "json");
    assert_eq!(bad.len(), 20, "one file per error class: {bad:?}");
    let readme = std::fs::read_to_string(fixtures_dir().join("bad/README.md")).unwrap();
    for path in bad {
        let stem = path.file_stem().unwrap().to_str().unwrap();
        let error = read_contours_json(&path).expect_err(stem);
        assert!(
            expected(stem, &error.kind),
            "{stem}: {:?}\n{error}",
            error.kind
        );
        // The message names the file, and the README says what is wrong with it.
        assert!(error.to_string().starts_with(&path.display().to_string()));
        assert!(
            readme.contains(&format!("`{stem}.json`")),
            "{stem} not in README"
        );
    }
}
