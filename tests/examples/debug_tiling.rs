use geo::{Area, BooleanOps};
use strata::{Options, reconstruct};
use strata_tests::invariants::slice_region;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let layer: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let stack = if let Some(seed) = path.strip_prefix("seed:") {
        {
            let n: usize = std::env::var("OBJECTS")
                .map(|v| v.parse().unwrap())
                .unwrap_or(1);
            strata_tests::generate::stack(seed.parse().unwrap(), n, 1).0
        }
    } else {
        strata::io::read_contours_json(std::path::Path::new(&path))
            .unwrap()
            .stack
    };
    let caps = if std::env::var("TENT").is_ok() {
        strata::Caps::Tent
    } else {
        strata::Caps::Flat
    };
    let r = reconstruct(
        &stack,
        &Options {
            keep_diagnostics: true,
            caps,
            ..Options::default()
        },
    )
    .unwrap();
    let o = &r.objects[std::env::var("OBJECT")
        .map(|v| v.parse().unwrap())
        .unwrap_or(0)];
    let d = o.diagnostics.as_ref().unwrap();
    let (lo, up) = (&d.slices[layer], &d.slices[layer + 1]);
    let ov = &d.layers[layer];
    let fa: f64 = ov.falling.iter().map(|p| p.area()).sum();
    let ra: f64 = ov.rising.iter().map(|p| p.area()).sum();
    let (pl, pu) = (slice_region(lo), slice_region(up));
    println!("overlay falling {fa} rising {ra}");
    println!(
        "geo falling {} rising {}",
        pl.difference(&pu).unsigned_area(),
        pu.difference(&pl).unsigned_area()
    );
    println!(
        "slice areas normalised {} {} geo {} {}",
        lo.area(),
        up.area(),
        pl.unsigned_area(),
        pu.unsigned_area()
    );
    for (i, p) in ov.falling.iter().enumerate() {
        let t = strata::stcc::triangulate_region(p, &Default::default()).unwrap();
        let ta: f64 = t
            .triangles
            .iter()
            .map(|tr| {
                let [a, b, c] = tr.vertices.map(|v| t.vertices[v as usize].position);
                (b - a).perp_dot(c - a) / 2.0
            })
            .sum();
        println!(
            "falling {i}: poly area {} tri area {ta} holes {} verts {}",
            p.area(),
            p.holes.len(),
            p.vertex_count()
        );
    }
    println!("layer report {:?}", o.report.layers[layer]);
    let m = &o.mesh;
    let (mut flat, mut upa, mut down, mut vert) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for t in 0..m.triangle_count() {
        let [a, b, c] = m.corners(t);
        let w = |z: f64| z >= lo.z && z <= up.z;
        if !(w(a.z) && w(b.z) && w(c.z)) {
            continue;
        }
        let area = (b - a).truncate().perp_dot((c - a).truncate()) / 2.0;
        if a.z == b.z && b.z == c.z {
            flat += area;
            if area != 0.0 {
                let tri = m.triangles[t];
                println!(
                    "flat {t}: {:?} {:?} area {area}",
                    [a, b, c],
                    tri.map(|v| m.classes[v as usize])
                );
            }
            continue;
        }
        if area > 0.0 {
            upa += area
        } else if area < 0.0 {
            down -= area
        } else {
            vert += 1
        }
    }
    println!("mesh: flat {flat} up {upa} down {down} vertical {vert}");
}
#[allow(dead_code)]
fn unused() {}
