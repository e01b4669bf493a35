//! Shared helpers of the integration tests.
//! Hand-made coloured regions and canonical listings.
#![allow(dead_code)]

use strata_core::{
    BoundaryEdge, BoundaryVertex, Colour, ColouredPolygon, ColouredRing, ContourPoint, DVec2,
    RegionTriangulation, SegmentRef,
};
use strata_stcc::{StccOptions, check};

/// A ring through `points` whose edge `i` (from point `i` to `i + 1`) has colour `colours[i]`.
/// Contour places follow the colours: a vertex lies on the lower contour when a blue edge
/// touches it, on the upper when a red one does.
pub fn ring(ring_index: u32, points: &[DVec2], colours: &[Colour]) -> ColouredRing {
    let n = points.len();
    assert_eq!(colours.len(), n);
    let place = |i: usize| ContourPoint::Vertex {
        ring: ring_index,
        vertex: i as u32,
    };
    let vertices = (0..n)
        .map(|i| {
            let around = [colours[(i + n - 1) % n], colours[i]];
            BoundaryVertex {
                position: points[i],
                lower: around.contains(&Colour::Blue).then(|| place(i)),
                upper: around.contains(&Colour::Red).then(|| place(i)),
            }
        })
        .collect();
    let edges = colours
        .iter()
        .enumerate()
        .map(|(i, &colour)| BoundaryEdge {
            colour,
            segment: SegmentRef {
                ring: ring_index,
                segment: i as u32,
            },
        })
        .collect();
    ColouredRing { vertices, edges }
}

/// Points from integer-ish pairs.
pub fn pts(xy: &[(f64, f64)]) -> Vec<DVec2> {
    xy.iter().map(|&(x, y)| DVec2::new(x, y)).collect()
}

/// One ring given as its points and its edges' colours.
pub type RingSpec<'a> = (&'a [(f64, f64)], &'a [Colour]);

/// A region from its outer ring and holes.
pub fn region(outer: RingSpec<'_>, holes: &[RingSpec<'_>]) -> ColouredPolygon {
    ColouredPolygon {
        outer: ring(0, &pts(outer.0), outer.1),
        holes: holes
            .iter()
            .enumerate()
            .map(|(k, (p, c))| ring(k as u32 + 1, &pts(p), c))
            .collect(),
    }
}

/// T1 and T2 of `region`, with every checker run on both.
pub fn triangulate_checked(region: &ColouredPolygon) -> (RegionTriangulation, RegionTriangulation) {
    let t1 = strata_stcc::triangulate_plain(region).expect("T1");
    check::check_plain(region, &t1).expect("T1 passes its checks");
    let options = StccOptions::default();
    let t2 = strata_stcc::triangulate_region(region, &options).expect("T2");
    check::check_all(region, &t2, options.junction_rule).expect("T2 passes every check");
    (t1, t2)
}

/// A canonical listing of a triangulation: boundary vertices by index, Steiner points renamed
/// `s0, s1, …` in order of position (so the listing does not depend on the order in which they
/// were created), then triangles rotated to start at their smallest name, sorted, with their
/// boundary tags; then the stats, rounded.
pub fn listing(tri: &RegionTriangulation) -> String {
    let boundary = tri
        .vertices
        .iter()
        .take_while(|v| v.colour != strata_core::VertexColour::Green)
        .count();
    let mut greens: Vec<usize> = (boundary..tri.vertices.len()).collect();
    greens.sort_by(|&a, &b| {
        let (p, q) = (tri.vertices[a].position, tri.vertices[b].position);
        p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y))
    });
    let mut name = vec![String::new(); tri.vertices.len()];
    for (i, n) in name.iter_mut().enumerate().take(boundary) {
        *n = format!("v{i}");
    }
    for (k, &g) in greens.iter().enumerate() {
        name[g] = format!("s{k}");
    }
    let mut out = String::new();
    let mut order: Vec<usize> = (0..boundary).collect();
    order.extend(&greens);
    for i in order {
        let v = &tri.vertices[i];
        out += &format!(
            "{} ({:.4}, {:.4}) {:?}\n",
            name[i],
            v.position.x + 0.0,
            v.position.y + 0.0,
            v.colour
        );
    }
    // Sort key: boundary vertices before Steiner points, then by number.
    let key = |v: u32| {
        let s = &name[v as usize];
        (s.starts_with('s'), s[1..].parse::<usize>().unwrap_or(0))
    };
    let mut triangles: Vec<String> = tri
        .triangles
        .iter()
        .map(|t| {
            let k = (0..3).min_by_key(|&k| key(t.vertices[k])).unwrap_or(0);
            let v = [0, 1, 2].map(|j| name[t.vertices[(k + j) % 3] as usize].clone());
            let b = [0, 1, 2].map(|j| match t.boundary[(k + j) % 3] {
                Some(Colour::Blue) => "B",
                Some(Colour::Red) => "R",
                None => "-",
            });
            format!(
                "t {:>3} {:>3} {:>3}  {}{}{}",
                v[0], v[1], v[2], b[0], b[1], b[2]
            )
        })
        .collect();
    triangles.sort();
    for t in triangles {
        out += &t;
        out.push('\n');
    }
    let s = &tri.stats;
    out += &format!(
        "alpha_t1 {:.4}° min_angle_t2 {:.4}° midpoints {} repairs {} extra {}\n",
        s.alpha_t1.to_degrees(),
        s.min_angle_t2.to_degrees(),
        s.steiner_midpoints,
        s.steiner_repairs,
        s.steiner_extra
    );
    out
}
