//! A line-chart panel and a grid renderer (PNG and SVG from one drawing routine).

use std::path::{Path, PathBuf};
use std::sync::Once;

use mecanum_sim::writers::write_atomic;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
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
    /// Draw the line dashed.
    pub dashed: bool,
}

impl Series {
    /// A solid line.
    pub fn line(
        label: impl Into<String>,
        color: RGBColor,
        width: u32,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Series {
            label: label.into(),
            color,
            width,
            points,
            markers: false,
            dashed: false,
        }
    }

    /// The same series, dashed.
    pub fn dashed(self) -> Self {
        Series {
            dashed: true,
            ..self
        }
    }
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    /// Upper right corner (the default).
    #[default]
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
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
    /// A logarithmic y axis (values <= 0 are left out; `y_range` in the data's units).
    pub y_log: bool,
    /// One unit is as long on both axes (the ranges grow to fit the panel).
    pub equal_aspect: bool,
    /// Where the legend goes.
    pub legend: Legend,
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

/// `log10(y)` for a log axis, `None` where it has no value.
fn to_axis(y: f64, log: bool) -> Option<f64> {
    if !log {
        return y.is_finite().then_some(y);
    }
    (y > 0.0 && y.is_finite()).then(|| y.log10())
}

/// The points in axis coordinates, split where a point has no value on a
/// log axis (so no line is drawn across it).
fn axis_runs(points: &[(f64, f64)], log: bool, x: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for &(px, py) in points {
        match to_axis(py, log) {
            Some(v) if px >= x.0 && px <= x.1 => runs.last_mut().expect("one").push((px, v)),
            _ => {
                if !runs.last().expect("one").is_empty() {
                    runs.push(Vec::new());
                }
            }
        }
    }
    runs.retain(|r| !r.is_empty());
    runs.into_iter().map(thin).collect()
}

/// The most points a line keeps: more are more than the pixels (a figure is
/// at most about 2000 pixels wide), and thick lines of many tiny segments
/// draw with ragged joins.
const MAX_POINTS: usize = 2500;

/// A long line thinned to about [`MAX_POINTS`]: of each run of `k` points
/// the lowest and the highest are kept, in their order, so the envelope of a
/// chattering signal stays what it is (every k-th point would alias it).
fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS {
        return points;
    }
    let k = (2 * points.len()).div_ceil(MAX_POINTS);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for chunk in points.chunks(k) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

/// Cuts a polyline into dashes: on and off pieces of equal length, measured
/// in fractions of the plot's width and height.
fn dashes(points: &[(f64, f64)], span: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    const MAX_DASHES: f64 = 4000.0;
    let norm = |a: (f64, f64), b: (f64, f64)| {
        (((b.0 - a.0) / span.0).powi(2) + ((b.1 - a.1) / span.1).powi(2)).sqrt()
    };
    // A line far outside the plot (a funnel of 100 on a panel of 1e-8) is
    // long in plot units: lengthen the dashes so there are never too many.
    let total: f64 = points.windows(2).map(|w| norm(w[0], w[1])).sum();
    if !total.is_finite() {
        return vec![points.to_vec()];
    }
    let dash = (0.012f64).max(total / MAX_DASHES);
    let mut out = Vec::new();
    let mut current = Vec::new();
    let (mut on, mut left) = (true, dash);
    for w in points.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut length = norm(a, b);
        if on && current.is_empty() {
            current.push(a);
        }
        while length > left {
            let f = left / length;
            let cut = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            if on {
                current.push(cut);
                out.push(std::mem::take(&mut current));
            } else {
                current.push(cut);
            }
            on = !on;
            length -= left;
            left = dash;
            a = cut;
        }
        left -= length;
        if on {
            current.push(b);
        } else {
            current.clear();
        }
    }
    if on && current.len() > 1 {
        out.push(current);
    }
    out
}

impl Panel {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let log = self.y_log;
        let all = self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(x, _) in all.clone() {
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
        let (x0, x1) = self
            .x_range
            .unwrap_or(if x0 < x1 { (x0, x1) } else { (0.0, 1.0) });
        let fixed = self
            .y_range
            .and_then(|(a, b)| Some((to_axis(a, log)?, to_axis(b, log)?)));
        let y = fixed.unwrap_or_else(|| {
            let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
            for &(x, y) in all {
                if let Some(y) = to_axis(y, log).filter(|_| x >= x0 && x <= x1) {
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
        (drawable((x0, x1)), drawable(y))
    }

    /// Grows the shorter range so that a unit is as long on both axes in
    /// the plot area of `area`.
    fn equalise<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
    ) -> ((f64, f64), (f64, f64)) {
        let (w, h) = area.dim_in_pixel();
        let (pw, ph) = (
            (w as f64 - 72.0 - 16.0).max(1.0),
            (h as f64 - 38.0 - 40.0).max(1.0),
        );
        let (sx, sy) = ((x1 - x0) / pw, (y1 - y0) / ph);
        if sx > sy {
            let (c, half) = (0.5 * (y0 + y1), 0.5 * sx * ph);
            ((x0, x1), (c - half, c + half))
        } else {
            let (c, half) = (0.5 * (x0 + x1), 0.5 * sy * pw);
            ((c - half, c + half), (y0, y1))
        }
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (x, y) = self.ranges();
        let ((x0, x1), (y0, y1)) = if self.equal_aspect {
            Self::equalise(area, x, y)
        } else {
            (x, y)
        };
        let log = self.y_log;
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
            .y_label_formatter(&|v| y_tick(*v, log))
            .x_label_formatter(&|v| format_tick(*v))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        for s in &self.series {
            draw_series(&mut chart, s, log, ((x0, x1), (y0, y1)))?;
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            self.draw_legend(&mut chart)?;
        }
        Ok(())
    }
}

/// The largest magnitude an axis reaches: a range beyond it (a torque limit
/// of 1e308 drawn as a line) has no finite span, and the ticks of such an
/// axis are never done.
const MAX_AXIS: f64 = 1e300;

/// `(a, b)` as a finite, increasing range within [`MAX_AXIS`]; one that is
/// not becomes `(-1, 1)`.
fn drawable((a, b): (f64, f64)) -> (f64, f64) {
    let clamp = |v: f64| {
        if v.is_nan() {
            v
        } else {
            v.clamp(-MAX_AXIS, MAX_AXIS)
        }
    };
    let (a, b) = (clamp(a), clamp(b));
    if a < b && (b - a).is_finite() {
        (a, b)
    } else {
        (-1.0, 1.0)
    }
}

/// The chart of one panel: plotters' context on two `f64` axes.
type Chart<'a, DB> =
    plotters::chart::ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

impl Panel {
    /// The legend of the labelled series, where [`Panel::legend`] puts it.
    fn draw_legend<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
    ) -> Result<(), String> {
        chart
            .configure_series_labels()
            .position(match self.legend {
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            })
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .draw()
            .map_err(|e| e.to_string())
    }
}

/// Splits a line at every vertex where it turns by more than 90 degrees on
/// the drawing (`pixel` maps a point to its pixel). Joined there, a thick
/// line's miter would reach far past the vertex: a chattering signal drawn
/// in one piece shows spikes that are not in the data (plotters draws
/// miter joins without a limit, plotters-rs/plotters#549). Turns up to 90
/// degrees keep their joins, so smooth curves stay whole.
fn split_at_sharp_turns(
    points: Vec<(f64, f64)>,
    pixel: impl Fn((f64, f64)) -> (i32, i32),
) -> Vec<Vec<(f64, f64)>> {
    let px: Vec<(f64, f64)> = points
        .iter()
        .map(|&p| {
            let (x, y) = pixel(p);
            (f64::from(x), f64::from(y))
        })
        .collect();
    let mut pieces = Vec::new();
    let mut current = Vec::new();
    let mut incoming: Option<(f64, f64)> = None;
    for (i, &p) in points.iter().enumerate() {
        current.push(p);
        let Some(&next) = px.get(i + 1) else { break };
        let outgoing = (next.0 - px[i].0, next.1 - px[i].1);
        if outgoing == (0.0, 0.0) {
            continue;
        }
        if let Some(a) = incoming {
            if a.0 * outgoing.0 + a.1 * outgoing.1 < 0.0 && current.len() > 1 {
                pieces.push(std::mem::replace(&mut current, vec![p]));
            }
        }
        incoming = Some(outgoing);
    }
    if current.len() > 1 || pieces.is_empty() {
        pieces.push(current);
    }
    pieces
}

/// Draws one series (markers, a line or a dashed line), clipped to the x
/// range so zoomed panels do not draw outside; on a log axis the line breaks
/// where a value is <= 0. A labelled series gets a legend entry.
fn draw_series<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    s: &Series,
    log: bool,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> Result<(), String> {
    let color = s.color;
    let runs = axis_runs(&s.points, log, (x0, x1));
    let drawn = if s.markers {
        let size = s.width.max(2);
        chart
            .draw_series(
                runs.into_iter()
                    .flatten()
                    .map(|p| Circle::new(p, size, color.mix(0.7).filled())),
            )
            .map_err(|e| e.to_string())?
    } else {
        let pieces: Vec<Vec<(f64, f64)>> = if s.dashed {
            runs.iter()
                .flat_map(|r| dashes(r, (x1 - x0, y1 - y0)))
                .collect()
        } else {
            runs
        };
        let style = color.stroke_width(s.width);
        // A thick line is split where it turns back, so no join draws a
        // miter spike past the data.
        let pieces: Vec<Vec<(f64, f64)>> = if s.width > 1 {
            let pixel = |p: (f64, f64)| chart.backend_coord(&p);
            pieces
                .into_iter()
                .flat_map(|piece| split_at_sharp_turns(piece, pixel))
                .collect()
        } else {
            pieces
        };
        chart
            .draw_series(
                pieces
                    .into_iter()
                    .map(move |piece| PathElement::new(piece, style)),
            )
            .map_err(|e| e.to_string())?
    };
    if !s.label.is_empty() {
        drawn.label(s.label.clone()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
        });
    }
    Ok(())
}

/// A y tick: the value, or on a log axis `10^v` (in scientific notation
/// outside 1e-3..1e4).
fn y_tick(v: f64, log: bool) -> String {
    if !log {
        return format_tick(v);
    }
    let x = 10f64.powf(v);
    if (1e-3..1e4).contains(&x) {
        format_tick(x)
    } else {
        format!("{x:.0e}")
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
    let png_path = mecanum_sim::writers::with_suffix(stem, "png");
    let svg_path = mecanum_sim::writers::with_suffix(stem, "svg");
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 22: fig6 (b)-(d) drew STSMC's |e| with spikes up to the 0.01
    /// funnel line where the data's largest value is 6.7e-4: the miter joins
    /// of a thick chattering line. A synthetic signal between 1e-8 and 1e-4
    /// on a log axis is drawn, and no pixel of it may lie past the rows of
    /// reference lines at exactly its extremes (by more than the line's width).
    #[test]
    fn no_drawn_pixel_of_a_thick_line_lies_past_its_data() {
        register_font();
        let size = (600u32, 400u32);
        let (red, blue) = (RGBColor(200, 0, 0), RGBColor(0, 0, 200));
        let chatter: Vec<(f64, f64)> = (0..2000)
            .map(|k| (k as f64 / 2000.0, if k % 2 == 0 { 1e-4 } else { 1e-8 }))
            .collect();
        let level = |v: f64| Series::line("", blue, 1, vec![(0.0, v), (1.0, v)]);
        let panel = Panel {
            title: "chatter".into(),
            x_label: "t".into(),
            y_label: "|e|".into(),
            series: vec![Series::line("", red, 3, chatter), level(1e-4), level(1e-8)],
            x_range: Some((0.0, 1.0)),
            y_range: Some((1e-10, 1e-1)),
            y_log: true,
            equal_aspect: false,
            legend: Legend::UpperRight,
        };
        let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
        draw_grid(
            BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
            "test",
            &[panel],
            1,
        )
        .unwrap();
        let rows = |c: RGBColor| -> Vec<usize> {
            rgb.chunks(3)
                .enumerate()
                .filter(|(_, p)| *p == [c.0, c.1, c.2])
                .map(|(i, _)| i / size.0 as usize)
                .collect()
        };
        let (drawn, levels) = (rows(red), rows(blue));
        let (top, bottom) = (*levels.iter().min().unwrap(), *levels.iter().max().unwrap());
        let (first, last) = (*drawn.iter().min().unwrap(), *drawn.iter().max().unwrap());
        assert!(
            first + 2 >= top,
            "the line reaches row {first}, its maximum is at row {top}"
        );
        assert!(
            last <= bottom + 2,
            "the line reaches row {last}, its minimum is at row {bottom}"
        );
    }

    #[test]
    fn a_line_far_outside_the_plot_gives_a_bounded_number_of_dashes() {
        // A funnel of 100 on a panel 1e-8 high (found with `run` of a path
        // that starts on the reference: it took all the memory).
        let pieces = dashes(&[(0.0, 0.0), (1.0, 100.0)], (1.0, 1e-8));
        assert!(pieces.len() <= 2001, "{}", pieces.len());
        let ordinary = dashes(&[(0.0, 0.0), (1.0, 1.0)], (1.0, 1.0));
        assert!(ordinary.len() > 20, "{}", ordinary.len());
    }

    #[test]
    fn thinning_keeps_the_envelope_of_a_chattering_line() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|k| (k as f64, if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let thinned = thin(points);
        assert!(thinned.len() <= MAX_POINTS + 2);
        assert!(thinned.iter().any(|p| p.1 == 1.0) && thinned.iter().any(|p| p.1 == -1.0));
        // Every stretch still spans the whole +-1 range.
        for w in thinned.chunks(2) {
            if w.len() == 2 {
                assert_eq!((w[0].1 - w[1].1).abs(), 2.0);
            }
        }
    }
}
