//! The scene rasterised with tiny-skia.

use strata::core::{DVec2, NamedMesh};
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
        if is_small(&corners) {
            splat(&mut pixmap, &corners, facet.colour);
        } else {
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
        }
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

/// Facets whose bounding box is at most this many pixels on each side are painted by
/// [`splat`] rather than by tiny-skia's path filler, whose fixed cost per path (several
/// microseconds) dominates for the sub-pixel triangles of meshes of millions of triangles.
const SMALL_FACET_PX: f64 = 8.0;

/// Coverage samples per pixel side in [`splat`] (16 a pixel, as in tiny-skia's anti-aliasing).
const SAMPLES_PER_SIDE: i64 = 4;

/// Pixels on a side of [`splat`]'s coverage buffer: a small facet's box, rounded out.
const SPLAT_SIDE: usize = SMALL_FACET_PX as usize + 2;

fn is_small(corners: &[DVec2; 3]) -> bool {
    let [a, b, c] = *corners;
    let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
    hi.x - lo.x <= SMALL_FACET_PX && hi.y - lo.y <= SMALL_FACET_PX
}

/// Paints a small triangle the way an anti-aliased fill does: each pixel it touches gets the
/// colour over what is there, with the fraction of the pixel's 4 × 4 sample points the triangle
/// covers as alpha. Each row of sample points meets the triangle in one interval, so coverage
/// is counted per row, not per sample.
fn splat(pixmap: &mut Pixmap, corners: &[DVec2; 3], colour: [u8; 3]) {
    let [a, b, c] = *corners;
    let area2 = (b - a).perp_dot(c - a);
    if area2 == 0.0 || !area2.is_finite() {
        return;
    }
    let sign = area2.signum();
    // Edge functions e(x, y) = gx·x + gy·y + k, non-negative inside.
    let edge = |u: DVec2, v: DVec2| {
        let d = (v - u) * sign;
        let (gx, gy) = (-d.y, d.x);
        (gx, gy, -(gx * u.x + gy * u.y))
    };
    let edges = [edge(a, b), edge(b, c), edge(c, a)];
    let (width, height) = (i64::from(pixmap.width()), i64::from(pixmap.height()));
    let lo = a.min(b).min(c);
    let hi = a.max(b).max(c);
    let x0 = (lo.x.floor() as i64).max(0);
    let y0 = (lo.y.floor() as i64).max(0);
    let x1 = (hi.x.ceil() as i64).min(width).min(x0 + SPLAT_SIDE as i64);
    let y1 = (hi.y.ceil() as i64).min(height).min(y0 + SPLAT_SIDE as i64);
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    let n = SAMPLES_PER_SIDE;
    let mut coverage = [[0u8; SPLAT_SIDE]; SPLAT_SIDE];
    for sample_row in y0 * n..y1 * n {
        let y = (sample_row as f64 + 0.5) / n as f64;
        // The interval of x inside all three half-planes on this row.
        let (mut left, mut right) = (f64::NEG_INFINITY, f64::INFINITY);
        for &(gx, gy, k) in &edges {
            let rest = gy * y + k;
            if gx > 0.0 {
                left = left.max(-rest / gx);
            } else if gx < 0.0 {
                right = right.min(-rest / gx);
            } else if rest < 0.0 {
                right = f64::NEG_INFINITY;
            }
        }
        if left > right {
            continue;
        }
        // Sample j of the row sits at x = (j + 0.5) / n.
        let first = ((left * n as f64 - 0.5).ceil() as i64).max(x0 * n);
        let last = ((right * n as f64 - 0.5).floor() as i64).min(x1 * n - 1);
        let row = &mut coverage[(sample_row / n - y0) as usize];
        let mut j = first;
        while j <= last {
            let pixel = j / n;
            let end = last.min(pixel * n + n - 1);
            row[(pixel - x0) as usize] += (end - j + 1) as u8;
            j = end + 1;
        }
    }
    let samples = (n * n) as u32;
    let data = pixmap.data_mut();
    for y in y0..y1 {
        for x in x0..x1 {
            let covered = u32::from(coverage[(y - y0) as usize][(x - x0) as usize]);
            if covered == 0 {
                continue;
            }
            let alpha = covered * 255 / samples;
            let at = ((y * width + x) * 4) as usize;
            // Premultiplied RGBA: an opaque colour over `dst` at coverage `alpha`.
            let over = |src: u32, dst: u8| {
                ((src * alpha + u32::from(dst) * (255 - alpha) + 127) / 255) as u8
            };
            for (channel, &value) in colour.iter().enumerate() {
                data[at + channel] = over(u32::from(value), data[at + channel]);
            }
            data[at + 3] = over(255, data[at + 3]);
        }
    }
}
