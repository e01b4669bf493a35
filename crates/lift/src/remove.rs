//! Green points removed from folds.
//!
//! Where STCC leaves a cluster of green points a hundredth of a spacing apart next to one
//! contour, fanned to points of the other contour a spacing away, the roof between them is two
//! needles side by side, almost back to back: moving the points ([`relax`](crate::relax))
//! leaves them ill-conditioned and flipping one edge ([`flip`](crate::flip)) finds the
//! quadrilateral not convex or its other diagonal folded too. The cluster has one point too
//! many: removing a green point at the fold and triangulating the hole it leaves (its link, a
//! star-shaped polygon of the region) is what opens it.
//!
//! The new triangulation of the hole is the best, by the smallest dihedral angle over the
//! hole's new and boundary edges, among those whose every triangle is strictly
//! counter-clockwise in the aligned frame (exact `orient2d` on the region's positions):
//! positive triangles whose boundary is the link's simple ring cover its inside exactly once
//! (the winding number counts preimages, as for the lens zippers), so the roof stays a graph
//! over the same region and the layer's shadow tiling, the region's boundary and everything
//! outside it stay as they were. A new edge between two contour points of the same slice
//! could be an edge of the neighbouring layer too (and a triangle of three of them would lie
//! in the slice's plane), so new edges join a green point to anything, or the two slices'
//! contours (a rung); no corner of the hole is a junction (whose copies are chosen wedge by
//! wedge). A point is removed only when that raises the smallest dihedral angle over the
//! edges it touches. The vertex it leaves unused in the patch is dropped when the layer is done
//! ([`drop_unused_vertices`](crate::drop_unused_vertices)).

use strata_core::{VertexColour, orient2d};

use crate::PatchBuilder;
use crate::flip::{NONE, Roof, corners_in_space, may_fold, neighbour_table, smallest_angle};
use crate::relax::FOLD_DEGREES;
use crate::zip;

/// The largest hole triangulated: its triangulations are enumerated (1,430 for 10 corners).
const MAX_LINK: usize = 10;

/// Removes green points at folds of `roof` (dihedral angle below [`FOLD_DEGREES`]) where the
/// best triangulation of the hole raises the smallest dihedral angle over the edges it touches
/// (see the module documentation). `corners` and `lifted` lose two triangles per removed point
/// and the patch's triangles of the region from `roof.first` on follow them (the junction
/// triangles after them move down). Returns how many points were removed.
pub(crate) fn remove_fold_greens(builder: &mut PatchBuilder, roof: Roof<'_>) -> usize {
    let Roof {
        region,
        corners,
        lifted,
        sharing,
        first,
        rising,
    } = roof;
    let fold = FOLD_DEGREES.to_radians();
    let dihedral = |builder: &PatchBuilder, a: [u32; 3], b: [u32; 3]| {
        zip::dihedral(&corners_in_space(builder, a), &corners_in_space(builder, b))
    };
    // The cosine test first (see `flip::may_fold`), the angle only where it may fold.
    let folds_at = |builder: &PatchBuilder, a: [u32; 3], b: [u32; 3]| {
        let (p, q) = (corners_in_space(builder, a), corners_in_space(builder, b));
        may_fold(&p, &q) && zip::dihedral(&p, &q) < fold
    };
    let colour = |v: u32| region.vertices[v as usize].colour;
    let old_len = corners.len();
    // The region's vertical triangles at junctions (after its roof in the patch), the way the
    // roof's triangles are listed (counter-clockwise in the plane), by edge.
    let mut beside: Vec<((u32, u32), [u32; 3])> = builder.patch.triangles[first + old_len..]
        .iter()
        .map(|&t| if rising { [t[0], t[2], t[1]] } else { t })
        .flat_map(|t| (0..3).map(move |i| (edge_key(t[i], t[(i + 1) % 3]), t)))
        .collect();
    beside.sort_unstable();
    let vertical_across = |a: u32, b: u32| -> Option<[u32; 3]> {
        let key = edge_key(a, b);
        let k = beside.partition_point(|x| x.0 < key);
        beside.get(k).filter(|x| x.0 == key).map(|x| x.1)
    };
    let mut candidates: Vec<u32> = sharing
        .iter()
        .filter(|&&(t1, t2)| folds_at(builder, lifted[t1 as usize], lifted[t2 as usize]))
        .flat_map(|&(t1, t2)| corners[t1 as usize].into_iter().chain(corners[t2 as usize]))
        .filter(|&v| colour(v) == VertexColour::Green)
        .collect();
    if !beside.is_empty() {
        for (t, &tri) in lifted.iter().enumerate() {
            let folds = (0..3).any(|i| {
                vertical_across(tri[i], tri[(i + 1) % 3]).is_some_and(|v| folds_at(builder, tri, v))
            });
            if folds {
                candidates.extend(
                    corners[t]
                        .into_iter()
                        .filter(|&v| colour(v) == VertexColour::Green),
                );
            }
        }
    }
    if candidates.is_empty() {
        return 0;
    }
    candidates.sort_unstable();
    candidates.dedup();
    let mut neighbours = neighbour_table(corners, sharing);
    // A live triangle at each region vertex, where a star walk starts.
    let mut one_triangle = vec![NONE; region.vertices.len()];
    for (t, tri) in corners.iter().enumerate() {
        for &v in tri {
            one_triangle[v as usize] = t as u32;
        }
    }
    let mut dead = vec![false; old_len];
    let mut removed = 0;
    for &g in &candidates {
        let start = one_triangle[g as usize];
        if start == NONE {
            continue;
        }
        let Some(star) = star_around(g, start, corners, &neighbours) else {
            continue;
        };
        // The link ring, counter-clockwise: ring[q] is the corner after g in star[q], and the
        // link edge ring[q] → ring[q + 1] is star[q]'s side opposite g, outer[q] across it.
        let k = star.len();
        let mut ring = Vec::with_capacity(k);
        let mut ring_lifted = Vec::with_capacity(k);
        let mut outer = Vec::with_capacity(k);
        for &(t, at) in &star {
            ring.push(corners[t as usize][(at + 1) % 3]);
            ring_lifted.push(lifted[t as usize][(at + 1) % 3]);
            outer.push(neighbours[t as usize][(at + 1) % 3]);
        }
        let mut sorted = ring.clone();
        sorted.sort_unstable();
        sorted.dedup();
        // A junction's copy is the same in both triangles of the star it is a corner of (the
        // hole's triangles at it then lie in one of its wedges and take that copy).
        let one_copy = (0..k).all(|q| {
            let (t, at) = star[(q + k - 1) % k];
            lifted[t as usize][(at + 2) % 3] == ring_lifted[q]
        });
        if sorted.len() != k || !one_copy {
            continue;
        }
        let across = |builder: &PatchBuilder, tri: [u32; 3], q: usize| {
            let other = if outer[q] == NONE {
                vertical_across(ring_lifted[q], ring_lifted[(q + 1) % k])
            } else {
                Some(lifted[outer[q] as usize])
            };
            other.map_or(std::f64::consts::PI, |o| dihedral(builder, tri, o))
        };
        let mut before = std::f64::consts::PI;
        for q in 0..k {
            let (t, next) = (star[q].0, star[(q + 1) % k].0);
            before = before
                .min(dihedral(builder, lifted[t as usize], lifted[next as usize]))
                .min(across(builder, lifted[t as usize], q));
        }
        if before >= fold {
            continue;
        }
        let at = |q: usize| region.vertices[ring[q] as usize].position;
        let green = |q: usize| colour(ring[q]) == VertexColour::Green;
        // The link edge from ring corner x to y or back (`q`: from ring[q] to ring[q + 1]).
        let link_edge = |x: usize, y: usize| {
            if y == (x + 1) % k {
                Some(x)
            } else if x == (y + 1) % k {
                Some(y)
            } else {
                None
            }
        };
        // A diagonal joins a green point to anything, or a point of each slice's contour (a
        // junction, which is on both, to a green point only); a triangle has a green corner
        // or a corner on each contour.
        let diagonal_ok = |x: usize, y: usize| {
            let (cx, cy) = (colour(ring[x]), colour(ring[y]));
            link_edge(x, y).is_some()
                || green(x)
                || green(y)
                || (cx != cy && cx != VertexColour::Junction && cy != VertexColour::Junction)
        };
        let spans = |t: [usize; 3]| {
            let has = |c: VertexColour| t.iter().any(|&q| colour(ring[q]) == c);
            has(VertexColour::Green) || (has(VertexColour::Blue) && has(VertexColour::Red))
        };
        let usable = |i: usize, m: usize, j: usize| {
            orient2d(at(i), at(m), at(j)) > 0.0
                && spans([i, m, j])
                && diagonal_ok(i, m)
                && diagonal_ok(m, j)
                && diagonal_ok(i, j)
        };
        let mut best: Option<(f64, f64, Vec<[usize; 3]>)> = None;
        for hole in triangulations(0, k - 1, &usable) {
            let tris: Vec<[u32; 3]> = hole.iter().map(|t| t.map(|q| ring_lifted[q])).collect();
            let mut worst = std::f64::consts::PI;
            for (a, &[i, m, j]) in hole.iter().enumerate() {
                for (x, y) in [(i, m), (m, j), (i, j)] {
                    worst = worst.min(match link_edge(x, y) {
                        Some(q) => across(builder, tris[a], q),
                        None => hole
                            .iter()
                            .enumerate()
                            .filter(|&(b, t)| b > a && t.contains(&x) && t.contains(&y))
                            .map(|(b, _)| dihedral(builder, tris[a], tris[b]))
                            .fold(std::f64::consts::PI, f64::min),
                    });
                }
            }
            let angle = tris
                .iter()
                .map(|&t| smallest_angle(builder, t))
                .fold(std::f64::consts::PI, f64::min);
            if best.as_ref().is_none_or(|b| (worst, angle) > (b.0, b.1)) {
                best = Some((worst, angle, hole));
            }
        }
        let Some((after, _, hole)) = best else {
            continue;
        };
        if after <= before {
            continue;
        }
        // The hole's triangles take the first k − 2 of the star's slots.
        let slots: Vec<u32> = star.iter().map(|&(t, _)| t).collect();
        for (s, &[i, m, j]) in hole.iter().enumerate() {
            let t = slots[s] as usize;
            corners[t] = [ring[i], ring[m], ring[j]];
            lifted[t] = [ring_lifted[i], ring_lifted[m], ring_lifted[j]];
        }
        for &t in &slots[k - 2..] {
            dead[t as usize] = true;
        }
        for (s, &[i, m, j]) in hole.iter().enumerate() {
            let t = slots[s];
            for (side, (x, y)) in [(i, m), (m, j), (j, i)].into_iter().enumerate() {
                neighbours[t as usize][side] = match link_edge(x, y) {
                    Some(q) => {
                        if outer[q] != NONE {
                            point_across(corners, &mut neighbours, outer[q], (ring[y], ring[x]), t);
                        }
                        outer[q]
                    }
                    None => hole
                        .iter()
                        .position(|o| o != &[i, m, j] && o.contains(&x) && o.contains(&y))
                        .map_or(NONE, |o| slots[o]),
                };
            }
            for q in [i, m, j] {
                one_triangle[ring[q] as usize] = t;
            }
        }
        one_triangle[g as usize] = NONE;
        removed += 1;
    }
    if removed == 0 {
        return 0;
    }
    let mut t = 0;
    corners.retain(|_| {
        t += 1;
        !dead[t - 1]
    });
    let mut t = 0;
    lifted.retain(|_| {
        t += 1;
        !dead[t - 1]
    });
    let written = lifted.iter().map(|&tri| {
        if rising {
            [tri[0], tri[2], tri[1]]
        } else {
            tri
        }
    });
    builder
        .patch
        .triangles
        .splice(first..first + old_len, written);
    builder.patch.quality.roof_triangles -= 2 * removed;
    removed
}

/// An edge by its ends, the smaller first.
fn edge_key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// The triangles around region vertex `g`, counter-clockwise from `start`, each with the corner
/// at which `g` is; `None` where the walk meets a side without a neighbour (g on the region's
/// boundary, or next to a junction's other copy) or goes past [`MAX_LINK`] triangles.
fn star_around(
    g: u32,
    start: u32,
    corners: &[[u32; 3]],
    neighbours: &[[u32; 3]],
) -> Option<Vec<(u32, usize)>> {
    let mut star = Vec::new();
    let mut t = start;
    loop {
        let at = corners[t as usize].iter().position(|&v| v == g)?;
        star.push((t, at));
        if star.len() > MAX_LINK {
            return None;
        }
        // Across the side from the corner before g to g: the next triangle counter-clockwise.
        let next = neighbours[t as usize][(at + 2) % 3];
        if next == NONE {
            return None;
        }
        if next == start {
            return Some(star);
        }
        t = next;
    }
}

/// Points triangle `t`'s side from `a` to `b` at `to`.
fn point_across(
    corners: &[[u32; 3]],
    neighbours: &mut [[u32; 3]],
    t: u32,
    (a, b): (u32, u32),
    to: u32,
) {
    let tri = corners[t as usize];
    if let Some(side) = (0..3).find(|&i| tri[i] == a && tri[(i + 1) % 3] == b) {
        neighbours[t as usize][side] = to;
    }
}

/// Every triangulation of the polygon of ring corners `i..=j` (counter-clockwise) whose
/// triangles `(i, m, j)`, `i < m < j`, are all `usable`.
fn triangulations(
    i: usize,
    j: usize,
    usable: &dyn Fn(usize, usize, usize) -> bool,
) -> Vec<Vec<[usize; 3]>> {
    if j < i + 2 {
        return vec![Vec::new()];
    }
    let mut all = Vec::new();
    for m in i + 1..j {
        if !usable(i, m, j) {
            continue;
        }
        let left = triangulations(i, m, usable);
        if left.is_empty() {
            continue;
        }
        let right = triangulations(m, j, usable);
        for l in &left {
            for r in &right {
                let mut t = Vec::with_capacity(j - i - 1);
                t.extend_from_slice(l);
                t.extend_from_slice(r);
                t.push([i, m, j]);
                all.push(t);
            }
        }
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flip::tests::{on_roof, roof};
    use VertexColour::{Blue, Green, Red};
    use strata_core::RegionTriangulation;

    /// A thin diamond from l (0) to r (2), with q (1) below and p (3) above its axis near r,
    /// and two green points g1 (4) and g2 (5) on the axis a twentieth apart. The star of g2
    /// is four slivers along the axis: (g1, q, g2) and (g2, p, g1) lie on the same side of
    /// their common edge, so where g1 and g2 are far apart in height the roof folds there.
    fn diamond(
        colours: [VertexColour; 6],
        heights: [f64; 6],
    ) -> [(f64, f64, f64, VertexColour); 6] {
        let at = [
            (-1.0, 0.0),
            (1.0, -0.05),
            (1.2, 0.0),
            (1.0, 0.05),
            (0.0, 0.0),
            (0.05, 0.0),
        ];
        std::array::from_fn(|i| (at[i].0, at[i].1, heights[i], colours[i]))
    }

    const DIAMOND: [[u32; 3]; 6] = [
        [4, 1, 5],
        [5, 1, 2],
        [5, 2, 3],
        [5, 3, 4],
        [4, 0, 1],
        [4, 3, 0],
    ];

    fn remove(region: &RegionTriangulation, builder: &mut PatchBuilder) -> (usize, Vec<[u32; 3]>) {
        let corners: Vec<[u32; 3]> = region.triangles.iter().map(|t| t.vertices).collect();
        let sharing =
            crate::triangles_sharing_lifted_edges(region.vertices.len(), &corners, &corners);
        on_roof(region, builder, &sharing, remove_fold_greens)
    }

    fn smallest_dihedral(builder: &PatchBuilder) -> f64 {
        crate::relax::smallest_dihedral(builder, 0).to_degrees()
    }

    #[test]
    fn a_green_point_at_a_fold_is_removed_and_its_hole_triangulated() {
        let points = diamond(
            [Blue, Blue, Red, Red, Green, Green],
            [0.0, 0.0, 1.0, 1.0, 0.3, 0.7],
        );
        let (region, mut builder) = roof(&points, &DIAMOND);
        let before = smallest_dihedral(&builder);
        assert!(before < FOLD_DEGREES, "the fixture folds ({before}°)");
        let (removed, corners) = remove(&region, &mut builder);
        // Both green points sit at the fold, and both go.
        assert_eq!(removed, 2);
        assert_eq!(corners.len(), DIAMOND.len() - 4);
        assert!(
            corners.iter().flatten().all(|&v| v < 4),
            "no green point is left: {corners:?}"
        );
        let after = smallest_dihedral(&builder);
        assert!(after > 150.0, "{before}° became {after}°");
        // Counter-clockwise in the plane, tiling the same diamond.
        let area = |t: &[u32; 3]| {
            let [p, q, r] = t.map(|v| region.vertices[v as usize].position);
            orient2d(p, q, r)
        };
        assert!(corners.iter().all(|t| area(t) > 0.0));
        let total: f64 = corners.iter().map(area).sum();
        assert!((total - 2.2 * 0.1).abs() < 1e-12, "{total}");
    }

    #[test]
    fn no_removal_where_the_hole_needs_an_edge_in_a_slice_plane() {
        // The ring g1, q, r, p alternates lower (g1, r) and upper (q, p) contour points: both
        // of its diagonals would join two points of one slice.
        let points = diamond(
            [Blue, Red, Blue, Red, Blue, Green],
            [0.0, 1.0, 0.0, 1.0, 0.0, 0.5],
        );
        let (region, mut builder) = roof(&points, &DIAMOND);
        let before = smallest_dihedral(&builder);
        assert!(before < FOLD_DEGREES, "the fixture folds ({before}°)");
        let (removed, corners) = remove(&region, &mut builder);
        assert_eq!(removed, 0);
        assert_eq!(corners, DIAMOND.to_vec());
        assert_eq!(smallest_dihedral(&builder), before);
    }

    #[test]
    fn every_triangulation_of_a_hexagon_is_enumerated_once() {
        let all = triangulations(0, 5, &|_, _, _| true);
        assert_eq!(all.len(), 14, "Catalan(4)");
        let mut sorted: Vec<Vec<[usize; 3]>> = all
            .into_iter()
            .map(|mut t| {
                t.sort_unstable();
                t
            })
            .collect();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 14);
        assert!(sorted.iter().all(|t| t.len() == 4));
    }
}
