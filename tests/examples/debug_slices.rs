//! Prints the normalised rings of slices k, k+1 of a generated case near a point.
use strata::{Options, reconstruct};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let seed: u64 = a[1].parse().unwrap();
    let k: usize = a[2].parse().unwrap();
    let (x, y, r): (f64, f64, f64) = (a[3].parse().unwrap(), a[4].parse().unwrap(), a[5].parse().unwrap());
    let stack = strata_tests::generate::stack(seed, 1, 1).0;
    let res = reconstruct(&stack, &Options { keep_diagnostics: true, ..Options::default() }).unwrap();
    let d = res.objects[0].diagnostics.as_ref().unwrap();
    for s in [k, k + 1] {
        println!("slice {s} z {}", d.slices[s].z);
        for (ri, ring) in d.slices[s].rings.iter().enumerate() {
            let near: Vec<(usize, (f64, f64))> = ring.iter().enumerate().filter(|(_, p)| (p.x - x).abs() < r && (p.y - y).abs() < r).map(|(i, p)| (i, (p.x, p.y))).collect();
            if !near.is_empty() { println!("  ring {ri} (len {}): {:?}", ring.len(), near); }
        }
    }
    let o = &d.layers[k];
    for (name, list) in [("falling", &o.falling), ("rising", &o.rising)] {
        for (i, p) in list.iter().enumerate() {
            for ring in p.rings() {
                for (j, v) in ring.vertices.iter().enumerate() {
                    if (v.position.x - x).abs() < r && (v.position.y - y).abs() < r {
                        println!("{name} {i} vertex {j} {:?} lower {:?} upper {:?} colours {:?}", v.position, v.lower, v.upper, ring.colours_at(j));
                    }
                }
            }
        }
    }
    for w in &o.walls {
        if (w.start.position.x - x).abs() < r && (w.start.position.y - y).abs() < r || (w.end.position.x - x).abs() < r && (w.end.position.y - y).abs() < r {
            println!("wall {:?} -> {:?}  lower {:?} upper {:?} | start {:?}/{:?} end {:?}/{:?}", w.start.position, w.end.position, w.lower, w.upper, w.start.lower, w.start.upper, w.end.lower, w.end.upper);
        }
    }
}
