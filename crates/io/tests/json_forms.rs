//! Both document forms read into the same model; closing points are dropped and reported; the
//! writer round-trips every valid stack bit for bit.

use proptest::prelude::*;
use strata_core::{
    ContourObject, ContourProblem, ContourStack, DVec2, Location, Ring, Slice, ValidationLimits,
};
use strata_io::{ReaderRepairKind, contours_to_json, parse_contours_json};

const OBJECTS_FORM: &str = r#"{
  "format": "strata-contours/1",
  "units": "mm",
  "objects": [
    { "name": "liver",
      "slices": [
        { "z": 0.0, "contours": [ [[10.0, 4.5], [12.0, 4.5], [11.0, 7.0]] ] },
        { "z": 2.5, "contours": [ [[10, 4], [12, 4], [11, 7], [10, 4]], [[20, 0], [22, 0], [21, -3]] ] },
        { "contours": [], "z": 5 }
      ] },
    { "slices": [ { "z": -1, "contours": [ [[0, 0], [1, 0], [0, 1]] ] } ], "name": "spleen" }
  ]
}"#;

#[test]
fn objects_form() {
    let read = parse_contours_json(OBJECTS_FORM.as_bytes(), "plan.json").unwrap();
    let stack = &read.stack;
    assert_eq!(stack.units.as_deref(), Some("mm"));
    let names: Vec<&str> = stack.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["liver", "spleen"]);
    let liver = &stack.objects[0];
    let zs: Vec<f64> = liver.slices.iter().map(|s| s.z).collect();
    assert_eq!(zs, [0.0, 2.5, 5.0]);
    assert_eq!(liver.slices[1].rings.len(), 2);
    // The repeated closing point is gone, and reported with its place.
    assert_eq!(
        liver.slices[1].rings[0].points,
        [
            DVec2::new(10.0, 4.0),
            DVec2::new(12.0, 4.0),
            DVec2::new(11.0, 7.0)
        ]
    );
    assert!(liver.slices[2].rings.is_empty());
    assert_eq!(read.repairs.len(), 1);
    assert_eq!(read.repairs[0].kind, ReaderRepairKind::DroppedClosingPoint);
    assert_eq!(
        read.repairs[0].location,
        Location::object(0, "liver")
            .with_slice(1, Some(2.5))
            .with_contour(0)
    );
    assert_eq!(
        read.repairs[0].to_string(),
        "object \"liver\" (#0), slice 1 (z = 2.5), contour 0: dropped the repeated closing point (contours close implicitly)"
    );
    stack.validate(&ValidationLimits::default()).unwrap();
}

#[test]
fn slices_shorthand_is_named_by_field_or_file_stem() {
    let body = r#""slices": [ { "z": 1, "contours": [ [[0, 0], [1, 0], [0, 1], [0, 0]] ] } ]"#;
    let unnamed = format!("{{\"format\": \"strata-contours/1\", {body}}}");
    let read = parse_contours_json(unnamed.as_bytes(), "data/aorta.json").unwrap();
    assert_eq!(read.stack.objects.len(), 1);
    assert_eq!(read.stack.objects[0].name, "aorta");
    assert_eq!(read.stack.units, None);
    assert_eq!(read.stack.objects[0].slices[0].rings[0].points.len(), 3);

    // A name after the slices still names the object and its repairs.
    let named = format!("{{\"format\": \"strata-contours/1\", {body}, \"name\": \"vessel\"}}");
    let read = parse_contours_json(named.as_bytes(), "data/aorta.json").unwrap();
    assert_eq!(read.stack.objects[0].name, "vessel");
    assert_eq!(
        read.repairs[0].location.object,
        Some((0, "vessel".to_owned()))
    );
}

#[test]
fn a_byte_order_mark_is_ignored() {
    let text = format!("\u{feff}{OBJECTS_FORM}");
    parse_contours_json(text.as_bytes(), "bom.json").unwrap();
}

#[test]
fn objects_and_shorthand_give_the_same_model() {
    let shorthand = r#"{"format": "strata-contours/1", "name": "liver", "units": "mm",
        "slices": [{"z": 0.0, "contours": [[[10.0, 4.5], [12.0, 4.5], [11.0, 7.0]]]}]}"#;
    let objects = r#"{"format": "strata-contours/1", "units": "mm", "objects": [{"name": "liver",
        "slices": [{"z": 0.0, "contours": [[[10.0, 4.5], [12.0, 4.5], [11.0, 7.0]]]}]}]}"#;
    assert_eq!(
        parse_contours_json(shorthand.as_bytes(), "a.json")
            .unwrap()
            .stack,
        parse_contours_json(objects.as_bytes(), "b.json")
            .unwrap()
            .stack
    );
}

#[test]
fn the_writer_refuses_non_finite_numbers() {
    let stack = ContourStack {
        units: None,
        objects: vec![ContourObject {
            name: "a".into(),
            slices: vec![Slice {
                z: f64::NAN,
                rings: vec![],
            }],
        }],
    };
    let error = contours_to_json(&stack).unwrap_err();
    assert!(matches!(
        error.problem,
        ContourProblem::NonFinite { axis: "z", .. }
    ));
    assert_eq!(error.location.slice.map(|(index, _)| index), Some(0));
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6..1e6f64,
        (-1000i32..1000).prop_map(f64::from),
        Just(-0.0),
        Just(1e-300),
    ]
}

fn ring() -> impl Strategy<Value = Ring> {
    prop::collection::vec((finite(), finite()), 3..8)
        .prop_map(|points| Ring::new(points.into_iter().map(|(x, y)| DVec2::new(x, y)).collect()))
}

fn stack() -> impl Strategy<Value = ContourStack> {
    let slices = prop::collection::vec(prop::collection::vec(ring(), 0..3), 1..4);
    let objects = prop::collection::vec(slices, 1..3);
    (objects, prop::option::of("[a-z]{1,3}")).prop_map(|(objects, units)| ContourStack {
        units,
        objects: objects
            .into_iter()
            .enumerate()
            .map(|(i, slices)| ContourObject {
                name: format!("object \"{i}\" é"),
                slices: slices
                    .into_iter()
                    .enumerate()
                    .map(|(k, rings)| Slice {
                        z: k as f64 * 0.1 - 3.0,
                        rings,
                    })
                    .collect(),
            })
            .collect(),
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5747_a7a5),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Writing and reading back gives the same stack, bit for bit, for every stack the reader
    /// would accept (and the same verdict otherwise).
    #[test]
    fn write_then_read_round_trips(stack in stack()) {
        let text = contours_to_json(&stack).unwrap();
        let closes = stack.objects.iter().flat_map(|o| &o.slices).flat_map(|s| &s.rings)
            .any(|r| r.points.first() == r.points.last());
        prop_assume!(!closes);
        match (parse_contours_json(text.as_bytes(), "round.json"), stack.validate(&ValidationLimits::default())) {
            (Ok(read), Ok(())) => {
                prop_assert!(read.repairs.is_empty());
                prop_assert_eq!(read.stack.objects.len(), stack.objects.len());
                for (a, b) in read.stack.objects.iter().zip(&stack.objects) {
                    prop_assert_eq!(&a.name, &b.name);
                    for (sa, sb) in a.slices.iter().zip(&b.slices) {
                        prop_assert_eq!(sa.z.to_bits(), sb.z.to_bits());
                        for (ra, rb) in sa.rings.iter().zip(&sb.rings) {
                            let bits = |r: &Ring| r.points.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect::<Vec<_>>();
                            prop_assert_eq!(bits(ra), bits(rb));
                        }
                    }
                }
                prop_assert_eq!(read.stack, stack);
            }
            (Err(read), Err(valid)) => prop_assert_eq!(*read.location, *valid.location),
            (read, valid) => prop_assert!(false, "reader {:?} but validate {:?}", read.err().map(|e| e.to_string()), valid),
        }
    }
}
