//! Roof edges flipped out of folds and needles.
//!
//! Moving green points ([`relax`](crate::relax)) cannot open every fold: where a thin region's
//! triangulation has two needles side by side (two green points a hundredth of a spacing apart
//! and a contour point far away, the contour point of the other slice nearly on the line
//! through them), their normals are ill-conditioned and any height leaves them almost back to
//! back. Their common edge is the wrong diagonal of the quadrilateral the two triangles make.
//!
//! A region's roof is a graph over its 2D triangulation (in the aligned frame, sheared back),
//! so flipping an internal edge of that triangulation whose quadrilateral is strictly convex
//! (exact `orient2d` on the region's own positions) keeps the roof a graph over the same
//! region: the layer's shadow tiling, the region's boundary and everything outside the region
//! stay as they were. Two more conditions keep the colour constraints the lift relies on:
//! the new edge has a green end (so neither new triangle lies in a slice plane), and no corner
//! of the quadrilateral is a junction (whose two copies are chosen per triangle, wedge by
//! wedge). A fold edge is flipped when that raises the smallest dihedral angle over the five
//! edges the flip touches; an edge of a needle (an angle below 5°) when that raises the
//! smaller angle of its two triangles and leaves none of those five edges sharper than 150° or
//! than the sharpest of them was (a needle is not traded for a crease: without that rule the
//! flips made a 53° edge on the hills terrain fixture, whose sharpest edges are otherwise the
//! 90° ones of its base).

use std::f64::consts::PI;

use strata_core::{RegionTriangulation, VertexColour, orient2d};

use glam::DVec3;

use crate::PatchBuilder;
use crate::relax::FOLD_DEGREES;
use crate::zip;

/// Triangles with an angle below this (degrees) are needles whose edges may be flipped.
const NEEDLE_DEGREES: f64 = 5.0;

/// A needle is flipped away only if no edge the flip touches ends up sharper than this
/// (degrees), or than the sharpest of them was: a needle is not traded for a crease.
const SMOOTH_DEGREES: f64 = 150.0;

/// How many times the region's fold edges are visited.
const ROUNDS: usize = 4;

/// One region's roof as it is being flipped: its triangles by region vertex (counter-clockwise
/// in 2D) and by patch vertex, in the same order, from patch triangle `first` on, and the pairs
/// of them that share a lifted edge.
pub(crate) struct Roof<'a> {
    pub(crate) region: &'a RegionTriangulation,
    pub(crate) corners: &'a mut Vec<[u32; 3]>,
    pub(crate) lifted: &'a mut Vec<[u32; 3]>,
    pub(crate) sharing: &'a [(u32, u32)],
    pub(crate) first: usize,
    /// Rising roofs are written to the patch reversed.
    pub(crate) rising: bool,
}

/// No triangle across this edge (it is on the region's boundary, or its ends were lifted to
/// different copies).
pub(crate) const NONE: u32 = u32::MAX;

/// Flips the internal edges of `roof` at folds (dihedral angle below [`FOLD_DEGREES`]) where
/// that raises the smallest dihedral angle over the five edges the flip touches, and next to
/// needles (an angle below [`NEEDLE_DEGREES`]) where it raises the smaller angle of the two
/// triangles without making any of those edges sharper than [`SMOOTH_DEGREES`] or than they
/// were (see the module documentation). Returns whether any edge was flipped.
pub(crate) fn flip_folds(builder: &mut PatchBuilder, roof: Roof<'_>) -> bool {
    let Roof {
        region,
        corners,
        lifted,
        sharing,
        first,
        rising,
    } = roof;
    let (fold, needle) = (FOLD_DEGREES.to_radians(), NEEDLE_DEGREES.to_radians());
    let smooth = SMOOTH_DEGREES.to_radians();
    let dihedral = |builder: &PatchBuilder, a: [u32; 3], b: [u32; 3]| {
        zip::dihedral(&corners_in_space(builder, a), &corners_in_space(builder, b))
    };
    // The cosine tests first: they pass every edge the angle tests would, and spare the
    // trigonometry of the many that are neither.
    let worth_a_look = |builder: &PatchBuilder, t1: [u32; 3], t2: [u32; 3]| {
        let (p1, p2) = (corners_in_space(builder, t1), corners_in_space(builder, t2));
        (may_fold(&p1, &p2) && zip::dihedral(&p1, &p2) < fold)
            || ((may_be_needle(&p1) || may_be_needle(&p2))
                && zip::smallest_angle(&p1).min(zip::smallest_angle(&p2)) < needle)
    };
    if !sharing
        .iter()
        .any(|&(t1, t2)| worth_a_look(builder, lifted[t1 as usize], lifted[t2 as usize]))
    {
        return false;
    }
    let mut neighbours = neighbour_table(corners, sharing);
    let colour = |v: u32| region.vertices[v as usize].colour;
    let at = |v: u32| region.vertices[v as usize].position;
    let mut flipped = false;
    for _ in 0..ROUNDS {
        let mut changed = false;
        for t1 in 0..corners.len() as u32 {
            for i in 0..3 {
                let t2 = neighbours[t1 as usize][i];
                if t2 == NONE || t2 < t1 {
                    continue;
                }
                let (old1, old2) = (lifted[t1 as usize], lifted[t2 as usize]);
                if !worth_a_look(builder, old1, old2) {
                    continue;
                }
                // t1 = (a, b, c) from corner i; t2 = (b, a, d) from its corner j.
                let c1 = corners[t1 as usize];
                let (a, b, c) = (c1[i], c1[(i + 1) % 3], c1[(i + 2) % 3]);
                let Some(j) = neighbours[t2 as usize].iter().position(|&n| n == t1) else {
                    continue;
                };
                let d = corners[t2 as usize][(j + 2) % 3];
                if [a, b, c, d]
                    .iter()
                    .any(|&v| colour(v) == VertexColour::Junction)
                    || (colour(c) != VertexColour::Green && colour(d) != VertexColour::Green)
                    || orient2d(at(c), at(a), at(d)) <= 0.0
                    || orient2d(at(d), at(b), at(c)) <= 0.0
                {
                    continue;
                }
                let (la, lb, lc) = (old1[i], old1[(i + 1) % 3], old1[(i + 2) % 3]);
                let ld = old2[(j + 2) % 3];
                let (new1, new2) = ([lc, la, ld], [ld, lb, lc]);
                let n_bc = neighbours[t1 as usize][(i + 1) % 3];
                let n_ca = neighbours[t1 as usize][(i + 2) % 3];
                let n_ad = neighbours[t2 as usize][(j + 1) % 3];
                let n_db = neighbours[t2 as usize][(j + 2) % 3];
                let across = |builder: &PatchBuilder, t: [u32; 3], n: u32| {
                    if n == NONE {
                        PI
                    } else {
                        dihedral(builder, t, lifted[n as usize])
                    }
                };
                let before = dihedral(builder, old1, old2)
                    .min(across(builder, old1, n_bc))
                    .min(across(builder, old1, n_ca))
                    .min(across(builder, old2, n_ad))
                    .min(across(builder, old2, n_db));
                let after = dihedral(builder, new1, new2)
                    .min(across(builder, new1, n_ca))
                    .min(across(builder, new1, n_ad))
                    .min(across(builder, new2, n_db))
                    .min(across(builder, new2, n_bc));
                // A fold is opened when the flip raises the smallest dihedral angle; a needle
                // is flipped away only when that angle stays at least as large as it was, or
                // at least SMOOTH_DEGREES where it was larger.
                let angle = |t: [[u32; 3]; 2]| {
                    smallest_angle(builder, t[0]).min(smallest_angle(builder, t[1]))
                };
                let better = if before < fold {
                    after > before
                } else {
                    after >= before.min(smooth) && angle([new1, new2]) > angle([old1, old2])
                };
                if !better {
                    continue;
                }
                corners[t1 as usize] = [c, a, d];
                corners[t2 as usize] = [d, b, c];
                lifted[t1 as usize] = new1;
                lifted[t2 as usize] = new2;
                neighbours[t1 as usize] = [n_ca, n_ad, t2];
                neighbours[t2 as usize] = [n_db, n_bc, t1];
                // Side a–d moved from t2 to t1, side b–c from t1 to t2.
                for (n, from, to) in [(n_ad, t2, t1), (n_bc, t1, t2)] {
                    if n != NONE {
                        for slot in neighbours[n as usize].iter_mut().filter(|s| **s == from) {
                            *slot = to;
                        }
                    }
                }
                for (t, tri) in [(t1, new1), (t2, new2)] {
                    builder.patch.triangles[first + t as usize] = if rising {
                        [tri[0], tri[2], tri[1]]
                    } else {
                        tri
                    };
                }
                changed = true;
                flipped = true;
            }
        }
        if !changed {
            break;
        }
    }
    flipped
}

/// `neighbours[t][i]`: the triangle across edge i (corner i to corner i + 1) of triangle t of
/// `corners`, from the pairs of triangles that share a lifted edge; [`NONE`] where there is none.
pub(crate) fn neighbour_table(corners: &[[u32; 3]], sharing: &[(u32, u32)]) -> Vec<[u32; 3]> {
    let edge_of = |t: u32, other: u32| -> Option<usize> {
        let (a, b) = (corners[t as usize], corners[other as usize]);
        (0..3).find(|&i| b.contains(&a[i]) && b.contains(&a[(i + 1) % 3]))
    };
    let mut neighbours = vec![[NONE; 3]; corners.len()];
    for &(t1, t2) in sharing {
        if let (Some(i), Some(j)) = (edge_of(t1, t2), edge_of(t2, t1)) {
            neighbours[t1 as usize][i] = t2;
            neighbours[t2 as usize][j] = t1;
        }
    }
    neighbours
}

/// A patch triangle's corners in space.
pub(crate) fn corners_in_space(builder: &PatchBuilder, tri: [u32; 3]) -> [DVec3; 3] {
    tri.map(|v| builder.patch.vertices[v as usize].position)
}

/// The margin of [`may_fold`] and [`may_be_needle`] over [`FOLD_DEGREES`] and
/// [`NEEDLE_DEGREES`], degrees: far above the rounding of an angle computed one way or the
/// other, so that they pass every pair and triangle the angle tests would.
const MARGIN_DEGREES: f64 = 1.0;

/// Whether two triangles sharing an edge may meet at a dihedral angle below [`FOLD_DEGREES`]:
/// below it plus [`MARGIN_DEGREES`] by the cosine of their normals (a dihedral angle below a
/// limit is an angle between the normals above π minus it). True for a degenerate one.
pub(crate) fn may_fold(p: &[DVec3; 3], q: &[DVec3; 3]) -> bool {
    let cos_fold = (FOLD_DEGREES + MARGIN_DEGREES).to_radians().cos();
    let normal = |t: &[DVec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]);
    let (a, b) = (normal(p), normal(q));
    a.dot(b) <= -cos_fold * a.length() * b.length()
}

/// Whether a triangle may have an angle below [`NEEDLE_DEGREES`]: below it plus
/// [`MARGIN_DEGREES`] by the cosines of its corners. True for a degenerate one.
pub(crate) fn may_be_needle(t: &[DVec3; 3]) -> bool {
    let cos_needle = (NEEDLE_DEGREES + MARGIN_DEGREES).to_radians().cos();
    (0..3).any(|k| {
        let (u, v) = (t[(k + 1) % 3] - t[k], t[(k + 2) % 3] - t[k]);
        u.dot(v) >= cos_needle * u.length() * v.length()
    })
}

/// The smallest angle of a patch triangle, in space.
pub(crate) fn smallest_angle(builder: &PatchBuilder, tri: [u32; 3]) -> f64 {
    zip::smallest_angle(&corners_in_space(builder, tri))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::PatchVertex;
    use glam::{DVec2, DVec3};
    use strata_core::{RegionTriangle, RegionVertex, StccStats, VertexClass};

    /// Region vertices a, b, c, d, … at the heights given, triangulated by `triangles`
    /// (counter-clockwise), each lifted to the patch vertices of the same numbers.
    pub(crate) fn roof(
        points: &[(f64, f64, f64, VertexColour)],
        triangles: &[[u32; 3]],
    ) -> (RegionTriangulation, PatchBuilder) {
        let region = RegionTriangulation {
            vertices: points
                .iter()
                .map(|&(x, y, _, colour)| RegionVertex {
                    position: DVec2::new(x, y),
                    colour,
                    lower: None,
                    upper: None,
                })
                .collect(),
            triangles: triangles
                .iter()
                .map(|&vertices| RegionTriangle {
                    vertices,
                    boundary: [None; 3],
                })
                .collect(),
            stats: StccStats::default(),
        };
        let mut builder = PatchBuilder::default();
        builder.patch.vertices = points
            .iter()
            .map(|&(x, y, z, _)| PatchVertex {
                key: None,
                position: DVec3::new(x, y, z),
                class: VertexClass::Steiner,
            })
            .collect();
        builder.patch.triangles = triangles.to_vec();
        builder.patch.quality.roof_triangles = triangles.len();
        (region, builder)
    }

    /// The quadrilateral a, d, b, c split by its diagonal a–b into `(a, b, c)` and `(b, a, d)`.
    const QUAD: [[u32; 3]; 2] = [[0, 1, 2], [1, 0, 3]];

    /// Runs `step` on the roof of `region` lifted one to one to `builder`'s patch (sharing
    /// `sharing`), checks that the patch follows the roof, and returns what `step` said and the
    /// roof's triangles by region vertex.
    pub(crate) fn on_roof<T>(
        region: &RegionTriangulation,
        builder: &mut PatchBuilder,
        sharing: &[(u32, u32)],
        step: impl FnOnce(&mut PatchBuilder, Roof<'_>) -> T,
    ) -> (T, Vec<[u32; 3]>) {
        let mut corners: Vec<[u32; 3]> = region.triangles.iter().map(|t| t.vertices).collect();
        let mut lifted = corners.clone();
        let said = step(
            builder,
            Roof {
                region,
                corners: &mut corners,
                lifted: &mut lifted,
                sharing,
                first: 0,
                rising: false,
            },
        );
        assert_eq!(
            lifted, builder.patch.triangles,
            "the patch follows the roof"
        );
        (said, corners)
    }

    fn flip(
        region: &RegionTriangulation,
        builder: &mut PatchBuilder,
        sharing: &[(u32, u32)],
    ) -> (bool, Vec<[u32; 3]>) {
        on_roof(region, builder, sharing, flip_folds)
    }

    fn smallest(builder: &PatchBuilder) -> f64 {
        let triangles = builder.patch.triangles.clone();
        triangles
            .iter()
            .map(|&t| smallest_angle(builder, t))
            .fold(PI, f64::min)
            .to_degrees()
    }

    /// c lies a twentieth above the middle of a–b, half-way up: (a, b, c) is a needle.
    const NEEDLE: [(f64, f64, f64, VertexColour); 4] = [
        (0.0, 0.0, 0.0, VertexColour::Blue),
        (2.0, 0.0, 1.0, VertexColour::Red),
        (1.0, 0.05, 0.5, VertexColour::Green),
        (1.0, -1.0, 0.0, VertexColour::Blue),
    ];

    #[test]
    fn a_needle_beside_a_convex_quadrilateral_is_flipped_to_the_other_diagonal() {
        let (region, mut builder) = roof(&NEEDLE, &QUAD);
        let before = smallest(&builder);
        assert!(
            before < NEEDLE_DEGREES,
            "the fixture has a needle ({before}°)"
        );
        let (flipped, corners) = flip(&region, &mut builder, &[(0, 1)]);
        assert!(flipped);
        assert_eq!(corners, vec![[2, 0, 3], [3, 1, 2]]);
        let after = smallest(&builder);
        assert!(after > 20.0, "{before}° became {after}°");
        // Still counter-clockwise in the plane, tiling the same quadrilateral.
        let area = |t: [u32; 3]| {
            let [p, q, r] = t.map(|v| region.vertices[v as usize].position);
            orient2d(p, q, r)
        };
        assert!(corners.iter().all(|&t| area(t) > 0.0));
        let total: f64 = corners.iter().map(|&t| area(t)).sum();
        assert!((total - (2.0 * 0.05 + 2.0)).abs() < 1e-12);
    }

    #[test]
    fn no_flip_across_a_reflex_corner_without_a_green_end_or_at_a_junction() {
        use VertexColour::{Blue, Green, Junction, Red};
        // The same needle, but d beyond b: the quadrilateral is not convex at b.
        let reflex = [
            (0.0, 0.0, 0.0, Blue),
            (2.0, 0.0, 1.0, Red),
            (1.0, 0.05, 0.5, Green),
            (2.5, -0.01, 0.0, Blue),
        ];
        // Convex, but the new diagonal would join two contour points.
        let contour_only = [
            (0.0, 0.0, 0.0, Blue),
            (2.0, 0.0, 1.0, Red),
            (1.0, 0.05, 1.0, Red),
            (1.0, -1.0, 0.0, Blue),
        ];
        // Convex, green, but a corner is a junction.
        let junction = [
            (0.0, 0.0, 0.0, Junction),
            (2.0, 0.0, 1.0, Red),
            (1.0, 0.05, 0.5, Green),
            (1.0, -1.0, 0.0, Blue),
        ];
        for points in [reflex, contour_only, junction] {
            let (region, mut builder) = roof(&points, &QUAD);
            let (flipped, corners) = flip(&region, &mut builder, &[(0, 1)]);
            assert!(!flipped, "{points:?}");
            assert_eq!(corners, vec![[0, 1, 2], [1, 0, 3]]);
        }
    }

    #[test]
    fn a_needle_is_not_traded_for_a_crease_at_a_neighbouring_edge() {
        // The same needle with a green neighbour e across c–a: the edge c–a is at 155.9° now
        // (the sharpest of the five) and would be at 135.2° after the flip.
        let mut points = NEEDLE.to_vec();
        points.push((1.0, 0.5, 0.3, VertexColour::Green));
        let (region, mut builder) = roof(&points, &[QUAD[0], QUAD[1], [0, 2, 4]]);
        let (flipped, corners) = flip(&region, &mut builder, &[(0, 1), (0, 2)]);
        assert!(!flipped);
        assert_eq!(corners, vec![QUAD[0], QUAD[1], [0, 2, 4]]);
    }
}
