//! Minimal stacks that once broke an invariant, kept so that they never do again:
//! `fixtures/regressions/*.json` (shrunk by `cargo xtask torture`, named after what they
//! expose) and the fuzzers' `fuzz/regressions/{json,pipeline}/` inputs.
//!
//! Every fixture runs under flat and tent caps, with and without the optimiser, and must pass.
//! A fixture of a bug that is still open is listed in `strata_tests::known::OPEN_BUGS` and has
//! its own `#[ignore]`d test naming the issue; when the bug is fixed, drop it from the list and
//! the `#[ignore]`.

use std::path::{Path, PathBuf};

use strata::Caps;
use strata_tests::case::{self, Config, Outcome};
use strata_tests::known::OPEN_BUGS;
use strata_tests::{regressions_dir, repo_root};

fn files_in(dir: &Path, extension: Option<&str>) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .filter(|p| extension.is_none_or(|x| p.extension().is_some_and(|e| e == x)))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

fn configs() -> Vec<Config> {
    let mut out = Vec::new();
    for caps in [Caps::Flat, Caps::Tent] {
        for optimise in [false, true] {
            out.push(Config {
                caps,
                optimise,
                threads: None,
            });
        }
    }
    out
}

/// The failures of one regression fixture, one line each (empty when it passes everywhere).
fn failures_of(name: &str) -> Vec<String> {
    let path = regressions_dir().join(name);
    let stack = strata::io::read_contours_json(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .stack;
    configs()
        .into_iter()
        .filter_map(|config| {
            let outcome = case::run(&stack, &config);
            outcome.is_failure().then(|| {
                format!(
                    "{name} ({config:?}): {}\n{}",
                    outcome.class(),
                    outcome.details()
                )
            })
        })
        .collect()
}

fn assert_passes(name: &str) {
    let failures = failures_of(name);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fixed_regressions_stay_fixed() {
    for path in files_in(&regressions_dir(), Some("json")) {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_owned();
        if !OPEN_BUGS.iter().any(|bug| bug.fixture == name) {
            assert_passes(&name);
        }
    }
}

#[test]
fn open_regressions_each_have_a_fixture() {
    let mut fixtures: Vec<&str> = OPEN_BUGS.iter().map(|bug| bug.fixture).collect();
    fixtures.dedup();
    for fixture in fixtures {
        assert!(regressions_dir().join(fixture).is_file(), "{fixture}");
        // The fixture still shows a failure it is kept for (else the bug is fixed: close it).
        let failures = failures_of(fixture);
        assert!(
            OPEN_BUGS
                .iter()
                .filter(|bug| bug.fixture == fixture)
                .any(|bug| failures.iter().any(|f| f.contains(bug.class))),
            "{fixture} no longer fails as its open bugs say: {failures:?}"
        );
    }
}

#[test]
fn fuzz_regressions_replay_cleanly() {
    let fuzz = repo_root().join("fuzz").join("regressions");
    for path in files_in(&fuzz.join("pipeline"), None) {
        let bytes = std::fs::read(&path).expect("readable regression");
        if let Some((stack, config)) = strata_tests::decode::stack_from_bytes(&bytes) {
            let outcome = case::run(&stack, &config);
            assert!(
                !outcome.is_failure(),
                "{}: {}\n{}",
                path.display(),
                outcome.class(),
                outcome.details()
            );
            assert_ne!(outcome, Outcome::Hang);
        }
    }
    for path in files_in(&fuzz.join("json"), None) {
        let bytes = std::fs::read(&path).expect("readable regression");
        if let Ok(read) = strata::io::parse_contours_json(&bytes, "regression") {
            let text = strata::io::contours_to_json(&read.stack).expect("writable");
            let again = strata::io::parse_contours_json(text.as_bytes(), "regression")
                .expect("the writer's output reads back");
            assert_eq!(again.stack, read.stack, "{}", path.display());
        }
    }
}

// One test per open bug (see strata_tests::known::OPEN_BUGS and docs/QUALITY.md, "Torture
// suite"). Each runs its fixture under every configuration and asserts that it passes.

/// Fixed: single-coloured single-triangle regions now get a green incentre, so the roof is a tent.
#[test]
fn lone_triangle_slice_has_a_flat_roof_and_zero_volume() {
    assert_passes("lone-triangle-slice-has-a-flat-roof-and-zero-volume.json");
}

/// Fixed: the wedges of the vertical edge between two pinches get a midpoint each.
#[test]
fn pinched_contour_leaves_an_edge_with_four_triangles() {
    assert_passes("pinched-contour-leaves-an-edge-with-four-triangles.json");
}

/// Fixed: normalisation routes a segment through a vertex of its slice within two grid steps
/// of it, so the sliver (one step wide) vanishes by the even-odd rule before any layer sees it.
#[test]
fn sliver_triangle_snaps_into_a_self_touching_contour() {
    assert_passes("sliver-triangle-snaps-into-a-self-touching-contour.json");
}

/// Fixed: the sliver lay along an edge of the other contour of its slice, leaving near-spikes
/// whose two edges stay within two grid steps of each other for millions of steps from the tip,
/// where the neighbouring slice crossed both; normalisation now routes a near-spike's longer edge
/// through the shorter one's end, which removes it.
#[test]
fn sliver_tip_on_another_contour_snaps_into_a_self_touching_contour() {
    assert_passes("sliver-tip-on-another-contour-snaps-into-a-self-touching-contour.json");
}

/// Fixed: a sliver lying along an edge both slices share crosses it at a very small angle, so the
/// shared edge (the upper slice's, a fraction of a grid step off the rounded crossings) crossed
/// both of the sliver's pieces leaving a crossing about a hundred steps away, where they are less
/// than a step apart. The layer now also routes the other slice through the ends of the segments
/// a snapping conflict involves, not only through vertices near where the conflict was seen.
#[test]
fn sliver_along_a_shared_edge_crossed_at_a_shallow_angle_snaps_into_a_self_touching_contour() {
    assert_passes(
        "sliver-along-a-shared-edge-crossed-at-a-shallow-angle-snaps-into-a-self-touching-contour.json",
    );
}

/// Fixed: the tip of an upper sliver lies a fiftieth of a grid step from a nearly collinear lower
/// edge that ends at the sliver's other end, and the conflict was seen fifteen steps from the
/// tip; routing through the ends of the involved segments routes that edge through the tip.
#[test]
fn sliver_tip_within_a_grid_step_of_a_nearly_collinear_edge_snaps_into_a_self_touching_contour() {
    assert_passes(
        "sliver-tip-within-a-grid-step-of-a-nearly-collinear-edge-snaps-into-a-self-touching-contour.json",
    );
}

/// Fixed: split points are shared by segments two neighbouring slices have in common, so no
/// rounding-wide sliver appears between identical slices.
#[test]
fn steiner_point_not_exact_at_1e6_offset() {
    assert_passes("steiner-point-not-exact-at-1e6-offset.json");
}

/// Fixed: an object 0.06 wide at a 10^6 offset had a grid step of 2 ulps, so a Steiner point a
/// quarter of a step off the grid rounded and flipped a triangle; the grid's floor is now
/// 32 ulps there (`strata_overlay::choose_grid`).
#[test]
fn steiner_point_rounds_in_a_tiny_object_far_from_the_origin() {
    assert_passes("steiner-point-rounds-in-a-tiny-object-far-from-the-origin.json");
}

/// Fixed: the rounding-wide region is a lens (one Blue and one Red chain), lifted as a zipper
/// between its chains, with no Steiner point to place.
#[test]
fn vertex_on_edge_midpoint_at_1e6_offset_leaves_no_room_for_a_steiner_point() {
    assert_passes("vertex-on-edge-midpoint-at-1e6-offset-leaves-no-room-for-a-steiner-point.json");
}

/// Fixed (torture seed 3011244): at a 10^7 offset a Steiner point 5e-11 from a wall's rung
/// rounded onto the rung's vertical and flattened a wall triangle (an ulp there is 1.9e-9); a
/// point that is no grid point now tries the other double around its exact translation.
#[test]
fn steiner_point_an_ulp_from_a_wall_collapses_onto_it_at_1e7() {
    assert_passes("steiner-point-an-ulp-from-a-wall-collapses-onto-it-at-1e7.json");
}

/// Fixed (torture seed 3061265): split points travelled up and down four slices for 10 rounds
/// before the layers agreed; the default limit was 8 rounds and is now 16.
#[test]
fn split_points_travel_up_and_down_the_stack_for_ten_rounds() {
    assert_passes("split-points-travel-up-and-down-the-stack-for-ten-rounds.json");
}

/// Fixed (torture seed 3012160): spade's cap refinement placed a Steiner point outside a
/// self-crossing contour's region and kept the faces beyond its edge; a refined cap whose
/// boundary is not the region's, edge for edge, is now triangulated plainly.
#[test]
fn refined_flat_cap_over_a_self_crossing_contour_is_not_watertight() {
    assert_passes("refined-flat-cap-over-a-self-crossing-contour-is-not-watertight.json");
}

/// Fixed (torture seeds 3000427, 3008561): a lens whose zipper had a rung along an edge both
/// slices' contours run along stood in that edge's wall plane with the other diagonal; such a
/// lens is now left to STCC.
#[test]
fn lens_zipper_wall_meets_a_neighbouring_wall() {
    assert_passes("lens-zipper-wall-meets-a-neighbouring-wall.json");
}

/// Fixed in the checker (torture seed 3001660): a thin roof triangle along a part's hull edge
/// had its centroid, moved back, just outside the hull and was counted to no part; it now goes
/// to the nearest part.
#[test]
fn aligned_layer_roof_leaves_part_of_its_shadow_uncovered() {
    assert_passes("aligned-layer-roof-leaves-part-of-its-shadow-uncovered.json");
}

/// Fixed (torture seeds 3019277, 3041619, 3052596, 3063391): two contours touching at a
/// corner in both slices keep one mesh vertex each there, and the aligned frame held one ring's
/// upper vertex on the lower corner and left the other's where the shift puts it. The roof
/// tiled its shadow all the same, but the checker took every copy at a held position as held;
/// it now tells the copies apart by their contour edges. (The aligned frame now holds both
/// copies together, see below.)
#[test]
fn aligned_frame_holds_one_of_two_touching_vertices() {
    assert_passes("aligned-frame-holds-one-of-two-touching-vertices.json");
}

/// Fixed (torture seed 3062123): two squares touching at a corner in both slices; the aligned
/// frame held one ring's upper vertex at the corner on the lower corner and left the other's
/// where the shift puts it, so the corner became two points and the roofs self-intersected.
/// Upper vertices at one position now move together or not at all.
#[test]
fn aligned_frame_splits_the_corner_two_contours_touch_at() {
    assert_passes("aligned-frame-splits-the-corner-two-contours-touch-at.json");
}

/// Fixed (torture seed 3056917): the same within one ring that touches itself at a vertex:
/// one of its two vertices there was held on a lower vertex, the other not, and the roof missed
/// its shadow.
#[test]
fn aligned_frame_splits_the_point_a_contour_touches_itself_at() {
    assert_passes("aligned-frame-splits-the-point-a-contour-touches-itself-at.json");
}

/// Fixed (torture seed 3006285) with the aligned frame's holding rule: two triangles of a slice
/// pinched at a vertex, an edge of each on one line through it, under tent caps.
#[test]
fn collinear_edges_through_a_pinch_snap_into_a_self_touching_contour_with_tent_caps() {
    assert_passes(
        "collinear-edges-through-a-pinch-snap-into-a-self-touching-contour-with-tent-caps.json",
    );
}

/// Fixed (torture seed 3040086): a star-shaped contour 0.05 across at a UTM offset crossing
/// itself, on a grid held at the floor exact arithmetic needs at coordinates near 1e7 (64 ulps),
/// where snapping pulled two of its pieces onto one grid point; such an object is built again
/// on a grid twice as coarse, up to four times (this one: 8 times as coarse).
#[test]
fn tiny_self_crossing_contour_at_a_utm_offset_snaps_into_a_self_touching_contour() {
    assert_passes(
        "tiny-self-crossing-contour-at-a-utm-offset-snaps-into-a-self-touching-contour.json",
    );
}

/// Fixed (torture seed 3047414): a triangle under a quadrilateral, a lower apex 16 grid steps
/// from an upper pinch, where snap rounding made the upper contour touch itself and rerouting
/// could not separate it; such an object is overlaid again on a grid twice as coarse.
#[test]
fn triangle_under_a_quad_snaps_into_a_self_touching_upper_contour() {
    assert_passes("triangle-under-a-quad-snaps-into-a-self-touching-upper-contour.json");
}

/// Fixed (torture seed 3013372): a closed wall cut into rows at a point where another contour
/// touches it left that point's vertical edge whole in the junction triangle of the other
/// contour's region and cut in the wall; such loops keep their plain zipper.
#[test]
fn closed_wall_cut_into_rows_where_another_contour_touches_it() {
    assert_passes("closed-wall-cut-into-rows-where-another-contour-touches-it.json");
}

/// Fixed (torture seed 3048934): a closed wall's row points were placed on the line to an upper
/// vertex the aligned overlay holds, in space, so the wall leaned in the aligned frame and its
/// shadows no longer cancelled; they now lie on the edge's line in that frame, sheared back.
#[test]
fn closed_wall_rows_follow_the_aligned_frame_past_a_held_vertex() {
    assert_passes("closed-wall-rows-follow-the-aligned-frame-past-a-held-vertex.json");
}
