//! Where the painter's order can go wrong, and the cure: cutting large triangles into pieces.
//!
//! Painting by centroid depth is right for two triangles whose depth ranges do not overlap, and
//! for two that do not overlap on screen. It goes wrong when a large triangle overlaps, on
//! screen and in depth, another triangle that is in front of part of it and behind its centroid
//! (a big flat cap beside a wall of small triangles, or two objects that interpenetrate). Such
//! a large triangle is cut into pieces no longer than [`RenderOptions::max_overlap_piece_px`]
//! on screen, each sorted by its own centroid, so that any mistake is at most that big.
//! Triangles that overlap nothing keep their single polygon (a cube stays six faces).
//!
//! [`RenderOptions::max_overlap_piece_px`]: super::RenderOptions::max_overlap_piece_px

use strata::core::DVec2;

use super::scene::Facet;

/// Screen bounds and depth range of a facet.
#[derive(Debug, Clone, Copy)]
struct Extent {
    lo: DVec2,
    hi: DVec2,
    near: f64,
    far: f64,
}

impl Extent {
    fn of(facet: &Facet) -> Extent {
        let [a, b, c] = facet.corners;
        let [p, q, r] = facet.depths;
        Extent {
            lo: a.min(b).min(c),
            hi: a.max(b).max(c),
            near: p.max(q).max(r),
            far: p.min(q).min(r),
        }
    }

    /// The boxes overlap with positive area and the depth ranges with positive length.
    fn may_conflict(&self, other: &Extent) -> bool {
        self.lo.x < other.hi.x
            && other.lo.x < self.hi.x
            && self.lo.y < other.hi.y
            && other.lo.y < self.hi.y
            && self.far < other.near
            && other.far < self.near
    }
}

fn longest_edge(facet: &Facet) -> f64 {
    let [a, b, c] = facet.corners;
    a.distance(b).max(b.distance(c)).max(c.distance(a))
}

/// Screen overlaps thinner than this (pixels) count as touching: two triangles sharing an
/// edge project onto its normal with a rounding-sized overlap, and a thousandth of a pixel is
/// invisible. Only the picture depends on it, never the mesh.
const TOUCHING_PX: f64 = 1e-3;

/// True when the interiors of two screen triangles overlap (separating axis test over the six
/// edge normals; touching along an edge or at a point is not overlapping).
fn interiors_overlap(p: &[DVec2; 3], q: &[DVec2; 3]) -> bool {
    for triangle in [p, q] {
        for i in 0..3 {
            let edge = triangle[(i + 1) % 3] - triangle[i];
            let axis = edge.perp().normalize_or_zero();
            if axis == DVec2::ZERO {
                continue;
            }
            let project = |t: &[DVec2; 3]| {
                let d = t.map(|v| v.dot(axis));
                (d[0].min(d[1]).min(d[2]), d[0].max(d[1]).max(d[2]))
            };
            let ((p_lo, p_hi), (q_lo, q_hi)) = (project(p), project(q));
            if p_hi <= q_lo + TOUCHING_PX || q_hi <= p_lo + TOUCHING_PX {
                return false;
            }
        }
    }
    true
}

/// Cuts every facet longer than `max_piece_px` that may be painted in the wrong order into
/// pieces of at most `max_piece_px`. A `max_piece_px` of zero or less cuts nothing.
pub(super) fn split_overlapping(facets: Vec<Facet>, max_piece_px: f64) -> Vec<Facet> {
    if max_piece_px <= 0.0 || !facets.iter().any(|f| longest_edge(f) > max_piece_px) {
        return facets;
    }
    let extents: Vec<Extent> = facets.iter().map(Extent::of).collect();
    let grid = Grid::new(&extents, max_piece_px);
    let mut out = Vec::with_capacity(facets.len());
    for (i, facet) in facets.iter().enumerate() {
        if longest_edge(facet) > max_piece_px && grid.conflicts(i, &facets, &extents) {
            cut(*facet, max_piece_px, &mut out);
        } else {
            out.push(*facet);
        }
    }
    out
}

/// Cuts a facet at its edge midpoints into four, recursively, until no piece is longer than
/// `max_piece_px`.
fn cut(facet: Facet, max_piece_px: f64, out: &mut Vec<Facet>) {
    // Each halving halves the longest edge, so this depth suffices for any finite triangle in
    // a picture of at most 2^14 pixels a side; it also bounds the work.
    const MAX_DEPTH: u32 = 24;
    let mut stack = vec![(facet, 0u32)];
    while let Some((f, depth)) = stack.pop() {
        if depth >= MAX_DEPTH || longest_edge(&f) <= max_piece_px {
            out.push(f);
            continue;
        }
        let [a, b, c] = f.corners;
        let [da, db, dc] = f.depths;
        let (ab, bc, ca) = ((a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0);
        let (dab, dbc, dca) = ((da + db) / 2.0, (db + dc) / 2.0, (dc + da) / 2.0);
        // Outline bits: edge 0 is a→b, 1 is b→c, 2 is c→a.
        let bit = |i: u8| f.outline & (1 << i) != 0;
        let mask =
            |e0: bool, e1: bool, e2: bool| u8::from(e0) | u8::from(e1) << 1 | u8::from(e2) << 2;
        let pieces = [
            ([a, ab, ca], [da, dab, dca], mask(bit(0), false, bit(2))),
            ([ab, b, bc], [dab, db, dbc], mask(bit(0), bit(1), false)),
            ([ca, bc, c], [dca, dbc, dc], mask(false, bit(1), bit(2))),
            ([ab, bc, ca], [dab, dbc, dca], 0),
        ];
        // Pushed in reverse, so pieces come out in the order listed.
        for (corners, depths, outline) in pieces.into_iter().rev() {
            stack.push((
                Facet {
                    corners,
                    depths,
                    outline,
                    ..f
                },
                depth + 1,
            ));
        }
    }
}

/// A uniform grid of screen cells listing the facets whose boxes meet each cell.
struct Grid {
    origin: DVec2,
    cell: f64,
    columns: usize,
    rows: usize,
    /// Facet indices per cell, cell `row * columns + column`.
    cells: Vec<Vec<u32>>,
}

impl Grid {
    /// Cells on a side at most, so that a huge picture does not make a huge grid.
    const MAX_CELLS_PER_SIDE: usize = 512;

    fn new(extents: &[Extent], cell_px: f64) -> Grid {
        let lo = extents
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, e| m.min(e.lo));
        let hi = extents
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, e| m.max(e.hi));
        let size = (hi - lo).max(DVec2::ONE);
        let cell = (4.0 * cell_px)
            .max(size.x / Self::MAX_CELLS_PER_SIDE as f64)
            .max(size.y / Self::MAX_CELLS_PER_SIDE as f64);
        let columns = ((size.x / cell).ceil() as usize).clamp(1, Self::MAX_CELLS_PER_SIDE);
        let rows = ((size.y / cell).ceil() as usize).clamp(1, Self::MAX_CELLS_PER_SIDE);
        let mut grid = Grid {
            origin: lo,
            cell,
            columns,
            rows,
            cells: vec![Vec::new(); columns * rows],
        };
        for (i, e) in extents.iter().enumerate() {
            let (c0, r0, c1, r1) = grid.span(e);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    grid.cells[r * columns + c].push(i as u32);
                }
            }
        }
        grid
    }

    /// The cell columns and rows an extent covers.
    fn span(&self, e: &Extent) -> (usize, usize, usize, usize) {
        let index =
            |x: f64, count: usize| ((x / self.cell).floor().max(0.0) as usize).min(count - 1);
        let lo = e.lo - self.origin;
        let hi = e.hi - self.origin;
        (
            index(lo.x, self.columns),
            index(lo.y, self.rows),
            index(hi.x, self.columns),
            index(hi.y, self.rows),
        )
    }

    /// True when facet `i` overlaps another facet on screen and in depth.
    fn conflicts(&self, i: usize, facets: &[Facet], extents: &[Extent]) -> bool {
        let e = &extents[i];
        let (c0, r0, c1, r1) = self.span(e);
        for r in r0..=r1 {
            for c in c0..=c1 {
                for &j in &self.cells[r * self.columns + c] {
                    let j = j as usize;
                    if j != i
                        && e.may_conflict(&extents[j])
                        && interiors_overlap(&facets[i].corners, &facets[j].corners)
                    {
                        return true;
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facet(corners: [[f64; 2]; 3], depths: [f64; 3]) -> Facet {
        Facet {
            corners: corners.map(|[x, y]| DVec2::new(x, y)),
            depths,
            object: 0,
            triangle: 0,
            colour: [0, 0, 0],
            outline: 0b111,
        }
    }

    #[test]
    fn neighbours_sharing_an_edge_do_not_overlap() {
        let p = [DVec2::ZERO, DVec2::new(10.0, 0.0), DVec2::new(0.0, 10.0)];
        let q = [
            DVec2::new(10.0, 0.0),
            DVec2::new(10.0, 10.0),
            DVec2::new(0.0, 10.0),
        ];
        assert!(!interiors_overlap(&p, &q));
        let r = [
            DVec2::new(1.0, 1.0),
            DVec2::new(20.0, 1.0),
            DVec2::new(1.0, 20.0),
        ];
        assert!(interiors_overlap(&p, &r));
        assert!(interiors_overlap(&q, &r));
    }

    #[test]
    fn only_large_conflicting_facets_are_cut() {
        // A big triangle, and a small one over its middle at a depth inside its range.
        let big = facet([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]], [0.0, 10.0, 10.0]);
        let small = facet([[20.0, 20.0], [24.0, 20.0], [20.0, 24.0]], [5.0; 3]);
        let behind = facet([[20.0, 20.0], [24.0, 20.0], [20.0, 24.0]], [-5.0; 3]);
        let apart = facet([[200.0, 200.0], [204.0, 200.0], [200.0, 204.0]], [5.0; 3]);
        assert_eq!(split_overlapping(vec![big, small], 8.0).len(), 1 + 1024);
        assert_eq!(split_overlapping(vec![big, behind], 8.0).len(), 2);
        assert_eq!(split_overlapping(vec![big, apart], 8.0).len(), 2);
        assert_eq!(split_overlapping(vec![big, small], 0.0).len(), 2);
        // Pieces cover the triangle: their areas add up, their outlines are the original's.
        let pieces = split_overlapping(vec![big, small], 8.0);
        let area = |f: &Facet| {
            let [a, b, c] = f.corners;
            (b - a).perp_dot(c - a).abs() / 2.0
        };
        let total: f64 = pieces.iter().map(area).sum();
        assert!((total - area(&big) - area(&small)).abs() < 1e-6);
        assert!(pieces.iter().all(|f| longest_edge(f) <= 8.0 + 1e-9));
        let outlined: usize = pieces.iter().map(|f| f.outline.count_ones() as usize).sum();
        // Five cuts: 32 pieces along each of the 3 edges, plus the small triangle's 3.
        assert_eq!(outlined, 3 * 32 + 3);
    }
}
