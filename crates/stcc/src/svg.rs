//! Drawing region triangulations as SVG, in the paper's colours (Fig. 2–3): boundary edges red or
//! blue, edges with a green endpoint dashed green, other internal edges (illegal in T2, normal in
//! T1) grey; vertices red, blue, purple (junction) or bold green (Steiner points).
//!
//! The output is canonical — coordinates rounded to [`SvgStyle::decimals`], elements sorted by
//! their text, so the file depends on the geometry and colours only, not on vertex or triangle
//! numbering — so that it can be snapshot-tested.

use std::fmt::Write as _;

use strata_core::{Colour, DVec2, RegionTriangulation, VertexColour};

/// Layout and look of a drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct SvgStyle {
    /// Width in pixels of one panel's drawing area (the height follows the aspect ratio).
    pub panel_width: f64,
    /// Empty space around a panel's drawing, in pixels.
    pub margin: f64,
    /// Radius of a boundary vertex dot, in pixels (Steiner points are drawn 1.5× larger).
    pub vertex_radius: f64,
    /// Decimal places of every coordinate written.
    pub decimals: usize,
    /// Draw vertex indices next to the vertices.
    pub labels: bool,
}

impl Default for SvgStyle {
    fn default() -> Self {
        SvgStyle {
            panel_width: 400.0,
            margin: 20.0,
            vertex_radius: 3.0,
            decimals: 1,
            labels: false,
        }
    }
}

const BLUE: &str = "#1f5fd6";
const RED: &str = "#d62728";
const GREEN: &str = "#2ca02c";
const PURPLE: &str = "#8e44ad";
const GREY: &str = "#999999";
const WALL: &str = "#444444";

/// One triangulation as a standalone SVG document.
pub fn render(tri: &RegionTriangulation, style: &SvgStyle) -> String {
    render_panels(&[("", tri)], &Marks::default(), style)
}

/// T1 and T2 of one region side by side, titled, on a common scale.
pub fn render_pair(t1: &RegionTriangulation, t2: &RegionTriangulation, style: &SvgStyle) -> String {
    render_panels(&[("T1", t1), ("T2", t2)], &Marks::default(), style)
}

/// Things drawn on every panel besides the triangulations: a layer's walls (contour pieces both
/// slices share, drawn as thick dark grey lines under everything) and its junctions (purple
/// rings).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marks {
    /// Wall pieces, each from start to end.
    pub walls: Vec<[DVec2; 2]>,
    /// Junction positions.
    pub junctions: Vec<DVec2>,
}

/// Titled panels (for example a whole layer's T1 and T2) with walls and junctions marked.
pub fn render_layer(
    panels: &[(&str, &RegionTriangulation)],
    marks: &Marks,
    style: &SvgStyle,
) -> String {
    render_panels(panels, marks, style)
}

/// Maps plane coordinates to one panel's pixels (y up in the plane, down in SVG).
struct Frame {
    min: DVec2,
    max_y: f64,
    scale: f64,
    offset_x: f64,
    margin: f64,
}

impl Frame {
    fn map(&self, p: DVec2) -> DVec2 {
        DVec2::new(
            self.offset_x + self.margin + (p.x - self.min.x) * self.scale,
            self.margin + (self.max_y - p.y) * self.scale,
        )
    }
}

fn number(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    // "-0.0" and "0.0" are the same number; write it one way.
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}

fn render_panels(
    panels: &[(&str, &RegionTriangulation)],
    marks: &Marks,
    style: &SvgStyle,
) -> String {
    let mut min = DVec2::splat(f64::INFINITY);
    let mut max = DVec2::splat(f64::NEG_INFINITY);
    let marked = marks.walls.iter().flatten().chain(&marks.junctions);
    for p in panels
        .iter()
        .flat_map(|(_, tri)| tri.vertices.iter().map(|v| &v.position))
        .chain(marked)
    {
        min = min.min(*p);
        max = max.max(*p);
    }
    if !min.x.is_finite() {
        min = DVec2::ZERO;
        max = DVec2::ONE;
    }
    let extent = (max - min).max(DVec2::splat(f64::MIN_POSITIVE));
    let scale = style.panel_width / extent.x.max(extent.y);
    let panel = DVec2::new(extent.x, extent.y) * scale + DVec2::splat(2.0 * style.margin);
    let title_height = if panels.iter().any(|(t, _)| !t.is_empty()) {
        20.0
    } else {
        0.0
    };
    let d = style.decimals;
    let n = |x: f64| number(x, d);

    let mut out = String::new();
    let width = panel.x * panels.len() as f64;
    let height = panel.y + title_height;
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}">"#,
        n(width),
        n(height),
        n(width),
        n(height)
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (k, (title, tri)) in panels.iter().enumerate() {
        let frame = Frame {
            min,
            max_y: max.y,
            scale,
            offset_x: panel.x * k as f64,
            margin: style.margin,
        };
        let _ = writeln!(out, r#"<g transform="translate(0 {})">"#, n(title_height));
        if !title.is_empty() {
            let _ = writeln!(
                out,
                r#"<text x="{}" y="-4" font-family="sans-serif" font-size="14">{title}</text>"#,
                n(frame.offset_x + style.margin)
            );
        }
        draw_walls(&mut out, &marks.walls, &frame, style);
        draw_edges(&mut out, tri, &frame, style);
        draw_vertices(&mut out, tri, &frame, style);
        draw_junctions(&mut out, &marks.junctions, &frame, style);
        let _ = writeln!(out, "</g>");
    }
    out.push_str("</svg>\n");
    out
}

fn draw_walls(out: &mut String, walls: &[[DVec2; 2]], frame: &Frame, style: &SvgStyle) {
    let n = |x: f64| number(x, style.decimals);
    let mut lines: Vec<String> = walls
        .iter()
        .map(|[a, b]| {
            let (p, q) = (frame.map(*a), frame.map(*b));
            format!(
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{WALL}" stroke-width="5" stroke-linecap="round"/>"#,
                n(p.x),
                n(p.y),
                n(q.x),
                n(q.y)
            )
        })
        .collect();
    lines.sort_unstable();
    for line in lines {
        out.push_str(&line);
        out.push('\n');
    }
}

fn draw_junctions(out: &mut String, junctions: &[DVec2], frame: &Frame, style: &SvgStyle) {
    let n = |x: f64| number(x, style.decimals);
    let mut rings: Vec<String> = junctions
        .iter()
        .map(|j| {
            let p = frame.map(*j);
            format!(
                r#"<circle cx="{}" cy="{}" r="{}" fill="none" stroke="{PURPLE}" stroke-width="1.5"/>"#,
                n(p.x),
                n(p.y),
                n(style.vertex_radius * 2.5)
            )
        })
        .collect();
    rings.sort_unstable();
    for ring in rings {
        out.push_str(&ring);
        out.push('\n');
    }
}

fn draw_edges(out: &mut String, tri: &RegionTriangulation, frame: &Frame, style: &SvgStyle) {
    // Every undirected edge once, with its boundary colour if any; sorted for a canonical file.
    let mut edges: Vec<([u32; 2], Option<Colour>)> = Vec::with_capacity(tri.triangles.len() * 3);
    for t in &tri.triangles {
        for i in 0..3 {
            let (a, b) = (t.vertices[i], t.vertices[(i + 1) % 3]);
            edges.push(([a.min(b), a.max(b)], t.boundary[i]));
        }
    }
    // Boundary-tagged copies sort after `None`, so the last of each run carries the colour.
    edges.sort_unstable();
    edges.reverse();
    edges.dedup_by_key(|(e, _)| *e);
    edges.reverse();
    let n = |x: f64| number(x, style.decimals);
    let mut lines = Vec::with_capacity(edges.len());
    for ([a, b], boundary) in edges {
        let (va, vb) = (&tri.vertices[a as usize], &tri.vertices[b as usize]);
        let (pa, pb) = (frame.map(va.position), frame.map(vb.position));
        let attributes = match boundary {
            Some(Colour::Blue) => format!(r#"stroke="{BLUE}" stroke-width="2""#),
            Some(Colour::Red) => format!(r#"stroke="{RED}" stroke-width="2""#),
            None if va.colour == VertexColour::Green || vb.colour == VertexColour::Green => {
                format!(r#"stroke="{GREEN}" stroke-width="1" stroke-dasharray="4 3""#)
            }
            None => format!(r#"stroke="{GREY}" stroke-width="1""#),
        };
        // Write each segment from its lexicographically smaller end, so direction is canonical.
        let (p, q) = if (n(pa.x), n(pa.y)) <= (n(pb.x), n(pb.y)) {
            (pa, pb)
        } else {
            (pb, pa)
        };
        lines.push(format!(
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {attributes}/>"#,
            n(p.x),
            n(p.y),
            n(q.x),
            n(q.y)
        ));
    }
    lines.sort_unstable();
    for line in lines {
        out.push_str(&line);
        out.push('\n');
    }
}

fn draw_vertices(out: &mut String, tri: &RegionTriangulation, frame: &Frame, style: &SvgStyle) {
    let n = |x: f64| number(x, style.decimals);
    let mut dots = Vec::with_capacity(tri.vertices.len());
    for (index, v) in tri.vertices.iter().enumerate() {
        let p = frame.map(v.position);
        let (fill, radius) = match v.colour {
            VertexColour::Blue => (BLUE, style.vertex_radius),
            VertexColour::Red => (RED, style.vertex_radius),
            VertexColour::Junction => (PURPLE, style.vertex_radius),
            VertexColour::Green => (GREEN, style.vertex_radius * 1.5),
        };
        let mut dot = format!(
            r#"<circle cx="{}" cy="{}" r="{}" fill="{fill}"/>"#,
            n(p.x),
            n(p.y),
            n(radius)
        );
        if style.labels {
            let _ = write!(
                dot,
                r#"<text x="{}" y="{}" font-family="sans-serif" font-size="10">{index}</text>"#,
                n(p.x + radius + 1.0),
                n(p.y - radius - 1.0)
            );
        }
        dots.push(dot);
    }
    dots.sort_unstable();
    for dot in dots {
        out.push_str(&dot);
        out.push('\n');
    }
}
