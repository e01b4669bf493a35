//! How errors read to a person: file, line:column, object, slice, contour, what is wrong, and
//! what to do.

use strata_io::parse_contours_json;

fn message(text: &str) -> String {
    match parse_contours_json(text.as_bytes(), "plans/patient-7.json") {
        Ok(_) => panic!("expected an error"),
        Err(error) => error.to_string(),
    }
}

const HEADER: &str = "{\n  \"format\": \"strata-contours/1\",\n  \"objects\": [\n    {\n      \"name\": \"liver\",\n      \"slices\": [\n";

#[test]
fn z_not_increasing() {
    let text = format!(
        "{HEADER}        {{ \"z\": 0.0, \"contours\": [] }},\n        {{ \"z\": 3.0, \"contours\": [] }},\n        {{ \"z\": 2.5, \"contours\": [] }}\n      ]\n    }}\n  ]\n}}\n"
    );
    insta::assert_snapshot!(message(&text));
}

#[test]
fn collinear_contour() {
    let text = format!(
        "{HEADER}        {{ \"z\": 0.0, \"contours\": [\n          [[0, 0], [4, 0], [0, 3]],\n          [[1, 1], [2, 2], [3, 3]]\n        ] }}\n      ]\n    }}\n  ]\n}}\n"
    );
    insta::assert_snapshot!(message(&text));
}

#[test]
fn typo_in_a_field() {
    let text =
        format!("{HEADER}        {{ \"z\": 0.0, \"contour\": [] }}\n      ]\n    }}\n  ]\n}}\n");
    insta::assert_snapshot!(message(&text));
}

#[test]
fn point_with_three_numbers() {
    let text = format!(
        "{HEADER}        {{ \"z\": 0.0, \"contours\": [ [[0, 0], [4, 0, 1], [0, 3]] ] }}\n      ]\n    }}\n  ]\n}}\n"
    );
    insta::assert_snapshot!(message(&text));
}

#[test]
fn overflowing_coordinate() {
    let text = format!(
        "{HEADER}        {{ \"z\": 0.0, \"contours\": [ [[0, 0], [4, 1e999], [0, 3]] ] }}\n      ]\n    }}\n  ]\n}}\n"
    );
    insta::assert_snapshot!(message(&text));
}

#[test]
fn not_a_strata_file() {
    insta::assert_snapshot!(message(
        "{\"type\": \"FeatureCollection\", \"features\": []}"
    ));
}
