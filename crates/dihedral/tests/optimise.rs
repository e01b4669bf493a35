//! The optimiser on the crate's Strata-like sample meshes: what it must guarantee, what it must
//! refuse, and what it must achieve.

mod common;

use std::f64::consts::PI;

use common::{contour_edges, mesh_hash, optimise_checking_every_pass};
use strata_core::checks::samples::{cuboid, torus};
use strata_core::checks::{check_mesh, edge_uses};
use strata_core::{DVec3, TriMesh, VertexClass};
use strata_dihedral::samples::{self, fixtures};
use strata_dihedral::{
    DihedralStats, OptimiseError, OptimiseOptions, Optimiser, measure, optimise,
};

/// The paper's figure: the mean dihedral angle of 3095 edges rose by 6.791177°.
const PAPER_GAIN_DEG: f64 = 6.791177;

fn fixture(name: &str) -> TriMesh {
    fixtures()
        .into_iter()
        .find(|(n, _)| *n == name)
        .map(|(_, m)| m)
        .expect("a named fixture")
}

#[test]
fn every_fixture_keeps_the_invariants_after_every_pass() {
    for (name, mut mesh) in fixtures() {
        let passes = optimise_checking_every_pass(&mut mesh, &OptimiseOptions::default());
        assert!(
            passes.iter().map(Vec::len).sum::<usize>() > 0,
            "{name}: nothing improved"
        );
    }
}

#[test]
fn staircase_and_torus_fixtures_beat_the_paper() {
    for name in ["staircase ellipsoid", "staircase torus", "noisy torus"] {
        let (report, _) = measure(&fixture(name), &OptimiseOptions::default()).expect("valid");
        assert!(
            report.after.min_deg > report.before.min_deg,
            "{name}: min {} -> {}",
            report.before.min_deg,
            report.after.min_deg
        );
        assert!(
            report.worst_10pct_gain_deg() > PAPER_GAIN_DEG,
            "{name}:\n{report}"
        );
        // Also when the worst 10 % are counted over as many edges as before.
        assert!(
            report.worst_same_count_gain_deg() > PAPER_GAIN_DEG,
            "{name}:\n{report}"
        );
        assert!(!report.unlocked);
        // The solid barely changes.
        let dv = (report.volume_after - report.volume_before).abs() / report.volume_before;
        assert!(dv < 0.01, "{name}: volume changed by {dv}");
    }
}

#[test]
fn the_minimum_never_falls_on_any_fixture() {
    for (name, mesh) in fixtures() {
        let (report, out) = measure(&mesh, &OptimiseOptions::default()).expect("valid");
        // The report's figures are the core checks' angles.
        assert_eq!(report.before, DihedralStats::of_mesh(&mesh), "{name}");
        assert_eq!(report.after, DihedralStats::of_mesh(&out), "{name}");
        assert!(report.after.min_deg >= report.before.min_deg, "{name}");
        assert_eq!(report.steiner_added, report.edges_improved);
        assert_eq!(report.passes, report.per_pass.len());
        assert!(report.passes <= OptimiseOptions::default().max_passes);
    }
}

#[test]
fn steiner_points_lie_on_the_papers_segment() {
    let mut mesh = fixture("tent");
    let options = OptimiseOptions::default();
    let mut optimiser = Optimiser::new(&mut mesh, &options).expect("valid");
    let pass = optimiser.run_pass();
    let p = |v: u32| optimiser.mesh().positions[v as usize];
    assert!(!pass.moves.is_empty());
    for m in &pass.moves {
        assert!(options.schedule.contains(&m.t));
        let pc = (p(m.edge[0]) + p(m.edge[1])) * 0.5;
        let pd = (p(m.opposite[0]) + p(m.opposite[1])) * 0.5;
        let pk = p(m.steiner);
        assert_eq!(pk, pc * m.t + pd * (1.0 - m.t));
        // Larger t is closer to the removed edge's midpoint.
        assert!(pk.distance(pc) <= pd.distance(pc) * (1.0 - m.t) * (1.0 + 1e-12));
        assert_eq!(
            optimiser.mesh().classes[m.steiner as usize],
            VertexClass::Optimiser
        );
    }
}

#[test]
fn contour_edges_are_locked_unless_asked_otherwise() {
    let mesh = fixture("staircase torus");
    let contours = contour_edges(&mesh);
    assert!(!contours.is_empty());
    let (locked, out) = measure(&mesh, &OptimiseOptions::default()).expect("valid");
    assert!(!locked.unlocked);
    assert!(
        locked.per_pass[0].edges_locked > 0,
        "some sharp edges are contour edges"
    );
    let edges = edge_uses(&out);
    assert!(
        contours
            .iter()
            .all(|e| edges.binary_search_by(|u| u.edge.cmp(e)).is_ok())
    );

    let free = OptimiseOptions {
        lock_contours: false,
        ..OptimiseOptions::default()
    };
    let (unlocked, out) = measure(&mesh, &free).expect("valid");
    assert!(unlocked.unlocked);
    assert!(unlocked.to_string().contains("UNLOCKED"));
    assert_eq!(unlocked.per_pass[0].edges_locked, 0);
    let edges = edge_uses(&out);
    let removed = contours
        .iter()
        .filter(|e| edges.binary_search_by(|u| u.edge.cmp(e)).is_err())
        .count();
    assert!(removed > 0, "unlocked, some contour edge should be split");
    // Still a valid solid, and no vertex moved.
    assert!(check_mesh(&out).is_valid_solid());
    assert_eq!(&out.positions[..mesh.vertex_count()], &mesh.positions[..]);
}

#[test]
fn edges_between_slices_are_not_locked() {
    // A wall edge joins contour vertices of two slices: no contour runs along it.
    let mut mesh = cuboid(DVec3::ZERO, DVec3::new(1.0, 1.0, 0.05));
    // A thin slab: the long side faces meet the top and bottom at 90°, all contour vertices.
    let options = OptimiseOptions {
        target_angle: PI * 0.75,
        ..OptimiseOptions::default()
    };
    let optimiser = Optimiser::new(&mut mesh, &options).expect("valid");
    let mut optimiser = optimiser;
    let stats = optimiser.run_pass().stats;
    // 12 box edges are below 135°: the 8 horizontal ones are contour edges (same z), the 4
    // vertical ones join two slices and may be tried.
    assert_eq!(stats.edges_below_target, 12);
    assert_eq!(stats.edges_locked, 8);
    assert_eq!(stats.edges_tried, 4);
}

#[test]
fn the_same_mesh_gives_the_same_mesh() {
    let options = OptimiseOptions::default();
    for (name, mesh) in fixtures() {
        let (_, a) = measure(&mesh, &options).expect("valid");
        let (_, b) = measure(&mesh, &options).expect("valid");
        let in_thread = {
            let mesh = mesh.clone();
            let options = options.clone();
            std::thread::spawn(move || measure(&mesh, &options).expect("valid").1)
                .join()
                .expect("no panic")
        };
        assert_eq!(mesh_hash(&a), mesh_hash(&b), "{name}");
        assert_eq!(mesh_hash(&a), mesh_hash(&in_thread), "{name}");
        assert_eq!(a, b, "{name}");
    }
}

#[test]
fn report_figures_are_stable() {
    let mut lines = Vec::new();
    for (name, mesh) in fixtures() {
        let (r, _) = measure(&mesh, &OptimiseOptions::default()).expect("valid");
        lines.push(format!(
            "{name}: edges {} -> {}, min {:.1} -> {:.1}, worst 10% {:.1} -> {:.1}, mean {:.1} -> {:.1}, steiner {}",
            r.before.edges,
            r.after.edges,
            r.before.min_deg,
            r.after.min_deg,
            r.before.mean_worst_10pct_deg,
            r.after.mean_worst_10pct_deg,
            r.before.mean_deg,
            r.after.mean_deg,
            r.steiner_added
        ));
    }
    insta::assert_snapshot!(lines.join("\n"));
}

#[test]
fn bad_meshes_are_refused_and_left_alone() {
    let cube = cuboid(DVec3::ZERO, DVec3::ONE);
    let options = OptimiseOptions::default();
    let refuse = |mut mesh: TriMesh| {
        let copy = mesh.clone();
        let err = optimise(&mut mesh, &options).expect_err("refused");
        assert_eq!(
            mesh_hash(&mesh),
            mesh_hash(&copy),
            "an error must leave the mesh unchanged"
        );
        err
    };

    let mut holed = cube.clone();
    holed.triangles.pop();
    assert!(matches!(
        refuse(holed),
        OptimiseError::NotClosed {
            boundary_edges: 3,
            ..
        }
    ));

    let mut fin = cube.clone();
    let extra = fin.push_vertex(DVec3::new(0.5, -1.0, 0.5), VertexClass::Steiner);
    fin.triangles.push([0, 1, extra]);
    fin.triangles.push([1, 0, extra]);
    assert!(matches!(
        refuse(fin),
        OptimiseError::NonManifold {
            edges: 1,
            first: [0, 1]
        }
    ));

    let mut flipped = cube.clone();
    flipped.triangles[3].swap(0, 1);
    assert!(matches!(
        refuse(flipped),
        OptimiseError::NotOriented { edges: 3, .. }
    ));

    let mut classes = cube.clone();
    classes.classes.pop();
    assert!(matches!(
        refuse(classes),
        OptimiseError::ClassCount {
            positions: 8,
            classes: 7
        }
    ));

    let mut out_of_range = cube.clone();
    out_of_range.triangles[5][1] = 99;
    assert!(matches!(
        refuse(out_of_range),
        OptimiseError::VertexOutOfRange {
            triangle: 5,
            vertex: 99,
            vertices: 8
        }
    ));

    let mut repeated = cube.clone();
    repeated.triangles[2] = [1, 1, 2];
    assert!(matches!(
        refuse(repeated),
        OptimiseError::RepeatedVertex { triangle: 2 }
    ));

    let mut nan = cube.clone();
    nan.positions[4].y = f64::NAN;
    assert!(matches!(
        refuse(nan),
        OptimiseError::NonFinite { vertex: 4 }
    ));

    for bad in [
        OptimiseOptions {
            target_angle: 0.0,
            ..OptimiseOptions::default()
        },
        OptimiseOptions {
            target_angle: 4.0,
            ..OptimiseOptions::default()
        },
        OptimiseOptions {
            schedule: vec![],
            ..OptimiseOptions::default()
        },
        OptimiseOptions {
            schedule: vec![0.5, 1.0],
            ..OptimiseOptions::default()
        },
        OptimiseOptions {
            min_gain: -1.0,
            ..OptimiseOptions::default()
        },
    ] {
        let mut mesh = cube.clone();
        assert!(matches!(
            optimise(&mut mesh, &bad),
            Err(OptimiseError::InvalidOption { .. })
        ));
        assert_eq!(mesh, cube);
    }
}

#[test]
fn flat_and_box_meshes_need_nothing() {
    // A cube's edges are 90° and locked (contour vertices at equal z) or vertical; a torus of
    // Steiner vertices with 24 × 12 quads is smooth (every angle above 120°).
    let mut smooth = torus(3.0, 1.0, 48, 24);
    let report = optimise(&mut smooth, &OptimiseOptions::default()).expect("valid");
    assert_eq!(report.steiner_added, 0);
    assert_eq!(report.passes, 1);
    assert_eq!(smooth, torus(3.0, 1.0, 48, 24));
    // An empty mesh is trivially closed.
    let report = optimise(&mut TriMesh::default(), &OptimiseOptions::default()).expect("valid");
    assert_eq!(report.before.edges, 0);
}

#[test]
fn more_passes_never_lose_ground() {
    let mesh = samples::noisy_icosphere(2, 1.0, 0.6, 3);
    let mut previous = None;
    for passes in 1..=4 {
        let options = OptimiseOptions {
            max_passes: passes,
            ..OptimiseOptions::default()
        };
        let (report, _) = measure(&mesh, &options).expect("valid");
        if let Some(min) = previous {
            assert!(report.after.min_deg >= min);
        }
        previous = Some(report.after.min_deg);
    }
}

/// Is `p` inside the tetrahedron `t` (barycentric, floating point: a test helper only)?
fn in_tetrahedron(p: DVec3, [a, b, c, d]: [DVec3; 4]) -> bool {
    let vol = |p: DVec3, q: DVec3, r: DVec3, s: DVec3| (q - p).dot((r - p).cross(s - p));
    let whole = vol(a, b, c, d);
    [
        vol(p, b, c, d),
        vol(a, p, c, d),
        vol(a, b, p, d),
        vol(a, b, c, p),
    ]
    .iter()
    .all(|&v| v * whole > 0.0)
}

#[test]
fn a_move_never_swallows_or_cuts_another_part_of_the_mesh() {
    let options = OptimiseOptions::default();
    let base = fixture("tent");
    let (_, _) = measure(&base, &options).expect("valid");
    let mut first = base.clone();
    let moves = Optimiser::new(&mut first, &options)
        .expect("valid")
        .run_pass()
        .moves;
    let m = moves[0];
    let p = |v: u32| first.positions[v as usize];
    let swept = [p(m.edge[0]), p(m.edge[1]), p(m.opposite[0]), p(m.steiner)];
    let centre = swept.iter().copied().sum::<DVec3>() / 4.0;
    let scale = swept[0].distance(swept[1]).min(swept[2].distance(swept[3])) * 1e-3;

    for (what, radius) in [("swallowed", scale), ("cut", 50.0 * scale)] {
        // A separate little sphere in the region the move sweeps: wholly inside it (only the
        // swallowed-vertex test can see it), or big enough to poke through the new triangles.
        let mut sphere = samples::icosphere(1, radius);
        sphere.positions.iter_mut().for_each(|q| *q += centre);
        let mut mesh = base.clone();
        mesh.append(&sphere);
        let passes = optimise_checking_every_pass(&mut mesh, &options);
        let again = passes[0].iter().find(|o| o.edge == m.edge);
        if let Some(o) = again {
            let q = |v: u32| mesh.positions[v as usize];
            let swept2 = [q(o.edge[0]), q(o.edge[1]), q(o.opposite[0]), q(o.steiner)];
            let swept3 = [q(o.edge[0]), q(o.edge[1]), q(o.opposite[1]), q(o.steiner)];
            assert!(
                !in_tetrahedron(centre, swept2) && !in_tetrahedron(centre, swept3),
                "{what}: the move still sweeps over the sphere"
            );
        }
        assert!(check_mesh(&mesh).components == 2, "{what}");
        let _ = first.positions.len();
        assert_ne!(
            again.map(|o| o.t),
            Some(m.t),
            "{what}: the same candidate was accepted"
        );
    }
}

/// A closed thin triangular prism from `from` to `to`, `width` across.
fn needle(from: DVec3, to: DVec3, width: f64) -> TriMesh {
    let d = (to - from).normalize();
    let u = d.any_orthonormal_vector();
    let v = d.cross(u);
    let ring = |c: DVec3| {
        [0.0f64, 1.0, 2.0].map(|k| {
            let a = k * std::f64::consts::TAU / 3.0;
            c + (u * a.cos() + v * a.sin()) * width
        })
    };
    let mut mesh = TriMesh::default();
    for p in ring(from).into_iter().chain(ring(to)) {
        mesh.push_vertex(p, VertexClass::Steiner);
    }
    mesh.triangles = vec![[0, 2, 1], [3, 4, 5]];
    for k in 0..3 {
        let (a, b) = (k, (k + 1) % 3);
        mesh.triangles.push([a, b, b + 3]);
        mesh.triangles.push([a, b + 3, a + 3]);
    }
    if strata_core::checks::signed_volume(&mesh) < 0.0 {
        mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    mesh
}

#[test]
fn a_move_never_pushes_the_surface_through_a_triangle() {
    let options = OptimiseOptions::default();
    let base = fixture("tent");
    let mut first = base.clone();
    let moves = Optimiser::new(&mut first, &options)
        .expect("valid")
        .run_pass()
        .moves;
    let p = |v: u32| first.positions[v as usize];
    // A needle parallel to a removed edge through its swept region: it never meets the old
    // faces (it is parallel to both), its vertices lie outside the tetrahedron i j a b, and
    // only the triangle–triangle test can see it cross the new faces.
    let mut planted = 0;
    for m in moves.iter().take(40) {
        let (pi, pj) = (p(m.edge[0]), p(m.edge[1]));
        let tet = [pi, pj, p(m.opposite[0]), p(m.opposite[1])];
        let centre = (pi + pj + p(m.opposite[0]) + p(m.steiner)) / 4.0;
        let d = pj - pi;
        let width = d.length() * 1e-4;
        let Some(stick) = [0.6, 0.8, 1.0, 1.5]
            .into_iter()
            .map(|s| needle(centre - d * s, centre + d * s, width))
            .find(|n| {
                let mut mesh = base.clone();
                mesh.append(n);
                n.positions.iter().all(|&q| !in_tetrahedron(q, tet))
                    && strata_dihedral::self_intersections(&mesh).is_empty()
            })
        else {
            continue;
        };
        planted += 1;
        let mut mesh = base.clone();
        mesh.append(&stick);
        let passes = optimise_checking_every_pass(&mut mesh, &options);
        assert!(
            passes[0].iter().all(|o| o.edge != m.edge || o.t != m.t),
            "the same candidate was accepted through the needle"
        );
    }
    assert!(planted >= 2, "only {planted} needles could be planted");
}
