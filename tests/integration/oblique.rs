//! Oblique structures (issue: contours that shift, or do not overlap, between slices): the
//! generated families of tubes and trees come out as one solid of the right genus that meets
//! every invariant, a straight tilted cylinder is as smooth as its polygons allow away from its
//! caps, and stacks whose contours already overlap well are built exactly as without alignment.

use std::path::Path;

use rayon::prelude::*;

use strata::core::checks;
use strata::{Options, reconstruct};
use strata_tests::families;
use strata_tests::invariants::check_object;

fn with_diagnostics() -> Options {
    Options {
        keep_diagnostics: true,
        ..Options::default()
    }
}

#[test]
fn oblique_families_are_one_solid_of_the_right_genus_meeting_every_invariant() {
    for stack in families::oblique(11) {
        let result = reconstruct(&stack.stack, &with_diagnostics())
            .unwrap_or_else(|e| panic!("{}: {e}", stack.name));
        let object = &result.objects[0];
        let findings = check_object(&stack.stack.objects[0], object);
        assert!(findings.ok(), "{}: {}", stack.name, findings.summary());
        let mesh = &object.report.mesh;
        assert_eq!(
            mesh.components, stack.components,
            "{}: components",
            stack.name
        );
        assert_eq!(
            mesh.genus,
            Some(stack.genus as i64),
            "{}: genus",
            stack.name
        );
    }
}

#[test]
fn oblique_families_fall_apart_without_alignment() {
    // The thin tube whose slice spacing exceeds its diameter: consecutive contours do not
    // overlap, so without alignment it is a pile of separate pieces (the test that the families
    // really are oblique, and that alignment is what joins them).
    let thin = families::oblique(11)
        .into_iter()
        .find(|s| s.name.ends_with("-thin"))
        .expect("the thin tube");
    let mut options = Options::default();
    options.align.enabled = false;
    let result = reconstruct(&thin.stack, &options).expect("reconstructs");
    assert!(result.objects[0].report.mesh.components > 1);
}

#[test]
fn a_straight_tilted_cylinder_has_no_fold_sharper_than_150_degrees_away_from_its_caps() {
    for stack in families::oblique(11)
        .into_iter()
        .filter(|s| s.family == "tilted-tube")
    {
        let result = reconstruct(&stack.stack, &Options::default()).expect("reconstructs");
        let mesh = &result.objects[0].mesh;
        let slices = &stack.stack.objects[0].slices;
        let (bottom, top) = (slices[0].z, slices[slices.len() - 1].z);
        let on_a_cap = |v: u32| {
            let z = mesh.positions[v as usize].z;
            z == bottom || z == top
        };
        for e in checks::dihedral_angles(mesh) {
            if on_a_cap(e.edge[0]) || on_a_cap(e.edge[1]) {
                continue;
            }
            assert!(
                e.angle.to_degrees() >= 150.0,
                "{}: a fold of {:.2}° at {:?}",
                stack.name,
                e.angle.to_degrees(),
                e.edge.map(|v| mesh.positions[v as usize])
            );
        }
    }
}

fn fixture_meshes(path: &Path, options: &Options) -> Vec<strata::core::TriMesh> {
    let read = strata::io::read_contours_json(path).expect("a fixture");
    reconstruct(&read.stack, options)
        .expect("reconstructs")
        .objects
        .into_iter()
        .map(|o| o.mesh)
        .collect()
}

#[test]
fn fixtures_whose_contours_overlap_well_are_built_as_without_alignment() {
    // Every fixture but the two whose branches move apart between slices by a fifth of their
    // radius or more (torus, demo), which alignment changes on purpose.
    let changed = ["torus.json", "demo.json"];
    let mut off = Options::default();
    off.align.enabled = false;
    let mut compared = 0;
    for entry in std::fs::read_dir(strata_tests::fixtures_dir()).expect("fixtures/") {
        let path = entry.expect("an entry").path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_owned();
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let (with, without) = (
            fixture_meshes(&path, &Options::default()),
            fixture_meshes(&path, &off),
        );
        // (Not assert_eq!: the meshes would be printed.)
        if changed.contains(&name.as_str()) {
            assert!(with != without, "{name}: alignment no longer changes it");
        } else {
            assert!(with == without, "{name}: alignment changed it");
            compared += 1;
        }
    }
    assert!(compared >= 8, "{compared}");
}

#[test]
fn an_object_whose_aligned_layers_never_settle_is_built_without_alignment() {
    // Torture seeds (`cargo xtask torture --oblique`) of branching trees where a shifted
    // contour runs within rounding of its neighbour's and the aligned layers kept cutting each
    // other's segments: they used to fail with "splits did not settle". With the default
    // limit of 16 rounds their aligned layers settle; at 8 rounds they need the fallback.
    let options = Options {
        max_split_rounds: 8,
        ..with_diagnostics()
    };
    let mut dropped = 0;
    for seed in [1313, 2212, 2655] {
        let stack = families::oblique_case(seed);
        let result = reconstruct(&stack.stack, &options)
            .unwrap_or_else(|e| panic!("seed {seed} ({}): {e}", stack.name));
        let object = &result.objects[0];
        let findings = check_object(&stack.stack.objects[0], object);
        assert!(findings.ok(), "seed {seed}: {}", findings.summary());
        dropped += usize::from(object.report.alignment_dropped);
    }
    assert!(
        dropped > 0,
        "no seed needed the fallback any more: pick new ones"
    );
}

#[test]
fn no_fixture_folds_sharper_than_30_degrees_away_from_the_edges_its_input_forces() {
    let mut checked = 0;
    for entry in std::fs::read_dir(strata_tests::fixtures_dir()).expect("fixtures/") {
        let path = entry.expect("an entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let read = strata::io::read_contours_json(&path).expect("a fixture");
        let result = reconstruct(&read.stack, &Options::default()).expect("reconstructs");
        for object in &result.objects {
            let mesh = &object.report.mesh;
            assert_eq!(
                mesh.folds_below_30,
                0,
                "{}: {}: folds down to {:.2}°",
                path.display(),
                object.name,
                mesh.min_dihedral_unforced
            );
            checked += 1;
        }
    }
    assert!(checked >= 12, "only {checked} fixture objects");
}

#[test]
fn flipping_roof_edges_opens_the_folds_of_a_curved_tube() {
    // Without the flips (moving green points only) this tube had 10 fold edges, down to 2.92°,
    // where two needles lay side by side across the wrong diagonal.
    let stack = families::oblique(2027)
        .into_iter()
        .find(|s| s.name == "curved-tube/0")
        .expect("the family has a curved-tube/0");
    let result = reconstruct(&stack.stack, &Options::default()).expect("reconstructs");
    let mesh = &result.objects[0].report.mesh;
    assert_eq!(
        mesh.folds_below_30, 0,
        "folds down to {:.2}°",
        mesh.min_dihedral_unforced
    );
}

#[test]
fn no_generated_stack_folds_sharper_than_30_degrees() {
    // The 510 stacks of `cargo xtask shape`. Before green points were removed from folds and
    // thin regions lifted by distance where that folds less, 23 of them folded (88 edges, down
    // to 2.98°); before upper vertices were held within half an edge of a lower vertex, one
    // still did (a sliver region between two junctions, 15.24°: curved-tube/6 at seed 2027).
    let stacks: Vec<(String, families::FamilyStack)> = (2026..2036)
        .flat_map(|seed| {
            families::all(seed)
                .into_iter()
                .map(move |s| (format!("{}@{seed}", s.name), s))
        })
        .collect();
    assert_eq!(stacks.len(), 510);
    let folded: Vec<String> = stacks
        .par_iter()
        .filter_map(|(name, s)| {
            let result = reconstruct(&s.stack, &Options::default()).expect("reconstructs");
            let mesh = &result.objects[0].report.mesh;
            (mesh.folds_below_30 > 0).then(|| {
                format!(
                    "{name}: {} edges, {:.2}°",
                    mesh.folds_below_30, mesh.min_dihedral_unforced
                )
            })
        })
        .collect();
    assert!(folded.is_empty(), "folds: {folded:?}");
}

#[test]
fn a_hold_that_makes_the_surface_meet_itself_is_let_go_of() {
    // Generated stack 4 of the pipeline suite: held within half an edge, an upper vertex of an
    // aligned layer made four pairs of its triangles meet (its mesh vertex keeps its own
    // position). The exact check of the lifted layer finds it and the object is built again
    // with that hold let go of.
    // Progress counts each layer once although the object is built twice.
    let (stack, _) = strata_tests::generate::stack(4, 1, 1);
    let ticks = std::sync::Mutex::new(Vec::new());
    let result = strata::reconstruct_with_progress(&stack, &with_diagnostics(), &|p| {
        ticks.lock().expect("not poisoned").push(p)
    })
    .expect("reconstructs");
    let ticks = ticks.into_inner().expect("not poisoned");
    let total = ticks.first().map_or(0, |p| p.total);
    assert_eq!(ticks.len(), total, "ticks");
    assert!(ticks.iter().all(|p| p.done <= p.total), "{ticks:?}");
    let object = &result.objects[0];
    let holds = &object.report.holds;
    assert!(holds.released > 0 && holds.rebuilds > 0, "{holds:?}");
    assert!(holds.held > 0, "{holds:?}");
    let findings = check_object(&stack.objects[0], object);
    assert!(findings.ok(), "{}", findings.summary());
}
