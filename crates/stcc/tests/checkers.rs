//! The checkers catch what they claim to: each test breaks a valid triangulation in one way and
//! expects that exact violation.

mod common;

use common::{region, triangulate_checked};
use strata_core::Colour::{Blue as B, Red as R};
use strata_core::{ColouredPolygon, DVec2, RegionTriangle, RegionTriangulation, VertexColour};
use strata_stcc::check::{self, TilingTolerance, Violation};
use strata_stcc::{JunctionRule, triangulate_plain};

fn fig2a() -> ColouredPolygon {
    region(
        (
            &[(0.0, 0.0), (4.0, 0.0), (5.0, 3.0), (0.0, 4.0)],
            &[B, B, R, R],
        ),
        &[],
    )
}

fn fig3() -> ColouredPolygon {
    region(
        (
            &[(0.0, 0.0), (4.0, 0.0), (4.5, 3.5), (1.0, 3.0), (-2.0, 2.5)],
            &[B, R, B, B, B],
        ),
        &[],
    )
}

fn tiles(r: &ColouredPolygon, t: &RegionTriangulation) -> Result<(), Violation> {
    check::tiles_region(r, t, &TilingTolerance::default())
}

#[test]
fn constraint_3_catches_the_unrepaired_fig3() {
    let r = fig3();
    let (_, mut t2) = triangulate_checked(&r);
    // Undo 2c: D is the last vertex; merge its four triangles back into the two trapezoid pieces.
    let d = (t2.vertices.len() - 1) as u32;
    assert_eq!(t2.stats.steiner_repairs, 1);
    t2.triangles.retain(|t| !t.vertices.contains(&d));
    t2.vertices.pop();
    let at = |x: f64, y: f64| {
        t2.vertices
            .iter()
            .position(|v| v.position == DVec2::new(x, y))
            .expect("vertex") as u32
    };
    let (b, c, a) = (at(0.0, 0.0), at(4.0, 0.0), at(1.0, 3.0));
    let (m_ac, m_ab) = (at(2.5, 1.5), at(0.5, 1.5));
    // The diagonal was B–m_AC.
    t2.triangles.push(RegionTriangle {
        vertices: [b, c, m_ac],
        boundary: [Some(B), None, None],
    });
    t2.triangles.push(RegionTriangle {
        vertices: [b, m_ac, m_ab],
        boundary: [None; 3],
    });
    tiles(&r, &t2).expect("still a tiling");
    check::constraint_2(&r, &t2).expect("constraint 2 still holds");
    let Err(Violation::Constraint3 {
        mut edge,
        mut opposite,
    }) = check::constraint_3(&r, &t2, JunctionRule::NeitherColour)
    else {
        panic!("constraint 3 must fail without the repair");
    };
    edge.sort_unstable();
    opposite.sort_unstable();
    // The midline m_AC–m_AB with A and B (both blue) opposite.
    let sorted = |mut pair: [u32; 2]| {
        pair.sort_unstable();
        pair
    };
    assert_eq!((edge, opposite), (sorted([m_ac, m_ab]), sorted([a, b])));
}

#[test]
fn constraint_2_and_junction_fans_fail_on_t1() {
    let r = fig2a();
    let t1 = triangulate_plain(&r).expect("T1");
    check::check_plain(&r, &t1).expect("T1 is a valid plain triangulation");
    assert!(matches!(
        check::constraint_2(&r, &t1),
        Err(Violation::Constraint2 { .. })
    ));
    assert!(matches!(
        check::junction_fans(&r, &t1),
        Err(Violation::JunctionFan { .. })
    ));
}

#[test]
fn constraint_1_catches_steiner_points_on_the_boundary() {
    let r = fig2a();
    let (_, t2) = triangulate_checked(&r);
    let green = t2
        .vertices
        .iter()
        .position(|v| v.colour == VertexColour::Green)
        .expect("a Steiner point");
    let mut on_vertex = t2.clone();
    on_vertex.vertices[green].position = on_vertex.vertices[0].position;
    assert_eq!(
        check::constraint_1(&r, &on_vertex),
        Err(Violation::Constraint1 { index: green })
    );
    // An open fan: drop one triangle at the Steiner point.
    let mut open = t2.clone();
    let t = open
        .triangles
        .iter()
        .position(|t| t.vertices.contains(&(green as u32)))
        .expect("fan");
    open.triangles.remove(t);
    assert_eq!(
        check::constraint_1(&r, &open),
        Err(Violation::Constraint1 { index: green })
    );
}

#[test]
fn tiling_failures() {
    let r = fig2a();
    let (_, t2) = triangulate_checked(&r);

    let mut flipped = t2.clone();
    flipped.triangles[0].vertices.swap(1, 2);
    assert_eq!(
        tiles(&r, &flipped),
        Err(Violation::NotCounterClockwise { triangle: 0 })
    );

    let mut missing = t2.clone();
    missing.triangles.pop();
    assert!(matches!(
        tiles(&r, &missing),
        Err(Violation::EdgeUse { .. })
    ));

    let mut doubled = t2.clone();
    doubled.triangles.push(doubled.triangles[0]);
    assert!(matches!(
        tiles(&r, &doubled),
        Err(Violation::EdgeUse { .. })
    ));

    let mut tag = t2.clone();
    let (t, i) = (0..tag.triangles.len())
        .flat_map(|t| (0..3).map(move |i| (t, i)))
        .find(|&(t, i)| tag.triangles[t].boundary[i].is_some())
        .expect("a boundary edge");
    tag.triangles[t].boundary[i] = None;
    assert!(matches!(
        tiles(&r, &tag),
        Err(Violation::BoundaryTag { .. })
    ));

    // The Steiner point moved outside: its triangles overlap and one flips.
    let mut outside = t2.clone();
    let green = outside.vertices.len() - 1;
    outside.vertices[green].position = DVec2::new(10.0, 10.0);
    assert!(matches!(
        tiles(&r, &outside),
        Err(Violation::NotCounterClockwise { .. })
    ));

    let mut unused = t2.clone();
    unused.vertices.push(unused.vertices[green]);
    assert!(matches!(
        tiles(&r, &unused),
        Err(Violation::UnusedVertex { .. })
    ));

    let mut bad_index = t2.clone();
    bad_index.triangles[0].vertices[0] = 99;
    assert_eq!(
        tiles(&r, &bad_index),
        Err(Violation::BadIndex { triangle: 0 })
    );

    // The area comparison is redundant with the exact checks; exercise it with an impossible
    // tolerance.
    let strict = TilingTolerance {
        relative_area: -1.0,
    };
    assert!(matches!(
        check::tiles_region(&r, &t2, &strict),
        Err(Violation::Area { .. })
    ));

    // A triangulation of another region.
    let other = region(
        (
            &[(0.0, 0.0), (4.0, 0.0), (5.0, 3.5), (0.0, 4.0)],
            &[B, B, R, R],
        ),
        &[],
    );
    assert!(matches!(
        tiles(&other, &t2),
        Err(Violation::BoundaryVertex { index: 2, .. })
    ));
}

#[test]
fn vertex_contract_failures() {
    let r = fig2a();
    let (_, t2) = triangulate_checked(&r);
    let mut colour = t2.clone();
    colour.vertices[1].colour = VertexColour::Red;
    assert_eq!(
        check::vertex_colours(&r, &colour),
        Err(Violation::VertexColour {
            index: 1,
            expected: VertexColour::Blue,
            found: VertexColour::Red
        })
    );
    let mut place = t2.clone();
    place.vertices[1].upper = place.vertices[1].lower;
    assert_eq!(
        check::vertex_colours(&r, &place),
        Err(Violation::ContourPlace { index: 1 })
    );
}
