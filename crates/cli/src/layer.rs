//! The drawing of one layer that `strata inspect` writes and `cargo xtask docs` puts in the
//! README: T1 and T2 of every region side by side, with walls and junctions marked.

use strata::LayerInspection;
use strata::core::{RegionTriangle, RegionTriangulation};
use strata::stcc::svg::{Marks, SvgStyle, render_layer};

/// The layer's T1 and T2 panels with walls and junctions marked, as SVG text.
pub fn layer_svg(inspection: &LayerInspection) -> String {
    let marks = Marks {
        walls: inspection
            .overlay
            .walls
            .iter()
            .map(|w| [w.start.position, w.end.position])
            .collect(),
        junctions: inspection
            .overlay
            .junctions
            .iter()
            .map(|j| j.position)
            .collect(),
    };
    let (t1, t2) = (merge(&inspection.t1), merge(&inspection.t2));
    render_layer(
        &[("T1 (constrained Delaunay)", &t1), ("T2 (STCC)", &t2)],
        &marks,
        &SvgStyle {
            panel_width: 500.0,
            ..SvgStyle::default()
        },
    )
}

/// The regions of a layer as one triangulation, for drawing (they are disjoint).
fn merge(regions: &[RegionTriangulation]) -> RegionTriangulation {
    let mut all = RegionTriangulation::default();
    for region in regions {
        let offset = all.vertices.len() as u32;
        all.vertices.extend_from_slice(&region.vertices);
        all.triangles
            .extend(region.triangles.iter().map(|t| RegionTriangle {
                vertices: t.vertices.map(|v| v + offset),
                boundary: t.boundary,
            }));
    }
    all
}
