//! Green heights moved out of folds.
//!
//! The heights that make the interpolation follow the shape between slices
//! ([`GreenHeight::Blend`](crate::GreenHeight)) are chosen point by point, so two green points
//! of a thin region can sit at very different heights a short way apart, and the roof between
//! them folds over (dihedral angles down to hundredths of a degree on branching neurites).
//! A green point's height can change freely: it moves along the line of the layer's shear
//! (its overlay position plus its relative height times the alignment shift), so its shadow
//! in the aligned frame stays where it is and the region's roof is still a graph over the
//! same triangulation; every relative height in (0, 1) keeps it inside the layer's slab. So
//! where a region's roof folds, each green point at the fold is moved to the height, among
//! [`HEIGHT_STEPS`] evenly spaced ones, that leaves the largest smallest dihedral angle over
//! the region's edges around it, when that is larger than where it is.

use std::f64::consts::PI;

use glam::DVec3;

use crate::{LayerSpec, PatchBuilder};

/// Roof edges sharper than this (degrees) are folds whose green points are moved.
pub(crate) const FOLD_DEGREES: f64 = 30.0;

/// The heights tried for a green point at a fold: k / `HEIGHT_STEPS` for k in 1..`HEIGHT_STEPS`.
const HEIGHT_STEPS: usize = 16;

/// How many times the green points at folds are visited.
const ROUNDS: usize = 3;

/// Moves the green points `greens` of the region whose triangles (roof and junction triangles)
/// are the patch's triangles from `first` on, out of the folds between those triangles.
pub(crate) fn relax_folds(
    builder: &mut PatchBuilder,
    first: usize,
    spec: &LayerSpec,
    greens: &[u32],
) {
    let triangles: Vec<[u32; 3]> = builder.patch.triangles[first..].to_vec();
    let edges = sorted_edges(&triangles);
    let pair_of = |e: (u32, u32)| -> Option<[usize; 2]> {
        let k = edges.partition_point(|x| x.0 < e);
        match edges.get(k..k + 2) {
            Some([x, y]) if x.0 == e && y.0 == e && edges.get(k + 2).is_none_or(|z| z.0 != e) => {
                Some([x.1 as usize, y.1 as usize])
            }
            _ => None,
        }
    };
    let angle = |at: &dyn Fn(u32) -> DVec3, [t1, t2]: [usize; 2]| {
        crate::zip::dihedral(&triangles[t1].map(at), &triangles[t2].map(at))
    };
    let fold = FOLD_DEGREES.to_radians();
    let mut greens = greens.to_vec();
    greens.sort_unstable();
    let is_green = |v: u32| greens.binary_search(&v).is_ok();
    let placed = |v: u32| builder.patch.vertices[v as usize].position;
    let mut at_folds: Vec<u32> = Vec::new();
    for w in edges.windows(2) {
        if w[0].0 == w[1].0
            && let Some(pair) = pair_of(w[0].0)
            && crate::flip::may_fold(
                &triangles[pair[0]].map(placed),
                &triangles[pair[1]].map(placed),
            )
            && angle(&placed, pair) < fold
        {
            at_folds.extend(
                pair.iter()
                    .flat_map(|&t| triangles[t])
                    .filter(|&v| is_green(v)),
            );
        }
    }
    if at_folds.is_empty() {
        return;
    }
    at_folds.sort_unstable();
    at_folds.dedup();
    // Each moved point's triangles, and the region's positions of the points, moved or not.
    let mut star: Vec<(u32, usize)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(t, tri)| tri.map(|v| (v, t)))
        .filter(|(v, _)| at_folds.binary_search(v).is_ok())
        .collect();
    star.sort_unstable();
    let mut moved: Vec<DVec3> = at_folds.iter().map(|&v| placed(v)).collect();
    let dz = spec.z_upper - spec.z_lower;
    let shift = builder.upper_shift.extend(dz);
    for _ in 0..ROUNDS {
        let mut changed = false;
        for (k, &v) in at_folds.iter().enumerate() {
            let from = star.partition_point(|x| x.0 < v);
            let to = star.partition_point(|x| x.0 <= v);
            // The region's edges whose dihedral angle depends on v: those of its triangles.
            let mut around: Vec<[usize; 2]> = star[from..to]
                .iter()
                .flat_map(|&(_, t)| {
                    let tri = triangles[t];
                    (0..3).map(move |i| {
                        let (a, b) = (tri[i], tri[(i + 1) % 3]);
                        (a.min(b), a.max(b))
                    })
                })
                .filter_map(pair_of)
                .collect();
            around.sort_unstable();
            around.dedup();
            let here = moved[k];
            let smallest = |moved: &[DVec3]| {
                let at = |u: u32| match at_folds.binary_search(&u) {
                    Ok(i) => moved[i],
                    Err(_) => placed(u),
                };
                around.iter().map(|&p| angle(&at, p)).fold(PI, f64::min)
            };
            let h = (here.z - spec.z_lower) / dz;
            let mut best = (smallest(&moved), here);
            for step in 1..HEIGHT_STEPS {
                let candidate = here + (step as f64 / HEIGHT_STEPS as f64 - h) * shift;
                moved[k] = candidate;
                let score = smallest(&moved);
                if score > best.0 {
                    best = (score, candidate);
                }
            }
            moved[k] = best.1;
            changed |= best.1 != here;
        }
        if !changed {
            break;
        }
    }
    for (&v, &p) in at_folds.iter().zip(&moved) {
        builder.patch.vertices[v as usize].position = p;
    }
}

/// The edges of `triangles`, sorted, each with its triangle: an edge two triangles share is two
/// consecutive entries.
pub(crate) fn sorted_edges(triangles: &[[u32; 3]]) -> Vec<((u32, u32), u32)> {
    let mut edges: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            edges.push(((a.min(b), a.max(b)), t as u32));
        }
    }
    edges.sort_unstable();
    edges
}

/// The smallest dihedral angle between two of the patch's triangles from `first` on (a
/// region's roof and junction triangles) that share an edge, radians (π when none do).
#[cfg(test)]
pub(crate) fn smallest_dihedral(builder: &PatchBuilder, first: usize) -> f64 {
    let triangles = &builder.patch.triangles[first..];
    let at = |t: u32| triangles[t as usize].map(|v| builder.patch.vertices[v as usize].position);
    sorted_edges(triangles)
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .map(|w| crate::zip::dihedral(&at(w[0].1), &at(w[1].1)))
        .fold(PI, f64::min)
}

/// The smallest dihedral angle between two of the patch's triangles from `first` on (a
/// region's roof and junction triangles) that share an edge, radians, over the pairs that may
/// fold ([`crate::flip::may_fold`]: below [`FOLD_DEGREES`] plus a margin); `None` when no pair
/// may. The angle is only computed where it can be below the limit.
pub(crate) fn smallest_fold(builder: &PatchBuilder, first: usize) -> Option<f64> {
    let triangles = &builder.patch.triangles[first..];
    let edges = sorted_edges(triangles);
    let at = |t: u32| triangles[t as usize].map(|v| builder.patch.vertices[v as usize].position);
    edges
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .filter(|w| crate::flip::may_fold(&at(w[0].1), &at(w[1].1)))
        .map(|w| crate::zip::dihedral(&at(w[0].1), &at(w[1].1)))
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PatchVertex;
    use std::collections::HashMap;
    use strata_core::VertexClass;

    fn smallest_internal_dihedral(builder: &PatchBuilder) -> f64 {
        let triangles = &builder.patch.triangles;
        let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                by_edge.entry((a.min(b), a.max(b))).or_default().push(t);
            }
        }
        by_edge
            .values()
            .filter(|pair| pair.len() == 2)
            .map(|pair| crate::dihedral(&builder.patch, pair[0], pair[1]))
            .fold(PI, f64::min)
            .to_degrees()
    }

    #[test]
    fn the_green_points_of_a_knife_edge_ridge_are_moved_out_of_their_fold() {
        // A strip 0.1 wide at z = 0 whose two green points on its midline both sit at 0.9:
        // a knife-edge ridge, its two sides nearly vertical and back to back.
        let vertex = |x: f64, y: f64, z: f64, class| PatchVertex {
            key: None,
            position: DVec3::new(x, y, z),
            class,
        };
        let mut builder = PatchBuilder {
            upper_shift: glam::DVec2::new(0.03, -0.02),
            ..PatchBuilder::default()
        };
        let c = VertexClass::Contour;
        let s = VertexClass::Steiner;
        let sheared = |x: f64, y: f64, h: f64| vertex(x + 0.03 * h, y - 0.02 * h, h, s);
        builder.patch.vertices = vec![
            vertex(0.0, 0.0, 0.0, c),
            vertex(1.0, 0.0, 0.0, c),
            vertex(1.0, 0.1, 0.0, c),
            vertex(0.0, 0.1, 0.0, c),
            sheared(0.3, 0.05, 0.9),
            sheared(0.7, 0.05, 0.9),
        ];
        builder.patch.triangles = vec![
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 5],
            [2, 3, 4],
            [2, 4, 5],
            [3, 0, 4],
        ];
        let spec = LayerSpec {
            z_lower: 0.0,
            z_upper: 1.0,
            lower_slice: Some(0),
            upper_slice: Some(1),
        };
        let before = smallest_internal_dihedral(&builder);
        assert!(before < FOLD_DEGREES, "the fixture folds ({before}°)");
        relax_folds(&mut builder, 0, &spec, &[4, 5]);
        let after = smallest_internal_dihedral(&builder);
        assert!(after >= FOLD_DEGREES, "{before}° became {after}°");
        // Moved along the shear only: the shadows in the aligned frame stay where they were.
        for (v, flat) in [(4usize, (0.3, 0.05)), (5, (0.7, 0.05))] {
            let p = builder.patch.vertices[v].position;
            assert!(p.z > 0.0 && p.z < 1.0);
            let back = (p.x - 0.03 * p.z, p.y + 0.02 * p.z);
            assert!((back.0 - flat.0).abs() < 1e-12 && (back.1 - flat.1).abs() < 1e-12);
        }
    }
}
