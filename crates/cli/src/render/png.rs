//! The scene rasterised with tiny-skia.

use strata::core::NamedMesh;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use super::scene::{self, grow};
use super::svg::edge_colour;
use super::{MAX_SIDE, RenderError, RenderOptions};

pub(super) fn render(
    meshes: &[NamedMesh],
    options: &RenderOptions,
) -> Result<Vec<u8>, RenderError> {
    let pixmap = rasterise(meshes, options)?;
    pixmap
        .encode_png()
        .map_err(|e| RenderError::Encode(e.to_string()))
}

/// The picture as pixels.
pub(super) fn rasterise(
    meshes: &[NamedMesh],
    options: &RenderOptions,
) -> Result<Pixmap, RenderError> {
    let (width, height) = (options.width, options.height);
    let size_error = RenderError::Size { width, height };
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(size_error);
    }
    let mut pixmap = Pixmap::new(width, height).ok_or(size_error)?;
    let [r, g, b, a] = options.background;
    pixmap.fill(Color::from_rgba8(r, g, b, a));

    let scene = scene::build(meshes, options);
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    let mut edge_paint = paint.clone();
    let stroke = Stroke {
        width: options.edge_width_px as f32,
        line_join: tiny_skia::LineJoin::Round,
        ..Stroke::default()
    };
    // One builder, reused: its buffers are allocated once.
    let mut builder = PathBuilder::with_capacity(6, 6);
    for facet in &scene.facets {
        let corners = if options.edges {
            facet.corners
        } else {
            grow(facet.corners, options.seam_overlap_px)
        };
        let [p, q, s] = corners;
        builder.move_to(p.x as f32, p.y as f32);
        builder.line_to(q.x as f32, q.y as f32);
        builder.line_to(s.x as f32, s.y as f32);
        builder.close();
        let [r, g, b] = facet.colour;
        paint.set_color_rgba8(r, g, b, 255);
        builder = paint_path(builder, |path| {
            pixmap.fill_path(path, &paint, FillRule::Winding, Transform::identity(), None);
        });
        if options.edges && facet.outline != 0 {
            for i in 0..3 {
                if facet.outline & (1 << i) != 0 {
                    let (p, q) = (facet.corners[i], facet.corners[(i + 1) % 3]);
                    builder.move_to(p.x as f32, p.y as f32);
                    builder.line_to(q.x as f32, q.y as f32);
                }
            }
            let [r, g, b] = edge_colour(facet.colour);
            edge_paint.set_color_rgba8(r, g, b, 255);
            builder = paint_path(builder, |path| {
                pixmap.stroke_path(path, &edge_paint, &stroke, Transform::identity(), None);
            });
        }
    }
    Ok(pixmap)
}

/// Finishes the path in `builder`, paints it, and hands back the emptied builder (keeping its
/// buffers). A path with no area or length on screen is not painted.
fn paint_path(builder: PathBuilder, paint: impl FnOnce(&tiny_skia::Path)) -> PathBuilder {
    match builder.finish() {
        Some(path) => {
            paint(&path);
            path.clear()
        }
        None => PathBuilder::with_capacity(6, 6),
    }
}
