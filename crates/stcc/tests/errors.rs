//! Bad regions give typed errors, never panics; whatever is accepted passes every check.

mod common;

use common::region;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestRng, TestRunner};
use strata_core::Colour::{self, Blue as B, Red as R};
use strata_core::{ColouredPolygon, DVec2};
use strata_stcc::{StccError, StccOptions, check, triangulate_plain, triangulate_region};

fn t2(r: &ColouredPolygon) -> Result<strata_core::RegionTriangulation, StccError> {
    triangulate_region(r, &StccOptions::default())
}

const SQUARE: [(f64, f64); 4] = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)];

#[test]
fn crossing_boundary_edges() {
    let r = region(
        (
            &[(0.0, 0.0), (4.0, 4.0), (4.0, 0.0), (0.0, 4.0)],
            &[B, B, R, R],
        ),
        &[],
    );
    assert!(matches!(t2(&r), Err(StccError::CrossingBoundary { .. })));
    let r = region(
        (&SQUARE, &[B; 4]),
        &[(&[(1.0, 1.0), (1.0, 6.0), (3.0, 3.0)], &[R; 3])],
    );
    assert!(matches!(t2(&r), Err(StccError::CrossingBoundary { .. })));
}

#[test]
fn wrong_orientation() {
    let mut cw = SQUARE;
    cw.reverse();
    let r = region((&cw, &[B; 4]), &[]);
    assert!(matches!(t2(&r), Err(StccError::WrongOrientation { .. })));
    // A hole given counter-clockwise.
    let r = region(
        (&SQUARE, &[B; 4]),
        &[(&[(1.0, 1.0), (3.0, 1.0), (2.0, 3.0)], &[R; 3])],
    );
    assert!(matches!(t2(&r), Err(StccError::WrongOrientation { .. })));
    // A hole outside the outer ring.
    let r = region(
        (&SQUARE, &[B; 4]),
        &[(&[(5.0, 1.0), (6.0, 3.0), (7.0, 1.0)], &[R; 3])],
    );
    assert!(matches!(t2(&r), Err(StccError::WrongOrientation { .. })));
}

#[test]
fn overlapping_and_touching_edges() {
    // A zero-width spike: the edge (4,0)–(6,0) is used twice.
    let r = region(
        (
            &[
                (0.0, 0.0),
                (4.0, 0.0),
                (6.0, 0.0),
                (4.0, 0.0),
                (4.0, 4.0),
                (0.0, 4.0),
            ],
            &[B; 6],
        ),
        &[],
    );
    assert!(matches!(
        t2(&r),
        Err(StccError::DuplicateBoundaryEdge { .. } | StccError::VertexOnBoundaryEdge { .. })
    ));
    // A hole vertex in the middle of an outer edge (the overlay splits such edges; stcc refuses).
    let r = region(
        (&SQUARE, &[B; 4]),
        &[(&[(2.0, 0.0), (1.0, 1.0), (3.0, 1.0)], &[R; 3])],
    );
    assert!(matches!(
        t2(&r),
        Err(StccError::VertexOnBoundaryEdge { .. })
    ));
}

#[test]
fn degenerate_input() {
    let line = region((&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)], &[B; 3]), &[]);
    assert!(matches!(
        t2(&line),
        Err(StccError::DegenerateRegion | StccError::WrongOrientation { .. })
    ));
    let two = region((&[(0.0, 0.0), (1.0, 1.0)], &[B; 2]), &[]);
    assert_eq!(
        t2(&two),
        Err(StccError::TooFewVertices { ring: 0, count: 2 })
    );
    let repeated = region(
        (&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 1.0)], &[B; 4]),
        &[],
    );
    assert!(matches!(
        t2(&repeated),
        Err(StccError::ZeroLengthEdge {
            ring: 0,
            vertex: 1,
            ..
        })
    ));
    let mut mismatched = region((&SQUARE, &[B; 4]), &[]);
    mismatched.outer.edges.pop();
    assert!(matches!(
        t2(&mismatched),
        Err(StccError::EdgeCountMismatch { .. })
    ));
    for bad in [f64::NAN, f64::INFINITY, 1e300, 1e-300] {
        let r = region((&[(0.0, 0.0), (bad, 0.0), (0.0, 1.0)], &[B; 3]), &[]);
        assert!(
            matches!(
                t2(&r),
                Err(StccError::InvalidCoordinate {
                    ring: 0,
                    vertex: 1,
                    ..
                })
            ),
            "{bad}"
        );
    }
}

/// Random rings on a tiny integer grid (so that crossings, overlaps, repeated points and
/// collinear runs are common): triangulation either fails with a typed error or passes every
/// check. Nothing panics.
#[test]
fn garbage_in_typed_errors_or_valid_output() {
    let config = Config {
        cases: 2000,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(7),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]));
    let ring = || proptest::collection::vec(((0i32..5), (0i32..5), any::<bool>()), 3..9);
    let accepted = std::cell::Cell::new(0);
    runner
        .run(
            &(ring(), proptest::collection::vec(ring(), 0..2)),
            |(outer, holes)| {
                let to_ring = |k: u32, r: &Vec<(i32, i32, bool)>| {
                    let points: Vec<DVec2> = r
                        .iter()
                        .map(|&(x, y, _)| DVec2::new(f64::from(x), f64::from(y)))
                        .collect();
                    let colours: Vec<Colour> =
                        r.iter().map(|&(_, _, c)| if c { B } else { R }).collect();
                    common::ring(k, &points, &colours)
                };
                let region = ColouredPolygon {
                    outer: to_ring(0, &outer),
                    holes: holes
                        .iter()
                        .enumerate()
                        .map(|(k, h)| to_ring(k as u32 + 1, h))
                        .collect(),
                };
                if let Ok(t1) = triangulate_plain(&region) {
                    check::check_plain(&region, &t1)
                        .map_err(|v| TestCaseError::fail(format!("T1: {v}")))?;
                }
                if let Ok(t2) = t2(&region) {
                    check::check_all(&region, &t2, Default::default())
                        .map_err(|v| TestCaseError::fail(format!("T2: {v}")))?;
                    accepted.set(accepted.get() + 1);
                }
                Ok(())
            },
        )
        .unwrap_or_else(|e| panic!("{e}"));
    println!("accepted {} of 2000 random rings", accepted.get());
    assert!(accepted.get() > 100);
}
