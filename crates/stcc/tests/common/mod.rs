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

/// A canonical listing of a triangulation: vertices with rounded positions and colours, then
/// triangles rotated to start at their smallest index, sorted.
pub fn listing(tri: &RegionTriangulation) -> String {
    let mut out = String::new();
    for (i, v) in tri.vertices.iter().enumerate() {
        out += &format!(
            "v{i} ({:.4}, {:.4}) {:?}\n",
            v.position.x + 0.0,
            v.position.y + 0.0,
            v.colour
        );
    }
    let mut triangles: Vec<String> = tri
        .triangles
        .iter()
        .map(|t| {
            let k = (0..3).min_by_key(|&k| t.vertices[k]).unwrap_or(0);
            let v = [0, 1, 2].map(|j| t.vertices[(k + j) % 3]);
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
