//! A uniform grid of triangle bounding boxes: the broad phase of the intersection tests.
//!
//! The grid is only a filter. It may report a triangle that is nowhere near the box asked
//! about (a stale or coarse entry), never miss one whose bounding box overlaps it: cell indices
//! are a monotone function of the coordinates, so overlapping boxes always share a cell. The
//! verdicts themselves come from the exact predicates.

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
            cell_per_median_extent: 3.0,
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

/// A bounding box in `f32`, rounded outward: it contains the `f64` box it stands for, so a
/// test against it can only err towards "overlaps". Half the memory of the `f64` box, and one
/// cache line per triangle instead of three vertex loads.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CoarseBox {
    lo: [f32; 3],
    hi: [f32; 3],
}

/// The largest `f32` not above `x` (for finite and infinite `x`).
fn f32_at_most(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) <= x {
        y
    } else if y > 0.0 {
        f32::from_bits(y.to_bits() - 1)
    } else if y == 0.0 {
        -f32::from_bits(1)
    } else {
        f32::from_bits(y.to_bits() + 1)
    }
}

/// The smallest `f32` not below `x`.
fn f32_at_least(x: f64) -> f32 {
    -f32_at_most(-x)
}

impl CoarseBox {
    fn new((lo, hi): (DVec3, DVec3)) -> CoarseBox {
        CoarseBox {
            lo: [0, 1, 2].map(|a| f32_at_most(lo[a])),
            hi: [0, 1, 2].map(|a| f32_at_least(hi[a])),
        }
    }

    fn overlaps(&self, (lo, hi): (DVec3, DVec3)) -> bool {
        (0..3).all(|a| f64::from(self.lo[a]) <= hi[a] && lo[a] <= f64::from(self.hi[a]))
    }
}

/// One grid entry: a triangle and its coarse box, stored together so that a query reads its
/// cells sequentially.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    triangle: u32,
    bbox: CoarseBox,
}

/// Triangles binned by the grid cells their bounding boxes overlap.
pub struct SpatialGrid {
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
    /// Compressed rows: the entries of cell `c` are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<Entry>,
    /// Entries inserted after the build, by cell.
    added: Vec<Vec<Entry>>,
    /// One bit per cell: does `added` hold anything there? (Small enough to stay in cache.)
    has_added: Vec<u64>,
    /// How many entries `added` holds.
    added_count: usize,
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
            added: Vec::new(),
            has_added: Vec::new(),
            added_count: 0,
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
        let blank = Entry {
            triangle: 0,
            bbox: CoarseBox::new((DVec3::ZERO, DVec3::ZERO)),
        };
        let mut items = vec![blank; count[cells] as usize];
        for (t, b) in boxes.iter().enumerate() {
            let entry = Entry {
                triangle: t as u32,
                bbox: CoarseBox::new(*b),
            };
            grid.for_each_cell(*b, |c| {
                items[fill[c] as usize] = entry;
                fill[c] += 1;
            });
        }
        grid.start = count;
        grid.items = items;
        grid.added = vec![Vec::new(); cells];
        grid.has_added = vec![0; cells.div_ceil(64)];
        grid
    }

    /// True when more entries were inserted since the build than it made: time to rebuild.
    pub fn is_stale(&self) -> bool {
        self.added_count > self.items.len()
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
        let entry = Entry {
            triangle: t,
            bbox: CoarseBox::new(b),
        };
        let mut cells = Vec::new();
        self.for_each_cell(b, |c| cells.push(c));
        self.added_count += cells.len();
        for c in cells {
            self.added[c].push(entry);
            self.has_added[c / 64] |= 1 << (c % 64);
        }
    }

    /// Fills `out` with every triangle (once, ascending) whose box may overlap box `b`: a
    /// superset of those whose bounding boxes do.
    pub fn near(&self, b: (DVec3, DVec3), out: &mut Vec<u32>) {
        out.clear();
        let mut take = |e: &Entry| {
            if e.bbox.overlaps(b) {
                out.push(e.triangle);
            }
        };
        self.for_each_cell(b, |c| {
            let (s, e) = (self.start[c] as usize, self.start[c + 1] as usize);
            self.items[s..e].iter().for_each(&mut take);
            if self.has_added[c / 64] & (1 << (c % 64)) != 0 {
                self.added[c].iter().for_each(&mut take);
            }
        });
        out.sort_unstable();
        out.dedup();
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
        let mut found = Vec::new();
        grid.near(query, &mut found);
        found.iter().for_each(|&t| near[t as usize] = true);
        for (t, &found) in near.iter().enumerate() {
            if boxes_overlap(bounding_box(&mesh.corners(t)), query) {
                assert!(found, "triangle {t} missed");
            }
        }
        assert!(near.iter().filter(|&&n| !n).count() > mesh.triangles.len() / 2);
    }

    #[test]
    fn coarse_boxes_contain_the_exact_ones() {
        for x in [0.1, -0.1, 0.0, 1e-300, -1e-300, 3.0, 1e39, -1e39, f64::MAX] {
            assert!(
                f64::from(f32_at_most(x)) <= x && f64::from(f32_at_least(x)) >= x,
                "{x}"
            );
        }
    }

    #[test]
    fn inserted_triangles_are_found() {
        let mesh = torus(3.0, 1.0, 8, 6);
        let mut grid = SpatialGrid::build(&mesh, GridSizing::default());
        let b = (DVec3::splat(-0.1), DVec3::splat(0.1));
        grid.insert(999, b);
        let mut found = Vec::new();
        grid.near((DVec3::ZERO, DVec3::ZERO), &mut found);
        assert!(found.contains(&999));
    }
}
