//! docs/FORMATS.md stays true: its JSON examples read, and its table of error classes lists
//! every file in fixtures/bad/.

use std::path::Path;

use strata_io::parse_contours_json;

fn formats_md() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/FORMATS.md");
    std::fs::read_to_string(path).expect("docs/FORMATS.md exists")
}

#[test]
fn json_examples_read() {
    let doc = formats_md();
    let blocks: Vec<&str> = doc
        .split("```json\n")
        .skip(1)
        .map(|rest| rest.split("```").next().unwrap_or_default())
        // The report example (`strata-report/1`) is not contour input.
        .filter(|block| !block.contains("\"strata-report/1\""))
        .collect();
    assert!(blocks.len() >= 2, "expected the two form examples");
    for block in blocks {
        let read = parse_contours_json(block.as_bytes(), "docs/example.json")
            .unwrap_or_else(|e| panic!("{e}\n{block}"));
        assert!(read.stack.vertex_count() >= 3);
    }
}

#[test]
fn every_bad_fixture_is_documented() {
    let doc = formats_md();
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/bad");
    for entry in std::fs::read_dir(bad).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".json") {
            assert!(
                doc.contains(&format!("`{name}`")),
                "{name} missing from FORMATS.md"
            );
        }
    }
}
