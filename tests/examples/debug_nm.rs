//! Prints the non-manifold edges of a generated case.
use strata::{Options, reconstruct};
fn main() {
    let seed: u64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let objects: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1);
    let stack = strata_tests::generate::stack(seed, objects, 1).0;
    let r = reconstruct(
        &stack,
        &Options {
            keep_diagnostics: true,
            ..Options::default()
        },
    )
    .unwrap();
    for o in &r.objects {
        println!("touching split {} shared {}", o.report.touching_vertices_split, o.report.touching_edges);
        let mut again = o.mesh.clone();
        println!("again: {:?}", strata::lift::separate_sheets(&mut again));
        let m = &o.mesh;
        for e in strata::core::checks::edge_uses(m) {
            if e.uses.len() > 2 {
                let [a, b] = e.edge;
                println!(
                    "{}: edge {:?} - {:?} used by {}: classes {:?} {:?}",
                    o.name,
                    m.positions[a as usize],
                    m.positions[b as usize],
                    e.uses.len(),
                    m.classes[a as usize],
                    m.classes[b as usize]
                );
                for (t, _) in &e.uses {
                    println!("   tri {:?}", m.corners(*t as usize));
                }
            }
        }
    }
}
