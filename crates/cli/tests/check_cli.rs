//! End to end: the real `strata` binary on shipped fixtures, checking exit codes and messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `strata` from the repository root, so that fixture paths read as in the README.
fn strata(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("the strata binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).expect("output is UTF-8")
}

#[test]
fn check_summarises_a_good_fixture() {
    let output = strata(&["check", "fixtures/y-branch.json"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    assert!(output.stderr.is_empty());
    insta::assert_snapshot!(text(&output.stdout));
}

#[test]
fn check_reports_each_object() {
    let output = strata(&["check", "fixtures/two-objects.json"]);
    assert_eq!(output.status.code(), Some(0));
    let stdout = text(&output.stdout);
    assert!(stdout.contains("  objects        2\n"), "{stdout}");
    for line in [
        "kidney-left       21        21       840  -50 to 50     min 5, median 5, max 5",
        "kidney-right      27        27      1080  -42 to 62     min 4, median 4, max 4",
    ] {
        assert!(stdout.contains(line), "{line:?} missing from\n{stdout}");
    }
    assert!(stdout.contains("slice spacing  min 4, median 4, max 5 mm"));
}

#[test]
fn check_lists_reader_repairs() {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("closed-rings.json");
    let ring = "[[0, 0], [4, 0], [0, 3], [0, 0]]";
    let slices: Vec<String> = (0..12)
        .map(|z| format!("{{\"z\": {z}, \"contours\": [{ring}]}}"))
        .collect();
    let json = format!(
        "{{\"format\": \"strata-contours/1\", \"name\": \"closed\", \"slices\": [{}]}}",
        slices.join(", ")
    );
    std::fs::write(&path, json).unwrap();
    let path = path.to_str().unwrap();
    let last = "    repaired: object \"closed\" (#0), slice 11 (z = 11), contour 0: dropped the repeated closing point";

    let output = strata(&["check", path]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    assert!(
        stdout.contains("rings repaired: 12, rejected: 0"),
        "{stdout}"
    );
    assert!(
        !stdout.contains(last),
        "only ten are listed by default:\n{stdout}"
    );
    assert!(stdout.contains("... and 2 more (--all-repairs lists them all)"));
    let all = text(&strata(&["check", "--all-repairs", path]).stdout);
    assert!(all.contains(last), "{all}");
}

#[test]
fn check_fails_with_status_1_on_every_bad_fixture() {
    let mut bad: Vec<PathBuf> = std::fs::read_dir(repo().join("fixtures/bad"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    bad.sort();
    assert!(bad.len() >= 20);
    for path in bad {
        let relative = format!(
            "fixtures/bad/{}",
            path.file_name().unwrap().to_str().unwrap()
        );
        let output = strata(&["check", &relative]);
        let stderr = text(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{relative}: {stderr}");
        assert!(output.stdout.is_empty(), "{relative}: nothing on stdout");
        assert!(
            stderr.starts_with(&format!("error: {relative}")),
            "{relative}: {stderr}"
        );
        assert!(stderr.contains("\n  help: "), "{relative}: {stderr}");
    }
}

#[test]
fn bad_input_messages_name_the_place_and_what_to_do() {
    let output = strata(&["check", "fixtures/bad/z-not-increasing.json"]);
    assert_eq!(output.status.code(), Some(1));
    assert_eq!(
        text(&output.stderr),
        "error: fixtures/bad/z-not-increasing.json:10:18: object \"liver\" (#0), slice 2 (z = 1): z = 1 does not increase from the previous slice's z = 2.5; slices must be sorted by strictly increasing z\n  help: sort each object's slices by z; put all contours of one z into one slice\n"
    );
    let output = strata(&["check", "fixtures/bad/collinear.json"]);
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains(
            "object \"liver\" (#0), slice 1 (z = 2.5), contour 0: all points of the contour lie on one straight line"
        ),
        "{stderr}"
    );
}

#[test]
fn missing_files_and_bad_command_lines_are_bad_input() {
    let output = strata(&["check", "fixtures/no-such-file.json"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(text(&output.stderr).contains("fixtures/no-such-file.json: cannot read the file"));
    assert_eq!(strata(&[]).status.code(), Some(1));
    assert_eq!(strata(&["check"]).status.code(), Some(1));
    assert_eq!(strata(&["frobnicate"]).status.code(), Some(1));
}

#[test]
fn help_has_an_example() {
    for args in [&["--help"][..], &["check", "--help"]] {
        let output = strata(args);
        assert_eq!(output.status.code(), Some(0));
        let help = text(&output.stdout);
        assert!(help.contains("Example"), "{help}");
        assert!(
            help.contains("\n  strata check fixtures/y-branch.json"),
            "{help}"
        );
    }
}

#[test]
#[cfg_attr(
    not(debug_assertions),
    ignore = "the debug-panic command exists only in debug builds"
)]
fn internal_errors_exit_with_status_2_and_ask_for_a_report() {
    let output = strata(&["debug-panic"]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = text(&output.stderr);
    assert!(stderr.starts_with("strata: internal error: "), "{stderr}");
    assert!(stderr.contains("This is a bug in strata"), "{stderr}");
    assert!(stderr.contains("/issues"), "{stderr}");
}
