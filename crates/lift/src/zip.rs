//! Thin lenses between nearly coinciding contours, zipped like walls.
//!
//! Where two neighbouring contours nearly coincide (a tube that runs almost straight through
//! the slices, or contours brought together by alignment), the overlay cuts the thin space
//! between them into *lenses*: regions bounded by one Blue chain and one Red chain that meet at
//! two junctions. STCC would fill a lens with green midpoints of rungs a fraction of a grid step
//! long, and the lifted roof, nearly vertical, folds at the lens tips and between its needles.
//! A lens is really a strip of wall that leans a little, so it is lifted like one: a zipper of
//! triangles between the Blue chain (at the lower slice) and the Red chain (at the upper one),
//! advancing along the chain whose next rung is shorter in space, with no Steiner point.
//!
//! **Exactness.** Every zipper triangle is checked to be counter-clockwise in the plane
//! (`orient2d`, exact), except the two at the tips, which hold both copies of a junction and
//! are vertical. A strip of positively oriented triangles whose boundary is the lens's (simple)
//! ring covers the lens exactly once: the map from the strip to the plane is locally injective,
//! so its degree at a point is its number of preimages, and the degree is the ring's winding
//! number there, 1 inside and 0 outside. So the zipper's shadows tile the lens, like any roof.
//! A lens whose zipper would not be positive everywhere is left to STCC.

use glam::{DVec2, DVec3};
use strata_core::{Colour, ColouredPolygon, ColouredRing, orient2d};

/// One corner of a zipper triangle: the index of a vertex of the lens's ring and whether it is
/// taken on the lower slice (bottom copy) or the upper one (top copy).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ZipCorner {
    /// Index into the ring's vertices.
    pub vertex: usize,
    /// True for the copy on the upper slice.
    pub top: bool,
}

impl ZipCorner {
    /// The bottom copy of ring vertex `vertex`.
    fn bottom(vertex: usize) -> ZipCorner {
        ZipCorner { vertex, top: false }
    }

    /// The top copy of ring vertex `vertex`.
    fn top(vertex: usize) -> ZipCorner {
        ZipCorner { vertex, top: true }
    }
}

/// The zipper of a lens, as triangles in the orientation of the region's ring (counter-
/// clockwise in the plane for the non-vertical ones).
pub(crate) type Zipper = Vec<[ZipCorner; 3]>;

/// The Blue and Red chains of a lens: ring indices of the Blue chain from the first junction to
/// the second, and of the Red chain from the first junction to the second (that is, against
/// the ring's direction). `None` when the region is not a lens (holes, or other than exactly one
/// Blue and one Red run).
fn chains(ring: &ColouredRing) -> Option<(Vec<usize>, Vec<usize>)> {
    let n = ring.edges.len();
    if n < 3 {
        return None;
    }
    // The ring index where a Blue run starts (the edge before it is Red).
    let starts: Vec<usize> = (0..n)
        .filter(|&i| {
            ring.edges[i].colour == Colour::Blue
                && ring.edges[(i + n - 1) % n].colour == Colour::Red
        })
        .collect();
    let [start] = starts[..] else {
        return None;
    };
    let blue_edges = (0..n)
        .take_while(|k| ring.edges[(start + k) % n].colour == Colour::Blue)
        .count();
    let red_edges = n - blue_edges;
    if (0..red_edges).any(|k| ring.edges[(start + blue_edges + k) % n].colour != Colour::Red) {
        return None;
    }
    let blue: Vec<usize> = (0..=blue_edges).map(|k| (start + k) % n).collect();
    let red: Vec<usize> = (0..=red_edges).map(|k| (start + n - k) % n).collect();
    Some((blue, red))
}

/// The zipper of `region` when it is a lens whose every rung is at most `max_rung` long in the
/// plane and whose zipper is valid; heights are 0 (Blue chain) and `dz` (Red chain) for the
/// choice of rungs.
pub(crate) fn zip_lens(region: &ColouredPolygon, dz: f64, max_rung: f64) -> Option<Zipper> {
    if !region.holes.is_empty() {
        return None;
    }
    let ring = &region.outer;
    let (blue, red) = chains(ring)?;
    let at = |i: usize| ring.vertices[i].position;
    let (n, m) = (blue.len() - 1, red.len() - 1);
    let space = |b: usize, r: usize| -> f64 {
        let d: DVec2 = at(red[r]) - at(blue[b]);
        DVec3::new(d.x, d.y, dz).length()
    };
    let mut zipper = Vec::with_capacity(n + m);
    let (mut i, mut j) = (0usize, 0usize);
    let bottom = |k: usize| ZipCorner::bottom(blue[k]);
    let top = |k: usize| ZipCorner::top(red[k]);
    while i < n || j < m {
        // Advancing Blue makes the triangle (B_i, B_i+1, R_j), advancing Red (B_i, R_j+1, R_j);
        // both counter-clockwise in the plane for a lens (the Red chain runs against the ring).
        let blue_ok = i < n && {
            let t = [at(blue[i]), at(blue[i + 1]), at(red[j])];
            // The tips hold both copies of a junction: vertical, and only there.
            (i == 0 && j == 0) || (i + 1 == n && j == m) || orient2d(t[0], t[1], t[2]) > 0.0
        };
        let red_ok = j < m && {
            let t = [at(blue[i]), at(red[j + 1]), at(red[j])];
            (i == 0 && j == 0) || (i == n && j + 1 == m) || orient2d(t[0], t[1], t[2]) > 0.0
        };
        let advance_blue = match (blue_ok, red_ok) {
            (true, true) => space(i + 1, j) <= space(i, j + 1),
            (true, false) => true,
            (false, true) => false,
            (false, false) => return None,
        };
        if advance_blue {
            zipper.push([bottom(i), bottom(i + 1), top(j)]);
            i += 1;
        } else {
            zipper.push([bottom(i), top(j + 1), top(j)]);
            j += 1;
        }
        // The width of the lens where it is crossed: rungs that end at a junction run along a
        // chain in the plane (they lean across a tip's vertical triangle), so they do not count.
        let across = i > 0 && j > 0 && i < n && j < m;
        if across && (at(blue[i]) - at(red[j])).length() > max_rung {
            return None;
        }
    }
    // A rung that lies along an edge of the lens's own ring stands in that edge's vertical
    // plane (a tip's vertical triangle always has one). Where both ends of the edge lie on both
    // contours, the other slice may run along the edge too, and the region across it then
    // stands in the same plane, with its own diagonal: the two would overlap or cross. Such a
    // lens is left to STCC. (Positions may lie on several rings of a slice at a pinch, so the
    // ends' places on the contours cannot tell whether the other slice has the same edge.)
    let n_ring = ring.vertices.len();
    let on_both = |v: usize| ring.vertices[v].lower.is_some() && ring.vertices[v].upper.is_some();
    let along_a_shared_edge = |b: usize, t: usize| {
        let adjacent = (b + 1) % n_ring == t || (t + 1) % n_ring == b;
        adjacent && on_both(b) && on_both(t)
    };
    for triangle in &zipper {
        for (k, &a) in triangle.iter().enumerate() {
            let c = triangle[(k + 1) % 3];
            if a.top != c.top && along_a_shared_edge(a.vertex, c.vertex) {
                return None;
            }
        }
    }
    Some(zipper)
}

/// How far, in chain vertices, [`best_zipper`] looks to either side of the greedy zipper.
const ZIPPER_BAND: usize = 8;

/// Below this smallest angle (degrees) a zipper triangle costs [`best_zipper`] the shortfall.
const ZIPPER_NEEDLE_DEGREES: f64 = 5.0;

/// What a slice spacing of rung length costs [`best_zipper`], in degrees of shortfall.
const ZIPPER_RUNG_WEIGHT: f64 = 1.0;

/// Below this dihedral angle (degrees) between consecutive zipper triangles, the shortfall
/// costs [`best_zipper`] as much as a needle's.
const ZIPPER_FOLD_DEGREES: f64 = 60.0;

/// Where corner `c` of a zipper of `region` lies in the layer's sheared space: its lower copy at
/// height 0, its upper copy moved by the layer's `shift` at height `dz`.
fn corner_in_space(region: &ColouredPolygon, (dz, shift): (f64, DVec2), c: &ZipCorner) -> DVec3 {
    let p = region.outer.vertices[c.vertex].position;
    if c.top {
        (p + shift).extend(dz)
    } else {
        p.extend(0.0)
    }
}

/// What [`best_zipper`] pays for triangle `t` (in space) after `previous`: its shortfall below
/// [`ZIPPER_NEEDLE_DEGREES`], the fold's shortfall below [`ZIPPER_FOLD_DEGREES`], and its rungs.
fn step_cost(previous: Option<&[DVec3; 3]>, t: &[DVec3; 3], dz: f64) -> f64 {
    let needle = (ZIPPER_NEEDLE_DEGREES - smallest_angle(t).to_degrees()).max(0.0);
    let fold = previous.map_or(0.0, |p| {
        (ZIPPER_FOLD_DEGREES - dihedral(p, t).to_degrees()).max(0.0)
    });
    // The triangle's perimeter less its chain edge is its two rungs, so over a zipper this sums
    // every rung (twice, but for the tips'): among zippers of equal shortfall, the one with the
    // shortest rungs, as the greedy rule seeks, which follows the shape.
    let perimeter = t[0].distance(t[1]) + t[1].distance(t[2]) + t[2].distance(t[0]);
    needle + fold + ZIPPER_RUNG_WEIGHT * perimeter / dz
}

/// The zipper of a lens that `zip_lens` accepts, with its rungs chosen for the shape in space
/// rather than one at a time: among the zippers that pass `zip_lens`'s tests (every triangle
/// but the tips counter-clockwise in the plane, no rung across the lens longer than
/// `max_rung`, none along a ring edge shared by both contours) and stay within
/// [`ZIPPER_BAND`] chain vertices of the greedy one near its triangles that cost something (and
/// follow it elsewhere, so a lens without needles or folds costs one pass), the one with the least total shortfall of
/// its triangles' smallest angles below [`ZIPPER_NEEDLE_DEGREES`] and of the dihedral angles
/// between consecutive triangles below [`ZIPPER_FOLD_DEGREES`] (dynamic programming over the
/// rungs). The greedy zipper advances on the shorter rung, which between a chain of short edges
/// and one of long edges makes fans of needles, and turns where the lens bends. The upper slice
/// lies `shift` away in space (the layer's alignment shift), so angles are measured where the
/// triangles will be. The choice is made in floating point; every triangle it can pick passes
/// the same exact tests as the greedy one's.
pub(crate) fn best_zipper(
    region: &ColouredPolygon,
    (dz, shift): (f64, DVec2),
    max_rung: f64,
    greedy: &Zipper,
) -> Zipper {
    let ring = &region.outer;
    let Some((blue, red)) = chains(ring) else {
        return greedy.clone();
    };
    let at = |i: usize| ring.vertices[i].position;
    let (n, m) = (blue.len() - 1, red.len() - 1);
    let space = |c: &ZipCorner| corner_in_space(region, (dz, shift), c);
    let bottom = |k: usize| space(&ZipCorner::bottom(blue[k]));
    let top = |k: usize| space(&ZipCorner::top(red[k]));
    // Costs are never negative, so a greedy zipper that costs nothing is already the best.
    let needle = ZIPPER_NEEDLE_DEGREES.to_radians();
    let fold = ZIPPER_FOLD_DEGREES.to_radians();
    let in_space = |t: &[ZipCorner; 3]| t.map(|c| space(&c));
    // The greedy triangles that cost something: a needle, or a fold with the one before.
    let greedy_space: Vec<[DVec3; 3]> = greedy.iter().map(in_space).collect();
    let costly: Vec<bool> = (0..greedy.len())
        .map(|s| {
            smallest_angle(&greedy_space[s]) < needle
                || (s > 0 && dihedral(&greedy_space[s - 1], &greedy_space[s]) < fold)
        })
        .collect();
    if !costly.contains(&true) {
        return greedy.clone();
    }
    // The band: for each Blue index, the Red indices the greedy zipper visits; near a costly
    // triangle (within ZIPPER_BAND rows) widened by the neighbouring rows' and ZIPPER_BAND
    // more, elsewhere the greedy zipper's own, so the search is paid for where it can help.
    let mut visited = vec![(usize::MAX, 0usize); n + 1];
    let mut near_cost = vec![false; n + 1];
    let (mut i, mut j) = (0usize, 0usize);
    visited[0] = (0, 0);
    for (s, t) in greedy.iter().enumerate() {
        if costly[s] {
            let rows = i.saturating_sub(ZIPPER_BAND)..=(i + 1 + ZIPPER_BAND).min(n);
            near_cost[rows].fill(true);
        }
        if t[1].top {
            j += 1;
        } else {
            i += 1;
        }
        let (lo, hi) = visited[i];
        visited[i] = (lo.min(j), hi.max(j));
    }
    if i != n || j != m {
        return greedy.clone();
    }
    let band: Vec<(usize, usize)> = (0..=n)
        .map(|i| {
            if !near_cost[i] {
                return visited[i];
            }
            let rows = &visited[i.saturating_sub(ZIPPER_BAND)..=(i + ZIPPER_BAND).min(n)];
            let lo = rows.iter().map(|b| b.0).min().unwrap_or(0);
            let hi = rows.iter().map(|b| b.1).max().unwrap_or(m);
            (lo.saturating_sub(ZIPPER_BAND), (hi + ZIPPER_BAND).min(m))
        })
        .collect();
    let n_ring = ring.vertices.len();
    let on_both = |v: usize| ring.vertices[v].lower.is_some() && ring.vertices[v].upper.is_some();
    let rung_ok = |i: usize, j: usize| {
        let (b, t) = (blue[i], red[j]);
        let adjacent = (b + 1) % n_ring == t || (t + 1) % n_ring == b;
        if adjacent && on_both(b) && on_both(t) {
            return false;
        }
        let across = i > 0 && j > 0 && i < n && j < m;
        !(across && (at(b) - at(t)).length() > max_rung)
    };
    // A move from (i, j): along Blue to (i + 1, j) or along Red to (i, j + 1), with its
    // triangle in space, when it passes the exact tests.
    let triangle = |i: usize, j: usize, along_red: bool| -> Option<[DVec3; 3]> {
        let (ni, nj) = if along_red { (i, j + 1) } else { (i + 1, j) };
        if ni > n || nj > m || !rung_ok(ni, nj) {
            return None;
        }
        let tip = (i == 0 && j == 0) || (ni == n && nj == m);
        let flat = if along_red {
            [at(blue[i]), at(red[j + 1]), at(red[j])]
        } else {
            [at(blue[i]), at(blue[i + 1]), at(red[j])]
        };
        if !tip && orient2d(flat[0], flat[1], flat[2]) <= 0.0 {
            return None;
        }
        Some(if along_red {
            [bottom(i), top(j + 1), top(j)]
        } else {
            [bottom(i), bottom(i + 1), top(j)]
        })
    };
    // best[i][j - lo_i][last]: the least cost of a zipper from (0, 0) to (i, j) whose last move
    // was along Blue (0) or Red (1), its last triangle, and the last move before it (`None`
    // at the start).
    #[derive(Clone, Copy)]
    struct Best {
        cost: f64,
        last: [DVec3; 3],
        before: Option<usize>,
    }
    let width = |i: usize| band[i].1 + 1 - band[i].0;
    let mut best: Vec<Vec<[Option<Best>; 2]>> =
        (0..=n).map(|i| vec![[None; 2]; width(i)]).collect();
    let slot = |i: usize, j: usize| -> Option<usize> {
        let (lo, hi) = band[i];
        (j >= lo && j <= hi).then(|| j - lo)
    };
    for i in 0..=n {
        let (lo, hi) = band[i];
        for j in lo..=hi {
            let here = slot(i, j).map(|k| best[i][k]).unwrap_or([None; 2]);
            let start = i == 0 && j == 0;
            for along_red in [false, true] {
                let Some(t) = triangle(i, j, along_red) else {
                    continue;
                };
                let (ni, nj) = if along_red { (i, j + 1) } else { (i + 1, j) };
                let Some(k) = slot(ni, nj) else { continue };
                let candidates: Vec<(f64, Option<[DVec3; 3]>, Option<usize>)> = if start {
                    vec![(0.0, None, None)]
                } else {
                    (0..2)
                        .filter_map(|d| here[d].map(|b| (b.cost, Some(b.last), Some(d))))
                        .collect()
                };
                for (cost, previous, before) in candidates {
                    let total = cost + step_cost(previous.as_ref(), &t, dz);
                    let entry = &mut best[ni][k][usize::from(along_red)];
                    if entry.is_none_or(|e| total < e.cost) {
                        *entry = Some(Best {
                            cost: total,
                            last: t,
                            before,
                        });
                    }
                }
            }
        }
    }
    // Walk back from (n, m) along the cheapest entries' last moves.
    let Some(end) = slot(n, m) else {
        return greedy.clone();
    };
    let mut moves: Vec<bool> = Vec::with_capacity(n + m);
    let mut d = match (0..2)
        .filter_map(|d| best[n][end][d].map(|e| (d, e.cost)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
    {
        Some((d, _)) => Some(d),
        None => return greedy.clone(),
    };
    let (mut i, mut j) = (n, m);
    while let Some(last) = d {
        let Some(entry) = slot(i, j).and_then(|k| best[i][k][last]) else {
            return greedy.clone();
        };
        moves.push(last == 1);
        if last == 1 {
            j -= 1;
        } else {
            i -= 1;
        }
        d = entry.before;
    }
    moves.reverse();
    let (mut i, mut j) = (0usize, 0usize);
    let mut zipper = Vec::with_capacity(moves.len());
    for along_red in moves {
        let b = |k: usize| ZipCorner::bottom(blue[k]);
        let r = |k: usize| ZipCorner::top(red[k]);
        if along_red {
            zipper.push([b(i), r(j + 1), r(j)]);
            j += 1;
        } else {
            zipper.push([b(i), b(i + 1), r(j)]);
            i += 1;
        }
    }
    if i == n && j == m {
        zipper
    } else {
        greedy.clone()
    }
}

/// The smallest angle of a triangle in space, radians (0 for a degenerate one).
pub(crate) fn smallest_angle(t: &[DVec3; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let (u, v) = (t[(k + 1) % 3] - t[k], t[(k + 2) % 3] - t[k]);
            if u.length_squared() == 0.0 || v.length_squared() == 0.0 {
                0.0
            } else {
                u.angle_between(v)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The dihedral angle between two consistently oriented triangles sharing an edge, radians
/// (π where they are flat).
pub(crate) fn dihedral(p: &[DVec3; 3], q: &[DVec3; 3]) -> f64 {
    let normal = |t: &[DVec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]);
    let (a, b) = (normal(p), normal(q));
    std::f64::consts::PI - a.cross(b).length().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata_core::{BoundaryEdge, BoundaryVertex, SegmentRef};

    fn ring(points: &[(f64, f64)], colours: &[Colour]) -> ColouredRing {
        ColouredRing {
            vertices: points
                .iter()
                .map(|&(x, y)| BoundaryVertex {
                    position: DVec2::new(x, y),
                    lower: None,
                    upper: None,
                })
                .collect(),
            edges: colours
                .iter()
                .map(|&colour| BoundaryEdge {
                    colour,
                    segment: SegmentRef {
                        ring: 0,
                        segment: 0,
                    },
                })
                .collect(),
        }
    }

    #[test]
    fn a_thin_lens_zips_into_a_strip_with_vertical_tips() {
        use Colour::{Blue, Red};
        // Counter-clockwise: Blue along the bottom from (0,0) to (4,0), Red back along the top.
        let outer = ring(
            &[
                (0.0, 0.0),
                (1.0, -0.1),
                (2.0, -0.12),
                (3.0, -0.1),
                (4.0, 0.0),
                (2.5, 0.1),
                (1.5, 0.1),
            ],
            &[Blue, Blue, Blue, Blue, Red, Red, Red],
        );
        let lens = ColouredPolygon {
            outer,
            holes: Vec::new(),
        };
        let zipper = zip_lens(&lens, 1.0, 1.0).expect("a thin lens");
        // n + m triangles: 4 Blue edges and 3 Red edges.
        assert_eq!(zipper.len(), 7);
        // Every Blue edge appears once with bottom corners, every Red edge once with top ones.
        let first = zipper[0];
        assert!(first.iter().any(|c| c.vertex == 0 && !c.top));
        assert!(first.iter().any(|c| c.vertex == 0 && c.top));
        // Too wide for the limit: left to STCC.
        assert!(zip_lens(&lens, 1.0, 0.05).is_none());
    }

    /// The cost [`best_zipper`] minimises (shortfalls and rung lengths), of any zipper of `lens`.
    fn cost(lens: &ColouredPolygon, (dz, shift): (f64, DVec2), zipper: &Zipper) -> f64 {
        let triangles: Vec<[DVec3; 3]> = zipper
            .iter()
            .map(|t| t.map(|c| corner_in_space(lens, (dz, shift), &c)))
            .collect();
        (0..triangles.len())
            .map(|s| step_cost(s.checked_sub(1).map(|p| &triangles[p]), &triangles[s], dz))
            .sum()
    }

    #[test]
    fn the_best_zipper_is_a_valid_zipper_no_worse_than_the_greedy_one() {
        use Colour::{Blue, Red};
        // Twenty short Blue edges along the bottom, three long Red ones back along the top,
        // the upper slice three edges' lengths up and shifted sideways: the greedy zipper fans
        // the short edges to the Red corners in needles.
        let mut points: Vec<(f64, f64)> = (0..=20)
            .map(|k| (k as f64 * 0.2, -0.02 * (k * (20 - k)) as f64 / 100.0))
            .collect();
        points.extend([(3.0, 0.15), (1.0, 0.15)]);
        let mut colours = vec![Blue; 20];
        colours.extend([Red; 3]);
        let lens = ColouredPolygon {
            outer: ring(&points, &colours),
            holes: Vec::new(),
        };
        let frame = (3.0, DVec2::new(1.0, 0.0));
        let greedy = zip_lens(&lens, frame.0, 2.0).expect("a thin lens");
        let best = best_zipper(&lens, frame, 2.0, &greedy);
        assert_eq!(best.len(), 20 + 3);
        for k in 0..20 {
            let bottoms = |t: &[ZipCorner; 3]| {
                t.iter()
                    .filter(|c| !c.top)
                    .map(|c| c.vertex)
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                best.iter().filter(|t| bottoms(t) == [k, k + 1]).count(),
                1,
                "Blue edge {k}"
            );
        }
        let last = best.len() - 1;
        for (s, t) in best.iter().enumerate() {
            let [a, b, c] = t.map(|c| lens.outer.vertices[c.vertex].position);
            assert!(
                s == 0 || s == last || orient2d(a, b, c) > 0.0,
                "triangle {s}"
            );
        }
        let (g, b) = (cost(&lens, frame, &greedy), cost(&lens, frame, &best));
        assert!(b <= g, "best {b} against greedy {g}");
        assert!(
            b < g,
            "this lens has a better zipper than the greedy one ({g})"
        );
    }

    #[test]
    fn regions_with_more_runs_or_holes_are_not_lenses() {
        use Colour::{Blue, Red};
        let square = ring(
            &[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
            &[Blue, Red, Blue, Red],
        );
        assert!(chains(&square).is_none());
        let one_colour = ring(&[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], &[Blue, Blue, Blue]);
        assert!(chains(&one_colour).is_none());
    }
}
