//! A uniform grid of triangle bounding boxes: the broad phase of the intersection tests.
//!
//! The grid is only a filter. It may report a triangle that is nowhere near the box asked
//! about (a stale or coarse entry), never miss one whose bounding box overlaps it: cell indices
//! are a monotone function of the coordinates, so overlapping boxes always share a cell. The
//! verdicts themselves come from the exact predicates.

use std::collections::HashMap;

use strata_core::{DVec3, TriMesh};

/// How the grid picks its cell size. Performance knobs only: they cannot change any verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSizing {
    /// Cell edge as a multiple of the median triangle extent (the largest side of its bounding
    /// box).
    pub cell_per_median_extent: f64,
    /// Upper bound on the number of cells per triangle; the cells grow until it holds.
    pub max_cells_per_triangle: f64,
}

impl Default for GridSizing {
    fn default() -> Self {
        GridSizing {
            cell_per_median_extent: 1.5,
            max_cells_per_triangle: 4.0,
        }
    }
}

/// The axis-aligned bounding box of some points.
pub fn bounding_box(points: &[DVec3]) -> (DVec3, DVec3) {
    points.iter().fold((points[0], points[0]), |(lo, hi), &p| {
        (lo.min(p), hi.max(p))
    })
}

/// Closed boxes overlap. Pure comparisons of input coordinates: exact.
pub fn boxes_overlap(a: (DVec3, DVec3), b: (DVec3, DVec3)) -> bool {
    a.0.x <= b.1.x
        && b.0.x <= a.1.x
        && a.0.y <= b.1.y
        && b.0.y <= a.1.y
        && a.0.z <= b.1.z
        && b.0.z <= a.1.z
}

/// Triangles binned by the grid cells their bounding boxes overlap.
pub struct SpatialGrid {
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
    /// Compressed rows: the triangles of cell `c` are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
    /// Triangles inserted after the build, by cell. Looked up, never iterated.
    added: HashMap<usize, Vec<u32>>,
}

impl SpatialGrid {
    /// Bins every triangle of `mesh`. The mesh's indices must be valid.
    pub fn build(mesh: &TriMesh, sizing: GridSizing) -> SpatialGrid {
        let boxes: Vec<(DVec3, DVec3)> = (0..mesh.triangles.len())
            .map(|t| bounding_box(&mesh.corners(t)))
            .collect();
        let (lo, hi) = mesh.bounds().unwrap_or((DVec3::ZERO, DVec3::ZERO));
        let span = (hi - lo).max_element();
        let mut extents: Vec<f64> = boxes.iter().map(|b| (b.1 - b.0).max_element()).collect();
        let median = if extents.is_empty() {
            0.0
        } else {
            let mid = extents.len() / 2;
            *extents.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let mut cell = median * sizing.cell_per_median_extent;
        if !(cell.is_finite() && cell > 0.0) {
            cell = if span > 0.0 && span.is_finite() {
                span / 64.0
            } else {
                1.0
            };
        }
        let max_cells = (boxes.len() as f64 * sizing.max_cells_per_triangle).max(64.0);
        let dims_for = |cell: f64| {
            let n = |extent: f64| ((extent / cell).floor() as usize).saturating_add(1);
            [n(hi.x - lo.x), n(hi.y - lo.y), n(hi.z - lo.z)]
        };
        let mut dims = dims_for(cell);
        while (dims[0] as f64) * (dims[1] as f64) * (dims[2] as f64) > max_cells {
            cell *= 1.5;
            dims = dims_for(cell);
        }
        let mut grid = SpatialGrid {
            lo,
            cell,
            dims,
            start: Vec::new(),
            items: Vec::new(),
            added: HashMap::new(),
        };
        let cells = dims[0] * dims[1] * dims[2];
        let mut count = vec![0u32; cells + 1];
        for b in &boxes {
            grid.for_each_cell(*b, |c| count[c + 1] += 1);
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[cells] as usize];
        for (t, b) in boxes.iter().enumerate() {
            grid.for_each_cell(*b, |c| {
                items[fill[c] as usize] = t as u32;
                fill[c] += 1;
            });
        }
        grid.start = count;
        grid.items = items;
        grid
    }

    fn cell_range(&self, x: f64, lo: f64, dim: usize) -> usize {
        let i = ((x - lo) / self.cell).floor();
        if i <= 0.0 {
            0
        } else {
            (i as usize).min(dim - 1)
        }
    }

    fn for_each_cell(&self, (lo, hi): (DVec3, DVec3), mut f: impl FnMut(usize)) {
        let r = |axis: usize| {
            (
                self.cell_range(lo[axis], self.lo[axis], self.dims[axis]),
                self.cell_range(hi[axis], self.lo[axis], self.dims[axis]),
            )
        };
        let (x, y, z) = (r(0), r(1), r(2));
        for k in z.0..=z.1 {
            for j in y.0..=y.1 {
                for i in x.0..=x.1 {
                    f((k * self.dims[1] + j) * self.dims[0] + i);
                }
            }
        }
    }

    /// Adds triangle `t` with bounding box `b` (a new triangle, or an old one with a new shape;
    /// its old entries stay, which costs time, never correctness).
    pub fn insert(&mut self, t: u32, b: (DVec3, DVec3)) {
        let mut cells = Vec::new();
        self.for_each_cell(b, |c| cells.push(c));
        for c in cells {
            self.added.entry(c).or_default().push(t);
        }
    }

    /// Calls `f` for every triangle binned in a cell that box `b` overlaps, possibly more than
    /// once for one triangle.
    pub fn for_each_near(&self, b: (DVec3, DVec3), mut f: impl FnMut(u32)) {
        self.for_each_cell(b, |c| {
            let (s, e) = (self.start[c] as usize, self.start[c + 1] as usize);
            self.items[s..e].iter().for_each(|&t| f(t));
            if let Some(more) = self.added.get(&c) {
                more.iter().for_each(|&t| f(t));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use strata_core::checks::samples::torus;

    #[test]
    fn every_overlapping_triangle_is_reported() {
        let mesh = torus(3.0, 1.0, 24, 12);
        let grid = SpatialGrid::build(&mesh, GridSizing::default());
        let query = (DVec3::new(2.0, -0.5, -0.2), DVec3::new(3.1, 0.7, 0.4));
        let mut near = vec![false; mesh.triangles.len()];
        grid.for_each_near(query, |t| near[t as usize] = true);
        for (t, &found) in near.iter().enumerate() {
            if boxes_overlap(bounding_box(&mesh.corners(t)), query) {
                assert!(found, "triangle {t} missed");
            }
        }
        assert!(near.iter().filter(|&&n| !n).count() > mesh.triangles.len() / 2);
    }

    #[test]
    fn inserted_triangles_are_found() {
        let mesh = torus(3.0, 1.0, 8, 6);
        let mut grid = SpatialGrid::build(&mesh, GridSizing::default());
        let b = (DVec3::splat(-0.1), DVec3::splat(0.1));
        grid.insert(999, b);
        let mut found = Vec::new();
        grid.for_each_near((DVec3::ZERO, DVec3::ZERO), |t| found.push(t));
        assert!(found.contains(&999));
    }
}
