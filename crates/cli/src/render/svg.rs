//! The scene as SVG text.

use std::fmt::Write;

use strata::core::NamedMesh;

use super::RenderOptions;
use super::scene::{self, grow};

pub(super) fn render(meshes: &[NamedMesh], options: &RenderOptions) -> String {
    let scene = scene::build(meshes, options);
    let (w, h) = (options.width, options.height);
    let mut out = String::with_capacity(256 + 64 * scene.facets.len());
    // Writing into a String cannot fail, here and below.
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    let names: Vec<&str> = meshes.iter().map(|m| m.name.as_str()).collect();
    let _ = writeln!(out, "<title>{}</title>", escape(&names.join(", ")));
    let [r, g, b, a] = options.background;
    if a > 0 {
        let _ = write!(
            out,
            r#"<rect width="{w}" height="{h}" fill="{}""#,
            hex([r, g, b])
        );
        if a < 255 {
            let _ = write!(out, r#" fill-opacity="{}""#, number(f64::from(a) / 255.0));
        }
        out.push_str("/>\n");
    }
    if options.edges {
        let _ = writeln!(
            out,
            r#"<g stroke-width="{}" stroke-linejoin="round">"#,
            number(options.edge_width_px)
        );
    } else {
        out.push_str("<g>\n");
    }
    for facet in &scene.facets {
        let corners = if options.edges {
            facet.corners
        } else {
            grow(facet.corners, options.seam_overlap_px)
        };
        out.push_str(r#"<polygon points=""#);
        for (i, p) in corners.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            let _ = write!(out, "{},{}", number(p.x), number(p.y));
        }
        let _ = write!(out, r#"" fill="{}""#, hex(facet.colour));
        out.push_str("/>\n");
        if options.edges && facet.outline != 0 {
            // The outline as a path of the edges on the mesh triangle's outline only (a piece
            // of a cut triangle has some edges inside it).
            let _ = write!(
                out,
                r#"<path fill="none" stroke="{}" d=""#,
                hex(edge_colour(facet.colour))
            );
            for i in 0..3 {
                if facet.outline & (1 << i) != 0 {
                    let (p, q) = (facet.corners[i], facet.corners[(i + 1) % 3]);
                    let _ = write!(
                        out,
                        "M{} {}L{} {}",
                        number(p.x),
                        number(p.y),
                        number(q.x),
                        number(q.y)
                    );
                }
            }
            out.push_str("\"/>\n");
        }
    }
    out.push_str("</g>\n</svg>\n");
    out
}

/// The outline colour of a triangle: its fill, darker.
pub(super) fn edge_colour(fill: [u8; 3]) -> [u8; 3] {
    fill.map(|c| (u16::from(c) * 11 / 20) as u8)
}

fn hex([r, g, b]: [u8; 3]) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// A coordinate rounded to 0.01, without trailing zeros (and never `-0`).
fn number(x: f64) -> String {
    let rounded = (x * 100.0).round() / 100.0;
    let text = format!("{:.2}", if rounded == 0.0 { 0.0 } else { rounded });
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_owned()
}

fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            // Control characters are not allowed in XML 1.0.
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_stable() {
        assert_eq!(number(1.0), "1");
        assert_eq!(number(1.5), "1.5");
        assert_eq!(number(1.234_567), "1.23");
        assert_eq!(number(-0.001), "0");
        assert_eq!(number(-2.005_1), "-2.01");
        assert_eq!(number(100.0), "100");
        assert_eq!(escape("a<b & \"c\"\n"), "a&lt;b &amp; &quot;c&quot; ");
    }
}
