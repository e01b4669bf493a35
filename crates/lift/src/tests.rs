//! Lift tests on hand-made overlays and triangulations: the real pipeline's stages are tested in
//! their own crates and end to end in `tests/`; here the inputs are small enough to build by hand,
//! so every mesh invariant can be asserted on known shapes.

use strata_core::checks::check_mesh;
use strata_core::{
    BoundaryEdge, BoundaryVertex, Colour, ColouredPolygon, ColouredRing, ContourPoint, DVec2,
    LayerOverlay, RegionTriangle, RegionTriangulation, RegionVertex, SegmentRef, SplitPoint,
    TriMesh, VertexColour, WallPiece, orient2d,
};

use super::*;

fn p(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// A ring of a normalised slice with its splits, to derive contour places from.
struct SliceRing {
    points: Vec<DVec2>,
    splits: Vec<DVec2>,
}

impl SliceRing {
    fn place(&self, q: DVec2) -> Option<ContourPoint> {
        if let Some(i) = self.points.iter().position(|&v| v == q) {
            return Some(ContourPoint::Vertex {
                ring: 0,
                vertex: i as u32,
            });
        }
        let n = self.points.len();
        (0..n)
            .find(|&i| on_segment(self.points[i], self.points[(i + 1) % n], q))
            .map(|i| {
                ContourPoint::OnSegment(SegmentRef {
                    ring: 0,
                    segment: i as u32,
                })
            })
    }

    fn split_points(&self) -> Vec<SplitPoint> {
        self.splits
            .iter()
            .map(|&q| SplitPoint {
                segment: match self.place(q) {
                    Some(ContourPoint::OnSegment(s)) => s,
                    other => panic!("split {q} is not inside a segment: {other:?}"),
                },
                position: q,
            })
            .collect()
    }
}

fn on_segment(a: DVec2, b: DVec2, q: DVec2) -> bool {
    orient2d(a, b, q) == 0.0 && (q - a).dot(b - a) > 0.0 && (q - b).dot(a - b) > 0.0
}

fn boundary_vertex(q: DVec2, lower: &SliceRing, upper: &SliceRing) -> BoundaryVertex {
    BoundaryVertex {
        position: q,
        lower: lower.place(q),
        upper: upper.place(q),
    }
}

/// A one-ring coloured polygon from its vertices and the colour of each edge.
fn region(
    points: &[DVec2],
    colours: &[Colour],
    lower: &SliceRing,
    upper: &SliceRing,
) -> ColouredPolygon {
    let vertices: Vec<BoundaryVertex> = points
        .iter()
        .map(|&q| boundary_vertex(q, lower, upper))
        .collect();
    let edges = colours
        .iter()
        .map(|&colour| BoundaryEdge {
            colour,
            segment: SegmentRef {
                ring: 0,
                segment: 0,
            },
        })
        .collect();
    ColouredPolygon {
        outer: ColouredRing { vertices, edges },
        holes: vec![],
    }
}

fn colour_of(ring: &ColouredRing, i: usize) -> VertexColour {
    match ring.colours_at(i) {
        (Colour::Blue, Colour::Blue) => VertexColour::Blue,
        (Colour::Red, Colour::Red) => VertexColour::Red,
        _ => VertexColour::Junction,
    }
}

/// A valid STCC triangulation of a star-shaped one-ring region: a fan from one green point in
/// its kernel. Every internal edge has the green end (constraint 2) and there are no green–green
/// edges (constraint 3 holds vacuously).
fn star(poly: &ColouredPolygon, centre: DVec2) -> RegionTriangulation {
    let ring = &poly.outer;
    let n = ring.vertices.len();
    let mut vertices: Vec<RegionVertex> = (0..n)
        .map(|i| RegionVertex {
            position: ring.vertices[i].position,
            colour: colour_of(ring, i),
            lower: ring.vertices[i].lower,
            upper: ring.vertices[i].upper,
        })
        .collect();
    vertices.push(RegionVertex {
        position: centre,
        colour: VertexColour::Green,
        lower: None,
        upper: None,
    });
    let triangles = (0..n)
        .map(|i| {
            let j = (i + 1) % n;
            assert!(orient2d(ring.vertices[i].position, ring.vertices[j].position, centre) > 0.0);
            RegionTriangle {
                vertices: [i as u32, j as u32, n as u32],
                boundary: [Some(ring.edges[i].colour), None, None],
            }
        })
        .collect();
    RegionTriangulation {
        vertices,
        triangles,
        stats: Default::default(),
    }
}

/// Plain ear-clipping triangulation of a convex ring (collinear points allowed) for flat caps.
fn cap(points: &[DVec2], places: impl Fn(DVec2) -> Option<ContourPoint>) -> RegionTriangulation {
    let vertices: Vec<RegionVertex> = points
        .iter()
        .map(|&q| RegionVertex {
            position: q,
            colour: VertexColour::Blue,
            lower: places(q),
            upper: None,
        })
        .collect();
    let mut left: Vec<u32> = (0..points.len() as u32).collect();
    let mut triangles = Vec::new();
    while left.len() > 3 {
        let k = left.len();
        // An ear whose removal leaves a polygon that is not all on one line.
        let ear = (0..k)
            .find(|&i| {
                let (a, b, c) = (left[(i + k - 1) % k], left[i], left[(i + 1) % k]);
                let rest: Vec<DVec2> = left
                    .iter()
                    .filter(|&&v| v != b)
                    .map(|&v| points[v as usize])
                    .collect();
                orient2d(points[a as usize], points[b as usize], points[c as usize]) > 0.0
                    && rest.iter().any(|&q| orient2d(rest[0], rest[1], q) != 0.0)
            })
            .expect("a convex ring has an ear");
        let (a, b, c) = (left[(ear + k - 1) % k], left[ear], left[(ear + 1) % k]);
        triangles.push(RegionTriangle {
            vertices: [a, b, c],
            boundary: [None; 3],
        });
        left.remove(ear);
    }
    triangles.push(RegionTriangle {
        vertices: [left[0], left[1], left[2]],
        boundary: [None; 3],
    });
    RegionTriangulation {
        vertices,
        triangles,
        stats: Default::default(),
    }
}

fn refined(ring: &SliceRing) -> Vec<DVec2> {
    // The ring's points with its splits inserted in order along each segment.
    let n = ring.points.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (ring.points[i], ring.points[(i + 1) % n]);
        out.push(a);
        let mut inside: Vec<DVec2> = ring
            .splits
            .iter()
            .copied()
            .filter(|&q| on_segment(a, b, q))
            .collect();
        inside.sort_by(|x, y| (*x - a).length().total_cmp(&(*y - a).length()));
        out.extend(inside);
    }
    out
}

/// Assembles bottom cap, one layer and top cap for a two-slice object.
fn two_slice_mesh(
    lower: &SliceRing,
    upper: &SliceRing,
    overlay: &LayerOverlay,
    falling: &[RegionTriangulation],
    rising: &[RegionTriangulation],
) -> TriMesh {
    let regions = (falling, rising);
    two_slice_mesh_with(lower, upper, overlay, regions, &LiftOptions::default())
}

/// [`two_slice_mesh`] with these lift options.
fn two_slice_mesh_with(
    lower: &SliceRing,
    upper: &SliceRing,
    overlay: &LayerOverlay,
    (falling, rising): (&[RegionTriangulation], &[RegionTriangulation]),
    options: &LiftOptions,
) -> TriMesh {
    let spec = LayerSpec {
        z_lower: 0.0,
        z_upper: 1.0,
        lower_slice: Some(0),
        upper_slice: Some(1),
    };
    let layer = lift_layer(
        &spec,
        overlay,
        falling,
        rising,
        &LayerFields::default(),
        options,
    )
    .unwrap();
    let bottom = lift_flat_cap(0, 0.0, &[cap(&refined(lower), |q| lower.place(q))], false).unwrap();
    let top = lift_flat_cap(1, 1.0, &[cap(&refined(upper), |q| upper.place(q))], true).unwrap();
    let mut assembler = MeshAssembler::new();
    for patch in [&bottom, &layer, &top] {
        assembler.add(patch);
    }
    assembler.finish()
}

fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<DVec2> {
    vec![p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)]
}

/// The overlay of two identical rings: nothing but walls.
fn walls_only(lower: &SliceRing, upper: &SliceRing) -> LayerOverlay {
    let n = lower.points.len();
    let walls = (0..n)
        .map(|i| WallPiece {
            start: boundary_vertex(lower.points[i], lower, upper),
            end: boundary_vertex(lower.points[(i + 1) % n], lower, upper),
            lower: SegmentRef {
                ring: 0,
                segment: i as u32,
            },
            upper: SegmentRef {
                ring: 0,
                segment: i as u32,
            },
        })
        .collect();
    LayerOverlay {
        shift: DVec2::ZERO,
        moved_upper: Vec::new(),
        walls,
        ..LayerOverlay::default()
    }
}

#[test]
fn a_closed_wall_far_taller_than_its_edges_is_cut_into_rows() {
    // A square 0.1 wide and a slice spacing of 1: the plain zipper's triangles have a smallest
    // angle of atan(0.1) = 5.7°; rows at most 4 edges tall cut each edge into 3.
    let ring = SliceRing {
        points: square(0.0, 0.0, 0.1, 0.1),
        splits: vec![],
    };
    let overlay = walls_only(&ring, &ring);
    let smallest_wall_angle = |mesh: &TriMesh| {
        (0..mesh.triangle_count())
            .map(|t| mesh.corners(t))
            .filter(|c| c.iter().any(|p| p.z != c[0].z))
            .map(|[a, b, c]| {
                let angle = |p: DVec3, q: DVec3, r: DVec3| (q - p).angle_between(r - p);
                angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
            })
            .fold(f64::INFINITY, f64::min)
            .to_degrees()
    };
    let plain = LiftOptions {
        wall_row_height: 0.0,
        ..LiftOptions::default()
    };
    for (options, vertices, wall_triangles, at_least) in
        [(plain, 8, 8, 5.7), (LiftOptions::default(), 16, 24, 16.6)]
    {
        let mesh = two_slice_mesh_with(&ring, &ring, &overlay, (&[], &[]), &options);
        let check = check_mesh(&mesh);
        assert!(check.is_valid_solid(), "{check:?}");
        assert_eq!(check.genus(), Some(0));
        assert_eq!(mesh.vertex_count(), vertices);
        assert_eq!(mesh.triangle_count(), wall_triangles + 4);
        assert!((check.volume - 0.01).abs() < 1e-12);
        let smallest = smallest_wall_angle(&mesh);
        assert!(
            smallest > at_least && smallest < at_least + 0.1,
            "{smallest}° with {options:?}"
        );
    }
}

#[test]
fn an_open_wall_keeps_its_plain_zipper() {
    // Two walls of a thin box shared by both slices, the rest of the ring only on one: the
    // walls' end edges are shared with the roofs, so they are not cut.
    let lower = SliceRing {
        points: square(0.0, 0.0, 0.1, 0.1),
        splits: vec![],
    };
    let mut overlay = walls_only(&lower, &lower);
    overlay.walls.truncate(2);
    let mut patch_triangles = Vec::new();
    for options in [
        LiftOptions::default(),
        LiftOptions {
            wall_row_height: 0.0,
            ..LiftOptions::default()
        },
    ] {
        let spec = LayerSpec {
            z_lower: 0.0,
            z_upper: 1.0,
            lower_slice: Some(0),
            upper_slice: Some(1),
        };
        let patch = lift_layer(&spec, &overlay, &[], &[], &LayerFields::default(), &options)
            .expect("walls lift");
        patch_triangles.push((patch.vertices.len(), patch.triangles.len()));
    }
    assert_eq!(patch_triangles[0], patch_triangles[1]);
    assert_eq!(patch_triangles[0], (6, 4));
}

#[test]
fn identical_squares_make_a_closed_box_of_walls() {
    let lower = SliceRing {
        points: square(0.0, 0.0, 1.0, 1.0),
        splits: vec![],
    };
    let upper = SliceRing {
        points: square(0.0, 0.0, 1.0, 1.0),
        splits: vec![],
    };
    let overlay = walls_only(&lower, &upper);
    let mesh = two_slice_mesh(&lower, &upper, &overlay, &[], &[]);
    let check = check_mesh(&mesh);
    assert!(check.is_valid_solid(), "{check:?}");
    assert_eq!(check.genus(), Some(0));
    assert_eq!(mesh.vertex_count(), 8);
    assert_eq!(mesh.triangle_count(), 12);
    assert!((check.volume - 1.0).abs() < 1e-12);
}

#[test]
fn a_frustum_lifts_its_annulus_with_green_midpoints() {
    let lower = SliceRing {
        points: square(0.0, 0.0, 4.0, 4.0),
        splits: vec![],
    };
    let upper = SliceRing {
        points: square(1.0, 1.0, 3.0, 3.0),
        splits: vec![],
    };
    // Falling annulus between the squares, triangulated by hand as STCC would: a green point on
    // each corner spoke, two triangles per side touching it.
    let mut vertices: Vec<RegionVertex> = Vec::new();
    for (ring, colour) in [(&lower, VertexColour::Blue), (&upper, VertexColour::Red)] {
        for &q in &ring.points {
            vertices.push(RegionVertex {
                position: q,
                colour,
                lower: lower.place(q),
                upper: upper.place(q),
            });
        }
    }
    for i in 0..4 {
        vertices.push(RegionVertex {
            position: (lower.points[i] + upper.points[i]) / 2.0,
            colour: VertexColour::Green,
            lower: None,
            upper: None,
        });
    }
    let (o, inner, g) = (|i: u32| i % 4, |i: u32| 4 + i % 4, |i: u32| 8 + i % 4);
    let mut triangles = Vec::new();
    for i in 0..4u32 {
        let t = |v: [u32; 3], b: [Option<Colour>; 3]| RegionTriangle {
            vertices: v,
            boundary: b,
        };
        triangles.push(t([o(i), o(i + 1), g(i)], [Some(Colour::Blue), None, None]));
        triangles.push(t([g(i), o(i + 1), g(i + 1)], [None; 3]));
        triangles.push(t([g(i), g(i + 1), inner(i)], [None; 3]));
        triangles.push(t(
            [inner(i), g(i + 1), inner(i + 1)],
            [None, None, Some(Colour::Red)],
        ));
    }
    let annulus = RegionTriangulation {
        vertices,
        triangles,
        stats: Default::default(),
    };
    let mesh = two_slice_mesh(&lower, &upper, &LayerOverlay::default(), &[annulus], &[]);
    let check = check_mesh(&mesh);
    assert!(check.is_valid_solid(), "{check:?}");
    assert_eq!(check.genus(), Some(0));
    // Column 2×2×1 plus the roof's share of the annulus (12 area units at mean height 1/2 over
    // the green-and-blue triangles and more over the red ones): between ∩·Δz = 4 and ∪·Δz = 16.
    assert!(
        check.volume > 4.0 && check.volume < 16.0,
        "{}",
        check.volume
    );
}

/// Lower [0,2]², upper [1,3]²: the contours cross at (2,1) and (1,2). Both rings split at the
/// junctions, and the falling region (the lower square less the upper).
fn crossing_squares() -> (SliceRing, SliceRing, ColouredPolygon) {
    let junctions = vec![p(2.0, 1.0), p(1.0, 2.0)];
    let lower = SliceRing {
        points: square(0.0, 0.0, 2.0, 2.0),
        splits: junctions.clone(),
    };
    let upper = SliceRing {
        points: square(1.0, 1.0, 3.0, 3.0),
        splits: junctions,
    };
    use Colour::{Blue, Red};
    let falling = region(
        &[
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
        ],
        &[Blue, Blue, Red, Red, Blue, Blue],
        &lower,
        &upper,
    );
    (lower, upper, falling)
}

#[test]
fn crossing_squares_join_junction_copies_with_vertical_triangles() {
    let (lower, upper, falling) = crossing_squares();
    use Colour::{Blue, Red};
    let rising = region(
        &[
            p(2.0, 1.0),
            p(3.0, 1.0),
            p(3.0, 3.0),
            p(1.0, 3.0),
            p(1.0, 2.0),
            p(2.0, 2.0),
        ],
        &[Red, Red, Red, Red, Blue, Blue],
        &lower,
        &upper,
    );
    let overlay = LayerOverlay {
        shift: DVec2::ZERO,
        moved_upper: Vec::new(),
        falling: vec![falling.clone()],
        rising: vec![rising.clone()],
        lower_splits: lower.split_points(),
        upper_splits: upper.split_points(),
        ..LayerOverlay::default()
    };
    let f = star(&falling, p(0.5, 0.5));
    let r = star(&rising, p(2.5, 2.5));
    let mesh = two_slice_mesh(&lower, &upper, &overlay, &[f], &[r]);
    let check = check_mesh(&mesh);
    assert!(check.is_valid_solid(), "{check:?}");
    assert_eq!(check.genus(), Some(0));
    assert!(check.volume > 1.0 && check.volume < 7.0, "{}", check.volume);
    // Two junctions, each with a vertical triangle from the falling and one from the rising
    // region: 4 vertical triangles in all.
    let vertical = (0..mesh.triangle_count())
        .filter(|&t| {
            let [a, b, c] = mesh.corners(t);
            let n = (b - a).cross(c - a);
            n.z == 0.0
        })
        .count();
    assert_eq!(vertical, 4);
}

#[test]
fn a_taller_upper_slice_shares_a_wall_run_and_rises_above_it() {
    // Lower [0,2]², upper [0,2]×[0,3]: they share the left, bottom and right edges up to y = 2.
    let splits_upper = vec![p(2.0, 2.0), p(0.0, 2.0)];
    let lower = SliceRing {
        points: square(0.0, 0.0, 2.0, 2.0),
        splits: vec![],
    };
    let upper = SliceRing {
        points: square(0.0, 0.0, 2.0, 3.0),
        splits: splits_upper,
    };
    use Colour::{Blue, Red};
    let rising = region(
        &[p(0.0, 2.0), p(2.0, 2.0), p(2.0, 3.0), p(0.0, 3.0)],
        &[Blue, Red, Red, Red],
        &lower,
        &upper,
    );
    let run = [p(0.0, 2.0), p(0.0, 0.0), p(2.0, 0.0), p(2.0, 2.0)];
    let walls = run
        .windows(2)
        .map(|w| WallPiece {
            start: boundary_vertex(w[0], &lower, &upper),
            end: boundary_vertex(w[1], &lower, &upper),
            lower: SegmentRef {
                ring: 0,
                segment: 0,
            },
            upper: SegmentRef {
                ring: 0,
                segment: 0,
            },
        })
        .collect();
    let overlay = LayerOverlay {
        shift: DVec2::ZERO,
        moved_upper: Vec::new(),
        rising: vec![rising.clone()],
        walls,
        upper_splits: upper.split_points(),
        ..LayerOverlay::default()
    };
    let r = star(&rising, p(1.0, 2.5));
    let mesh = two_slice_mesh(&lower, &upper, &overlay, &[], &[r]);
    let check = check_mesh(&mesh);
    assert!(check.is_valid_solid(), "{check:?}");
    assert!(check.volume > 4.0 && check.volume < 6.0, "{}", check.volume);
}

#[test]
fn a_junction_without_a_green_neighbour_is_an_error_not_a_crack() {
    let (_, _, falling) = crossing_squares();
    use Colour::{Blue, Red};
    // Fan from the corner (0,0) instead of a green point: the junction (2,1) then sits in a
    // single triangle (0,0),(2,0),(2,1)... and (0,0),(2,1),(1,1) — its wedge has no green edge.
    let mut t = star(&falling, p(0.5, 0.5));
    t.vertices.pop();
    t.triangles = vec![
        RegionTriangle {
            vertices: [0, 1, 2],
            boundary: [Some(Blue), Some(Blue), None],
        },
        RegionTriangle {
            vertices: [0, 2, 3],
            boundary: [None, Some(Red), None],
        },
        RegionTriangle {
            vertices: [0, 3, 4],
            boundary: [None, Some(Red), None],
        },
        RegionTriangle {
            vertices: [0, 4, 5],
            boundary: [None, Some(Blue), Some(Blue)],
        },
    ];
    let overlay = LayerOverlay {
        shift: DVec2::ZERO,
        moved_upper: Vec::new(),
        falling: vec![falling],
        ..LayerOverlay::default()
    };
    let spec = LayerSpec {
        z_lower: 0.0,
        z_upper: 1.0,
        lower_slice: Some(0),
        upper_slice: Some(1),
    };
    let err = lift_layer(
        &spec,
        &overlay,
        &[t],
        &[],
        &LayerFields::default(),
        &LiftOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, LiftError::JunctionSwitchNotGreen { .. }),
        "{err}"
    );
}

#[test]
fn distance_heights_stay_strictly_between_the_slices() {
    let (_, _, falling) = crossing_squares();
    let t = star(&falling, p(0.3, 0.3));
    let overlay = LayerOverlay {
        shift: DVec2::ZERO,
        moved_upper: Vec::new(),
        falling: vec![falling],
        ..LayerOverlay::default()
    };
    let spec = LayerSpec {
        z_lower: 10.0,
        z_upper: 12.0,
        lower_slice: Some(0),
        upper_slice: Some(1),
    };
    // The region is a lens (one Blue and one Red chain); keep it an STCC roof here.
    let options = LiftOptions {
        green_height: GreenHeight::Distance,
        lens_width: 0.0,
        ..LiftOptions::default()
    };
    let patch = lift_layer(
        &spec,
        &overlay,
        &[t],
        &[],
        &LayerFields::default(),
        &options,
    )
    .unwrap();
    let green: Vec<f64> = patch
        .vertices
        .iter()
        .filter(|v| v.class == VertexClass::Steiner)
        .map(|v| v.position.z)
        .collect();
    assert_eq!(green.len(), 1);
    assert!(
        green[0] > 10.0 && green[0] < 12.0 && green[0] != 11.0,
        "{green:?}"
    );
}

/// The bucketed pairing of triangles that share a lifted edge finds exactly the pairs a
/// comparison of every two triangles finds, with and without a junction lifted to two copies.
#[test]
fn triangles_sharing_lifted_edges_match_a_pairwise_search() {
    let (_, _, falling) = crossing_squares();
    let fan = star(&falling, p(0.5, 0.5));
    let brute_force = |lifted: &[[u32; 3]]| {
        let key = |t: usize, i: usize| {
            let (a, b) = (lifted[t][i], lifted[t][(i + 1) % 3]);
            (a.min(b), a.max(b))
        };
        let mut pairs = Vec::new();
        for t1 in 0..lifted.len() {
            for t2 in t1 + 1..lifted.len() {
                if (0..3).any(|i| (0..3).any(|j| key(t1, i) == key(t2, j))) {
                    pairs.push((t1 as u32, t2 as u32));
                }
            }
        }
        pairs
    };
    let same: Vec<[u32; 3]> = fan.triangles.iter().map(|t| t.vertices).collect();
    // Vertex 2 is the junction (2, 1): give the triangles after the first using it another copy.
    let mut copies = same.clone();
    let mut seen = false;
    for tri in &mut copies {
        for v in tri.iter_mut().filter(|v| **v == 2) {
            if seen {
                *v = 100;
            }
            seen = true;
        }
    }
    for lifted in [same, copies] {
        let corners: Vec<[u32; 3]> = fan.triangles.iter().map(|t| t.vertices).collect();
        let mut found =
            super::triangles_sharing_lifted_edges(fan.vertices.len(), &corners, &lifted);
        found.sort_unstable();
        let expected = brute_force(&lifted);
        assert!(!expected.is_empty());
        assert_eq!(found, expected);
    }
}
