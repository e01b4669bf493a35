//! What the optimiser measured and changed.

use std::fmt;

use strata_core::TriMesh;
use strata_core::checks::dihedral_angles;

/// Width of a histogram bin, degrees.
pub const HISTOGRAM_BIN_DEG: f64 = 10.0;

/// One bin of a dihedral-angle histogram: the edges whose angle lies in `[lo_deg, hi_deg)`
/// (the last bin also holds exactly 180°).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistogramBin {
    /// Lower end, degrees.
    pub lo_deg: f64,
    /// Upper end, degrees.
    pub hi_deg: f64,
    /// Edges in the bin.
    pub count: usize,
}

/// Summary of the dihedral angles of a mesh's edges, in **degrees** (180° is flat, 0° a
/// knife-edge fold; ridges and valleys alike, as [`strata_core::checks::EdgeDihedral`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DihedralStats {
    /// Edges measured (those with exactly two consistently oriented triangles).
    pub edges: usize,
    /// Smallest angle.
    pub min_deg: f64,
    /// Mean angle.
    pub mean_deg: f64,
    /// 10th percentile, nearest rank: the `⌈n/10⌉`-th smallest angle.
    pub p10_deg: f64,
    /// Mean of the worst 10 %: the `⌈n/10⌉` smallest angles.
    pub mean_worst_10pct_deg: f64,
    /// 18 bins of 10° from 0° to 180°.
    pub histogram: Vec<HistogramBin>,
}

impl DihedralStats {
    /// Measures every edge of `mesh` with [`strata_core::checks::dihedral_angles`]. This is the
    /// function to run on a fixture before and after optimising. A mesh without edges reads as
    /// flat (180°), as [`strata_core::checks::check_mesh`] does.
    pub fn of_mesh(mesh: &TriMesh) -> DihedralStats {
        DihedralStats::of_sorted(&sorted_angles_deg(mesh))
    }

    /// Summarises a list of angles in degrees.
    pub fn of_degrees(mut angles: Vec<f64>) -> DihedralStats {
        angles.sort_unstable_by(f64::total_cmp);
        DihedralStats::of_sorted(&angles)
    }

    /// Summarises angles in degrees sorted ascending.
    pub(crate) fn of_sorted(angles: &[f64]) -> DihedralStats {
        let bins = (180.0 / HISTOGRAM_BIN_DEG) as usize;
        let mut histogram: Vec<HistogramBin> = (0..bins)
            .map(|b| HistogramBin {
                lo_deg: b as f64 * HISTOGRAM_BIN_DEG,
                hi_deg: (b + 1) as f64 * HISTOGRAM_BIN_DEG,
                count: 0,
            })
            .collect();
        for &a in angles {
            let b = ((a / HISTOGRAM_BIN_DEG).floor().max(0.0) as usize).min(bins - 1);
            histogram[b].count += 1;
        }
        let n = angles.len();
        if n == 0 {
            return DihedralStats {
                edges: 0,
                min_deg: 180.0,
                mean_deg: 180.0,
                p10_deg: 180.0,
                mean_worst_10pct_deg: 180.0,
                histogram,
            };
        }
        let worst = worst_count(n);
        DihedralStats {
            edges: n,
            min_deg: angles[0],
            mean_deg: mean_of_smallest(angles, n),
            p10_deg: angles[worst - 1],
            mean_worst_10pct_deg: mean_of_smallest(angles, worst),
            histogram,
        }
    }
}

/// How many edges "the worst 10 %" of `n` edges are: `⌈n/10⌉`.
fn worst_count(n: usize) -> usize {
    n.div_ceil(10)
}

/// Every dihedral angle of `mesh` in degrees, ascending.
fn sorted_angles_deg(mesh: &TriMesh) -> Vec<f64> {
    let mut angles: Vec<f64> = dihedral_angles(mesh)
        .into_iter()
        .map(|d| d.angle.to_degrees())
        .collect();
    angles.sort_unstable_by(f64::total_cmp);
    angles
}

/// Mean of the `count` smallest of `sorted` (all of them when there are fewer; 180 when none).
fn mean_of_smallest(sorted: &[f64], count: usize) -> f64 {
    let worst = &sorted[..count.min(sorted.len())];
    if worst.is_empty() {
        180.0
    } else {
        worst.iter().sum::<f64>() / worst.len() as f64
    }
}

/// The after-mesh's figures from its angles (degrees, ascending), and the mean of as many of its
/// sharpest edges as the before-mesh's worst 10 % held.
pub(crate) fn after_stats(angles: &[f64], before: &DihedralStats) -> (DihedralStats, f64) {
    let same_count = mean_of_smallest(angles, worst_count(before.edges));
    (DihedralStats::of_sorted(angles), same_count)
}

/// What one pass did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PassStats {
    /// Edges whose dihedral angle was computed and compared with γ: every edge of the mesh.
    pub edges_examined: usize,
    /// Edges below γ.
    pub edges_below_target: usize,
    /// Edges below γ that are locked (contour edges) and were skipped.
    pub edges_locked: usize,
    /// Edges for which Steiner candidates were tried (below γ, unlocked, both faces free).
    pub edges_tried: usize,
    /// Edges removed by an accepted Steiner point (one new vertex each).
    pub edges_improved: usize,
    /// Candidates rejected because the Steiner point was not strictly inside the tetrahedron
    /// of the edge and its opposite vertices (a triangle would flip or degenerate).
    pub candidates_outside: usize,
    /// Candidates rejected because an affected dihedral angle would fall below the old local
    /// minimum (plus `min_gain`).
    pub candidates_no_gain: usize,
    /// Candidates rejected because a new triangle would meet another triangle, or a vertex
    /// would be swallowed by the moved surface.
    pub candidates_intersecting: usize,
}

impl PassStats {
    fn add(&mut self, o: &PassStats) {
        self.edges_examined += o.edges_examined;
        self.edges_below_target += o.edges_below_target;
        self.edges_locked += o.edges_locked;
        self.edges_tried += o.edges_tried;
        self.edges_improved += o.edges_improved;
        self.candidates_outside += o.candidates_outside;
        self.candidates_no_gain += o.candidates_no_gain;
        self.candidates_intersecting += o.candidates_intersecting;
    }
}

/// What [`optimise`](crate::optimise) did to a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimiseReport {
    /// Passes run.
    pub passes: usize,
    /// Edges examined, summed over the passes.
    pub edges_examined: usize,
    /// Edges for which candidates were tried, summed over the passes.
    pub edges_tried: usize,
    /// Edges removed by an accepted move, summed over the passes.
    pub edges_improved: usize,
    /// Steiner points added ([`VertexClass::Optimiser`](strata_core::VertexClass::Optimiser)).
    /// Equal to `edges_improved`: every accepted move adds one vertex.
    pub steiner_added: usize,
    /// Dihedral angles before.
    pub before: DihedralStats,
    /// Dihedral angles after.
    pub after: DihedralStats,
    /// Mean of the after-mesh's `⌈before.edges / 10⌉` sharpest edges: the worst-10 % figure
    /// counted over as many edges as before, so that the edges the optimiser adds (each move
    /// removes one edge and adds four) do not dilute it. Degrees.
    pub after_worst_same_count_deg: f64,
    /// Enclosed volume before ([`strata_core::checks::signed_volume`]).
    pub volume_before: f64,
    /// Enclosed volume after: each move cuts or fills two small tetrahedra.
    pub volume_after: f64,
    /// True when contour edges were not locked (`lock_contours: false`): the output may no
    /// longer contain every input contour as a chain of edges.
    pub unlocked: bool,
    /// Per-pass detail, in order.
    pub per_pass: Vec<PassStats>,
}

impl OptimiseReport {
    pub(crate) fn new(
        before: DihedralStats,
        (after, after_worst_same_count_deg): (DihedralStats, f64),
        volumes: (f64, f64),
        unlocked: bool,
        per_pass: Vec<PassStats>,
    ) -> OptimiseReport {
        let mut total = PassStats::default();
        per_pass.iter().for_each(|p| total.add(p));
        OptimiseReport {
            passes: per_pass.len(),
            edges_examined: total.edges_examined,
            edges_tried: total.edges_tried,
            edges_improved: total.edges_improved,
            steiner_added: total.edges_improved,
            before,
            after,
            after_worst_same_count_deg,
            volume_before: volumes.0,
            volume_after: volumes.1,
            unlocked,
            per_pass,
        }
    }

    /// The gain in the mean of the worst 10 % of edges, degrees (the figure the issue compares
    /// with the paper's 6.79°).
    pub fn worst_10pct_gain_deg(&self) -> f64 {
        self.after.mean_worst_10pct_deg - self.before.mean_worst_10pct_deg
    }

    /// The gain in the mean of the sharpest `⌈before.edges / 10⌉` edges, degrees: the stricter
    /// reading of the worst-10 % gain (see [`OptimiseReport::after_worst_same_count_deg`]).
    pub fn worst_same_count_gain_deg(&self) -> f64 {
        self.after_worst_same_count_deg - self.before.mean_worst_10pct_deg
    }
}

/// A Markdown table row of figures, rounded for documents.
fn row(f: &mut fmt::Formatter<'_>, name: &str, s: &DihedralStats) -> fmt::Result {
    writeln!(
        f,
        "| {name} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
        s.edges, s.min_deg, s.p10_deg, s.mean_worst_10pct_deg, s.mean_deg
    )
}

impl fmt::Display for OptimiseReport {
    /// A Markdown summary: the before/after table, then what changed.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "| | edges | min ° | p10 ° | mean worst 10 % ° | mean ° |"
        )?;
        writeln!(f, "|---|---:|---:|---:|---:|---:|")?;
        row(f, "before", &self.before)?;
        row(f, "after", &self.after)?;
        let dv = if self.volume_before != 0.0 {
            (self.volume_after - self.volume_before) / self.volume_before.abs() * 100.0
        } else {
            0.0
        };
        writeln!(
            f,
            "\n{} passes, {} edges examined, {} tried, {} improved, {} Steiner points; \
             worst-10 % mean {:+.2}° ({:+.2}° over as many edges as before), min {:+.2}°; \
             volume {:+.3} %{}",
            self.passes,
            self.edges_examined,
            self.edges_tried,
            self.edges_improved,
            self.steiner_added,
            self.worst_10pct_gain_deg(),
            self.worst_same_count_gain_deg(),
            self.after.min_deg - self.before.min_deg,
            dv,
            if self.unlocked {
                "; contours UNLOCKED"
            } else {
                ""
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_histogram() {
        let angles: Vec<f64> = (0..20).map(|i| 5.0 + 9.0 * i as f64).collect();
        let s = DihedralStats::of_degrees(angles);
        assert_eq!(s.edges, 20);
        assert_eq!(s.min_deg, 5.0);
        // ⌈20/10⌉ = 2 worst: 5 and 14.
        assert_eq!(s.p10_deg, 14.0);
        assert_eq!(s.mean_worst_10pct_deg, 9.5);
        assert_eq!(s.histogram.len(), 18);
        assert_eq!(s.histogram.iter().map(|b| b.count).sum::<usize>(), 20);
        assert_eq!(s.histogram[0].count, 1);
        assert_eq!(s.histogram[16].count, 1); // 167
        assert_eq!(s.histogram[17].count, 1); // 176
        let flat = DihedralStats::of_degrees(vec![180.0]);
        assert_eq!(flat.histogram[17].count, 1);
        assert_eq!(DihedralStats::of_degrees(Vec::new()).min_deg, 180.0);
    }
}
