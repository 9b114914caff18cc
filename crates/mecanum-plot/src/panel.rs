//! A line-chart panel and a grid renderer (PNG and SVG from one drawing routine).

use std::path::{Path, PathBuf};
use std::sync::Once;

use mecanum_sim::writers::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Line colour.
    pub color: RGBColor,
    /// Line width in pixels.
    pub width: u32,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Draw the points as dots instead of joining them with a line.
    pub markers: bool,
}

/// One chart: title, axis labels, lines, optional fixed ranges.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// x axis label with unit.
    pub x_label: String,
    /// y axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Fixed x range; default: the data's.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; default: the data's inside the x range, padded.
    pub y_range: Option<(f64, f64)>,
}

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    /// The figure file.
    pub path: PathBuf,
    /// The cause.
    pub message: String,
}

static FONT: Once = Once::new();

/// Registers DejaVu Sans as "sans-serif", so text renders without system fonts.
fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

impl Panel {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let all = self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(x, _) in all.clone() {
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
        let (x0, x1) = self
            .x_range
            .unwrap_or(if x0 < x1 { (x0, x1) } else { (0.0, 1.0) });
        let y = self.y_range.unwrap_or_else(|| {
            let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
            for &(x, y) in all {
                if x >= x0 && x <= x1 && y.is_finite() {
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
            if !(y0 < y1) {
                let c = if y0.is_finite() { y0 } else { 0.0 };
                let half = c.abs().max(1e-9) * 0.1 + 1e-9;
                (c - half, c + half)
            } else {
                let pad = 0.06 * (y1 - y0);
                (y0 - pad, y1 + pad)
            }
        });
        ((x0, x1), y)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(38)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .y_label_formatter(&|v| format_tick(*v))
            .x_label_formatter(&|v| format_tick(*v))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        for s in &self.series {
            let color = s.color;
            // Clip to the x range so zoomed panels do not draw outside.
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| *x >= x0 && *x <= x1 && y.is_finite())
                .collect();
            let drawn = if s.markers {
                let size = s.width.max(2);
                chart
                    .draw_series(
                        pts.into_iter()
                            .map(|p| Circle::new(p, size, color.mix(0.7).filled())),
                    )
                    .map_err(|e| e.to_string())?
            } else {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(s.width)))
                    .map_err(|e| e.to_string())?
            };
            if !s.label.is_empty() {
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
                });
            }
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 13))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(150, 150, 150))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        // Enough decimals for two significant digits below 1 (0.0015, 0.25).
        let decimals = (2 - a.log10().floor() as i32).max(3) as usize;
        let s = format!("{v:.decimals$}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw_grid<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| e.to_string())?;
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        panel.draw(area)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Renders `panels` on a grid with `cols` columns to `<stem>.png` and `<stem>.svg`.
///
/// Both images are drawn in memory and written with
/// [`mecanum_sim::writers::write_atomic`] (a temporary name, then a rename),
/// so an interrupted command leaves each figure whole or absent.
pub fn render(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    register_font();
    let rows = panels.len().div_ceil(cols) as u32;
    let size = (panel_size.0 * cols as u32, panel_size.1 * rows + 40);
    let png_path = stem.with_extension("png");
    let svg_path = stem.with_extension("svg");
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| PlotError { path, message }
    };

    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    draw_grid(
        BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
        title,
        panels,
        cols,
    )
    .map_err(failed(&png_path))?;
    let png = encode_png(&rgb, size).map_err(failed(&png_path))?;
    write_atomic(&png_path, &png).map_err(|e| failed(&png_path)(e.source.to_string()))?;

    let mut svg = String::new();
    draw_grid(
        SVGBackend::with_string(&mut svg, size).into_drawing_area(),
        title,
        panels,
        cols,
    )
    .map_err(failed(&svg_path))?;
    write_atomic(&svg_path, svg.as_bytes()).map_err(|e| failed(&svg_path)(e.source.to_string()))?;
    Ok(())
}

/// Encodes an 8-bit RGB buffer of `size` (width, height) as PNG bytes.
fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Per-row filter choice: plots are mostly flat colour, which it
    // compresses several times better than a fixed filter.
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(bytes)
}
