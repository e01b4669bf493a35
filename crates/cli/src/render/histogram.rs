//! A histogram of dihedral angles, drawn with plotters' SVG backend.

use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Choices for [`histogram_svg`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistogramOptions {
    /// Picture width in pixels.
    pub width: u32,
    /// Picture height in pixels.
    pub height: u32,
    /// Width of one bin, degrees.
    pub bin_width_deg: f64,
    /// The bound to mark with a vertical line (for Strata meshes α/8, Theorem 3), degrees.
    pub bound_deg: Option<f64>,
}

impl Default for HistogramOptions {
    fn default() -> Self {
        HistogramOptions {
            width: 800,
            height: 400,
            bin_width_deg: 2.0,
            bound_deg: None,
        }
    }
}

/// The full range of a dihedral angle, degrees.
const FULL_RANGE_DEG: f64 = 180.0;

/// Counts per bin over 0–180°. Angles outside the range go to the end bins; NaN is left out.
fn bin_counts(angles_deg: &[f64], bin_width_deg: f64) -> Vec<u64> {
    let bins = (FULL_RANGE_DEG / bin_width_deg).ceil().max(1.0) as usize;
    let mut counts = vec![0u64; bins];
    for &angle in angles_deg.iter().filter(|a| !a.is_nan()) {
        let bin = (angle / bin_width_deg)
            .floor()
            .clamp(0.0, (bins - 1) as f64) as usize;
        counts[bin] += 1;
    }
    counts
}

/// An SVG histogram of `angles_deg` (0–180°) titled `title`, with the smallest angle in the
/// legend and, when [`HistogramOptions::bound_deg`] is given, a dashed red line at the bound.
pub fn histogram_svg(angles_deg: &[f64], title: &str, options: &HistogramOptions) -> String {
    let bin_width = if options.bin_width_deg > 0.0 {
        options.bin_width_deg
    } else {
        HistogramOptions::default().bin_width_deg
    };
    let counts = bin_counts(angles_deg, bin_width);
    let mut svg = String::new();
    let drawn = draw(&mut svg, angles_deg, &counts, bin_width, title, options);
    match drawn {
        Ok(()) => svg,
        // The SVG backend writes into a String, so this is not expected; say so in the picture
        // rather than fail the whole command.
        Err(error) => format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\"><text x=\"10\" \
             y=\"20\">histogram failed: {}</text></svg>\n",
            options.width,
            options.height,
            error.to_string().replace('<', "&lt;").replace('&', "&amp;")
        ),
    }
}

fn draw(
    svg: &mut String,
    angles_deg: &[f64],
    counts: &[u64],
    bin_width: f64,
    title: &str,
    options: &HistogramOptions,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::with_string(svg, (options.width, options.height)).into_drawing_area();
    root.fill(&WHITE)?;
    let tallest = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..FULL_RANGE_DEG, 0.0..tallest * 1.1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .x_labels(10)
        .x_label_formatter(&|x| format!("{x:.0}°"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .x_desc("dihedral angle")
        .y_desc("edges")
        .draw()?;

    let bar = RGBColor(70, 110, 180).filled();
    let min = angles_deg
        .iter()
        .copied()
        .filter(|a| !a.is_nan())
        .fold(f64::INFINITY, f64::min);
    let label = if min.is_finite() {
        format!(
            "{} edges per {bin_width}° bin; smallest {min:.2}°",
            angles_deg.len()
        )
    } else {
        "no edges".to_owned()
    };
    chart
        .draw_series(
            counts
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .map(|(i, &c)| {
                    let x0 = i as f64 * bin_width;
                    let x1 = (x0 + bin_width).min(FULL_RANGE_DEG);
                    Rectangle::new([(x0, 0.0), (x1, c as f64)], bar)
                }),
        )?
        .label(label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], bar));

    if let Some(bound) = options.bound_deg.filter(|b| b.is_finite()) {
        let red = RGBColor(200, 30, 30).stroke_width(2);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(bound, 0.0), (bound, tallest * 1.1)],
                6,
                4,
                red,
            )))?
            .label(format!("bound α/8 = {bound:.2}°"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], red));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 16))
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_fall_in_their_bins() {
        let counts = bin_counts(&[0.0, 1.9, 2.0, 179.9, 180.0, 200.0, -3.0, f64::NAN], 2.0);
        assert_eq!(counts.len(), 90);
        assert_eq!(counts[0], 3);
        assert_eq!(counts[1], 1);
        assert_eq!(counts[89], 3);
        assert_eq!(counts.iter().sum::<u64>(), 7);
        assert_eq!(bin_counts(&[], 7.0).len(), 26);
    }

    #[test]
    fn the_bound_line_and_legend_are_drawn() {
        let angles: Vec<f64> = (0..500).map(|i| 20.0 + (i % 150) as f64).collect();
        let options = HistogramOptions {
            bound_deg: Some(3.75),
            ..HistogramOptions::default()
        };
        let svg = histogram_svg(&angles, "torus", &options);
        assert!(svg.starts_with("<svg"), "{svg}");
        assert!(svg.contains("torus"));
        assert!(svg.contains("bound α/8 = 3.75°"));
        assert!(svg.contains("smallest 20.00°"));
        // One bar per non-empty bin.
        let bars = svg.matches("fill=\"#466EB4\"").count();
        assert!(bars >= 75, "{bars}");
        let without = histogram_svg(&angles, "torus", &HistogramOptions::default());
        assert!(!without.contains("α/8"));
        assert_eq!(histogram_svg(&angles, "torus", &options), svg);
    }
}
