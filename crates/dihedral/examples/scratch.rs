use strata_dihedral::{OptimiseOptions, measure, samples};
fn main() {
    for (name, mesh) in samples::fixtures() {
        for g in [90.0, 100.0, 110.0, 120.0, 135.0] {
            let mut line = format!("{name:20} γ={g:3}:");
            for p in [1, 2, 3, 4, 6] {
                let mut o = OptimiseOptions::default();
                o.target_angle = f64::to_radians(g);
                o.max_passes = p;
                let (r, _) = measure(&mesh, &o).unwrap();
                line += &format!(" | p{p} +{:.0}% min {:.1}→{:.1} w {:+.1} s {:+.1}",
                    100.0 * r.steiner_added as f64 * 2.0 / mesh.triangles.len() as f64,
                    r.before.min_deg, r.after.min_deg, r.worst_10pct_gain_deg(), r.worst_same_count_gain_deg());
            }
            println!("{line}");
        }
    }
}
