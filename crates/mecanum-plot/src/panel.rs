//! A line-chart panel and a grid renderer (PNG and SVG from one drawing routine).

use std::path::{Path, PathBuf};
use std::sync::Once;

use mecanum_sim::files::writers::write_atomic;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
    /// The run stopped early at this time, s: its last point gets a cross,
    /// the legend says when, and the line is drawn over the others, so a
    /// run that goes on where it stopped does not hide it.
    pub stopped_at: Option<f64>,
}

impl Series {
    /// Points drawn as dots, not joined.
    pub fn dots(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            markers: true,
            ..Series::line(label, color, 2, points)
        }
    }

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
            stopped_at: None,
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
    /// The corner where the legend covers no data, the y range grown on
    /// that side as little as needed to make room (the default).
    #[default]
    Auto,
    /// Upper right corner.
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

/// A figure's title and, under it, a caption (empty for none) saying what
/// the reader needs to read it right.
#[derive(Clone, Copy, Debug)]
pub struct Heading<'a> {
    /// The title.
    pub title: &'a str,
    /// One line under the title, or empty.
    pub caption: &'a str,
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
pub(crate) fn register_font() {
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

/// A point of a line in axis coordinates, `None` where it has no value
/// (not finite, or <= 0 on a log axis).
fn axis_point((px, py): (f64, f64), log: bool) -> Option<(f64, f64)> {
    to_axis(py, log).filter(|_| px.is_finite()).map(|v| (px, v))
}

/// True if `p` lies in the box `x` by `y`.
fn inside(p: (f64, f64), (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> bool {
    p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1
}

/// The part of the segment `a`-`b` inside the box `x` by `y`
/// (Liang-Barsky), or `None` if none is. An end inside the box is returned
/// as it is, bit for bit.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// A line in axis coordinates, cut to the box `x` by `y`: it is drawn up
/// to the panel's edge where it leaves and from the edge where it comes
/// back (never along the edge), and broken where a point has no value on a
/// log axis (never joined across a zero or a sign change). Each piece is
/// thinned ([`thin`]).
fn axis_runs(
    points: &[(f64, f64)],
    log: bool,
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if current.len() > 1 {
            runs.push(std::mem::take(current));
        }
        current.clear();
    };
    let mut previous = None;
    for &point in points {
        let here = axis_point(point, log);
        match (previous, here) {
            (Some(a), Some(b)) => match clip_segment(a, b, x, y) {
                Some((c, d)) => {
                    if current.last() != Some(&c) {
                        flush(&mut current);
                        current.push(c);
                    }
                    current.push(d);
                    if d != b {
                        flush(&mut current);
                    }
                }
                None => flush(&mut current),
            },
            (None, Some(b)) => {
                flush(&mut current);
                if inside(b, x, y) {
                    current.push(b);
                }
            }
            (_, None) => flush(&mut current),
        }
        previous = here;
    }
    flush(&mut current);
    runs.into_iter().map(thin).collect()
}

/// The points of a series drawn as dots, in axis coordinates, that lie in
/// the box `x` by `y`.
fn axis_dots(points: &[(f64, f64)], log: bool, x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64)> {
    points
        .iter()
        .filter_map(|&p| axis_point(p, log))
        .filter(|&p| inside(p, x, y))
        .collect()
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
        let (pw, ph) = plot_size(area);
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
        let labelled = self.series.iter().any(|s| !s.label.is_empty());
        let (corner, y) = match self.legend {
            Legend::Auto if labelled => self.place_legend(area, x, y),
            Legend::Auto => (Legend::UpperRight, y),
            corner => (corner, y),
        };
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
        let bounds = ((x0, x1), (y0, y1));
        for s in &self.series {
            draw_series(&mut chart, s, log, bounds)?;
        }
        // A run that stopped is drawn again on top, with a cross where it
        // stopped, so a run that went on along the same line cannot hide it.
        for s in self.series.iter().filter(|s| s.stopped_at.is_some()) {
            let again = Series {
                label: String::new(),
                ..s.clone()
            };
            draw_series(&mut chart, &again, log, bounds)?;
            draw_stop(&mut chart, s, log, bounds)?;
        }
        if labelled {
            draw_legend(&mut chart, corner)?;
        }
        Ok(())
    }

    /// The labels of the legend, in order (a stopped run's says when).
    fn legend_labels(&self) -> Vec<String> {
        self.series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(legend_label)
            .collect()
    }

    /// The corner for the legend and the y range that keeps it off the
    /// data: of the four corners, the one that needs the y range grown
    /// least (none if one is free already), the upper right one first.
    fn place_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x: (f64, f64),
        y: (f64, f64),
    ) -> (Legend, (f64, f64)) {
        let (pw, ph) = plot_size(area);
        let font: TextStyle = ("sans-serif", LEGEND_FONT).into_font().into();
        let (mut text_w, mut text_h) = (0.0f64, 0.0f64);
        for label in self.legend_labels() {
            let (w, h) = area.estimate_text_size(&label, &font).unwrap_or((200, 14));
            text_w = text_w.max(f64::from(w));
            text_h += f64::from(h).max(LEGEND_FONT as f64) * 1.25;
        }
        // plotters' legend: 30 px for the glyph, a 10 px margin around, 5 px
        // from the plot's edge; and air: a few pixels, and a dot's radius
        // (a dot is drawn around its point).
        let dot = self
            .series
            .iter()
            .filter(|s| s.markers)
            .map(|s| f64::from(s.width.max(2)))
            .fold(0.0, f64::max);
        let air = 6.0 + dot;
        let (fw, fh) = (
            (text_w + 30.0 + 20.0 + 5.0 + air) / pw,
            (text_h + 20.0 + 5.0 + air) / ph,
        );
        if fw >= 0.95 || fh >= 0.6 {
            return (Legend::UpperRight, y);
        }
        let corners = [
            Legend::UpperRight,
            Legend::UpperLeft,
            Legend::LowerRight,
            Legend::LowerLeft,
        ];
        let mut best = (Legend::UpperRight, f64::INFINITY, y);
        for corner in corners {
            let right = matches!(corner, Legend::UpperRight | Legend::LowerRight);
            let upper = matches!(corner, Legend::UpperRight | Legend::UpperLeft);
            let span = fw * (x.1 - x.0);
            let columns = if right {
                (x.1 - span, x.1)
            } else {
                (x.0, x.0 + span)
            };
            let mut range = y;
            // Growing the range can bring a line cut at the edge into view:
            // look again, a few times.
            for _ in 0..4 {
                let Some(reach) = self.reach(columns, range, upper) else {
                    break;
                };
                let height = range.1 - range.0;
                if upper && reach > range.1 - fh * height {
                    range.1 = range.0 + (reach - range.0) / (1.0 - fh);
                } else if !upper && reach < range.0 + fh * height {
                    range.0 = range.1 - (range.1 - reach) / (1.0 - fh);
                } else {
                    break;
                }
            }
            let growth = (range.1 - range.0) - (y.1 - y.0);
            if growth < best.1 {
                best = (corner, growth, range);
            }
        }
        (best.0, best.2)
    }

    /// How high (`upper`) or low the drawn lines reach between the columns
    /// `x`, in axis units, inside the range `y` (a line past the range is
    /// drawn to its edge); `None` if nothing is drawn there.
    fn reach(&self, x: (f64, f64), y: (f64, f64), upper: bool) -> Option<f64> {
        let mut reach: Option<f64> = None;
        let mut note = |v: f64| {
            let v = v.clamp(y.0, y.1);
            reach = Some(match reach {
                None => v,
                Some(r) if upper => r.max(v),
                Some(r) => r.min(v),
            });
        };
        for s in &self.series {
            let log = self.y_log;
            let points = s.points.iter().filter_map(|&p| axis_point(p, log));
            if s.markers {
                points
                    .filter(|p| p.0 >= x.0 && p.0 <= x.1)
                    .for_each(|p| note(p.1));
                continue;
            }
            let mut previous: Option<(f64, f64)> = None;
            for b in points {
                if let Some(a) = previous {
                    let (a, b) = if a.0 <= b.0 { (a, b) } else { (b, a) };
                    let (lo, hi) = (a.0.max(x.0), b.0.min(x.1));
                    if lo <= hi {
                        let at = |t: f64| {
                            if b.0 == a.0 {
                                a.1
                            } else {
                                a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1)
                            }
                        };
                        note(at(lo));
                        note(at(hi));
                        if a.0 == b.0 {
                            note(b.1);
                        }
                    }
                } else if b.0 >= x.0 && b.0 <= x.1 {
                    note(b.1);
                }
                previous = Some(b);
            }
        }
        reach
    }
}

/// The font size of legends, px.
const LEGEND_FONT: u32 = 13;

/// The width and height in pixels of the plot area of a panel drawn in
/// `area` (without its caption, axis labels and margins).
fn plot_size<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> (f64, f64) {
    let (w, h) = area.dim_in_pixel();
    (
        (f64::from(w) - 72.0 - 16.0).max(1.0),
        (f64::from(h) - 38.0 - 40.0).max(1.0),
    )
}

/// A series' legend text: a stopped run's says when it stopped.
fn legend_label(s: &Series) -> String {
    match s.stopped_at {
        Some(t) => format!("{} (stopped at {} s)", s.label, seconds(t)),
        None => s.label.clone(),
    }
}

/// A time for a title or a legend: at most 3 decimals, trailing zeros
/// left out (`12`, `12.4`, `4.428`), so a short window is not `12-12 s`.
pub(crate) fn seconds(t: f64) -> String {
    let text = format!("{t:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The size of the cross that marks where a run stopped, px.
const STOP_CROSS: u32 = 7;

/// A cross at the last drawn point of a run that stopped.
fn draw_stop<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    s: &Series,
    log: bool,
    (x, y): ((f64, f64), (f64, f64)),
) -> Result<(), String> {
    let last = s
        .points
        .iter()
        .rev()
        .filter_map(|&p| axis_point(p, log))
        .find(|&p| inside(p, x, y));
    if let Some(p) = last {
        chart
            .draw_series(std::iter::once(Cross::new(
                p,
                STOP_CROSS,
                BLACK.stroke_width(3),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Cross::new(
                p,
                STOP_CROSS - 1,
                s.color.stroke_width(2),
            )))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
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

/// The legend of the labelled series, in `corner`.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    corner: Legend,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(match corner {
            Legend::Auto | Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        })
        .label_font(("sans-serif", LEGEND_FONT))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(150, 150, 150))
        .draw()
        .map_err(|e| e.to_string())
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
    let (x, y) = ((x0, x1), (y0, y1));
    let drawn = if s.markers {
        let size = s.width.max(2);
        chart
            .draw_series(
                axis_dots(&s.points, log, x, y)
                    .into_iter()
                    .map(|p| Circle::new(p, size, color.mix(0.7).filled())),
            )
            .map_err(|e| e.to_string())?
    } else {
        let runs = axis_runs(&s.points, log, x, y);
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
        let ([a, b, c], dot, cross) = Glyph::of(s).shape();
        let line = color.stroke_width(3);
        let shown = |on: bool, style: ShapeStyle| if on { style } else { TRANSPARENT.into() };
        let dot_style = shown(dot, color.filled());
        let cross_style = shown(cross, BLACK.stroke_width(2));
        drawn.label(legend_label(s)).legend(move |p| {
            EmptyElement::at(p)
                + PathElement::new(a.clone(), line)
                + PathElement::new(b.clone(), line)
                + PathElement::new(c.clone(), line)
                + Circle::new((11, 0), 4, dot_style)
                + Cross::new((16, 0), STOP_CROSS - 1, cross_style)
        });
    }
    Ok(())
}

/// A legend entry's sample of its series' style.
#[derive(Clone, Copy)]
enum Glyph {
    Line,
    Dashed,
    Dot,
    Stopped,
}

impl Glyph {
    fn of(s: &Series) -> Glyph {
        if s.markers {
            Glyph::Dot
        } else if s.dashed {
            Glyph::Dashed
        } else if s.stopped_at.is_some() {
            Glyph::Stopped
        } else {
            Glyph::Line
        }
    }

    /// The glyph's strokes, relative to its left end, 22 px wide: up to
    /// three pieces of line (empty where not drawn), and whether it has a
    /// dot and a cross.
    fn shape(self) -> ([Vec<(i32, i32)>; 3], bool, bool) {
        let none = Vec::new;
        match self {
            Glyph::Line => ([vec![(0, 0), (22, 0)], none(), none()], false, false),
            Glyph::Dashed => (
                [
                    vec![(0, 0), (6, 0)],
                    vec![(9, 0), (15, 0)],
                    vec![(18, 0), (22, 0)],
                ],
                false,
                false,
            ),
            Glyph::Dot => ([none(), none(), none()], true, false),
            Glyph::Stopped => ([vec![(0, 0), (16, 0)], none(), none()], false, true),
        }
    }
}

/// A y tick: the value, or on a log axis `10^v` (in scientific notation
/// outside 1e-3..1e4).
fn y_tick(v: f64, log: bool) -> String {
    if !log {
        return format_tick(v);
    }
    let x = 10f64.powf(v);
    if (1e-3..1e4).contains(&x) {
        // Three significant digits at most: a tick between decades is
        // 31.6, not 31.623.
        let digits = (2 - x.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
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

/// The height of a caption line under a figure's title, px.
const CAPTION_HEIGHT: u32 = 22;

fn draw_grid<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    heading: Heading<'_>,
    panels: &[Panel],
    cols: usize,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut root = root
        .titled(heading.title, ("sans-serif", 22))
        .map_err(|e| e.to_string())?;
    if !heading.caption.is_empty() {
        let (top, rest) = root.split_vertically(CAPTION_HEIGHT);
        let width = top.dim_in_pixel().0 as i32;
        top.draw(&Text::new(
            heading.caption.to_string(),
            (width / 2, 2),
            ("sans-serif", 15)
                .into_font()
                .color(&RGBColor(60, 60, 60))
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(|e| e.to_string())?;
        root = rest;
    }
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        panel.draw(area)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Renders `panels` on a grid with `cols` columns, under `heading`, to
/// `<stem>.png` and `<stem>.svg`.
///
/// Both images are drawn in memory and written with
/// [`mecanum_sim::files::writers::write_atomic`] (a temporary name, then a rename),
/// so an interrupted command leaves each figure whole or absent.
pub fn render(
    stem: &Path,
    heading: Heading<'_>,
    panels: &[Panel],
    cols: usize,
    panel_size: (u32, u32),
) -> Result<(), PlotError> {
    register_font();
    let rows = panels.len().div_ceil(cols) as u32;
    let caption = if heading.caption.is_empty() {
        0
    } else {
        CAPTION_HEIGHT
    };
    let size = (
        panel_size.0 * cols as u32,
        panel_size.1 * rows + 40 + caption,
    );
    let png_path = mecanum_sim::files::writers::with_suffix(stem, "png");
    let svg_path = mecanum_sim::files::writers::with_suffix(stem, "svg");
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| PlotError { path, message }
    };

    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    draw_grid(
        BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
        heading,
        panels,
        cols,
    )
    .map_err(failed(&png_path))?;
    let png = encode_png(&rgb, size).map_err(failed(&png_path))?;
    write_atomic(&png_path, &png).map_err(|e| failed(&png_path)(e.source.to_string()))?;

    let mut svg = String::new();
    draw_grid(
        SVGBackend::with_string(&mut svg, size).into_drawing_area(),
        heading,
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
            Heading {
                title: "test",
                caption: "",
            },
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

    /// A deterministic noisy signal: a slow wave, chatter and rare spikes.
    fn noisy(n: usize) -> Vec<(f64, f64)> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        (0..n)
            .map(|k| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let spike = if state % 997 == 0 { 50.0 * u } else { 0.0 };
                let t = k as f64 * 1e-3;
                (t, (0.7 * t).sin() + 0.1 * u + spike)
            })
            .collect()
    }

    #[test]
    fn thinning_keeps_every_buckets_true_minimum_and_maximum() {
        let points = noisy(250_003);
        let thinned = thin(points.clone());
        assert!(thinned.len() <= MAX_POINTS + 2, "{}", thinned.len());
        // Every drawn point is a data point, in order.
        let mut from = 0;
        for p in &thinned {
            let at = points[from..]
                .iter()
                .position(|q| q == p)
                .expect("a data point");
            from += at + 1;
        }
        // Each bucket's extremes are drawn.
        let k = (2 * points.len()).div_ceil(MAX_POINTS);
        for bucket in points.chunks(k) {
            let lo = bucket.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = bucket.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let (t0, t1) = (bucket[0].0, bucket[bucket.len() - 1].0);
            let drawn: Vec<f64> = thinned
                .iter()
                .filter(|p| p.0 >= t0 && p.0 <= t1)
                .map(|p| p.1)
                .collect();
            assert!(drawn.contains(&lo) && drawn.contains(&hi), "bucket at {t0}");
        }
    }

    #[test]
    fn a_line_past_the_panel_is_cut_at_the_edge_never_drawn_along_it() {
        // At 5 (above a -1..1 panel) until 0.5, then down to 0 at 1: the
        // part inside starts where the line crosses y = 1, at x = 0.9.
        let points = [(0.0, 5.0), (0.5, 5.0), (1.0, 0.0)];
        let runs = axis_runs(&points, false, (0.0, 1.0), (-1.0, 1.0));
        assert_eq!(runs.len(), 1, "{runs:?}");
        let run = &runs[0];
        assert!((run[0].0 - 0.9).abs() < 1e-12 && run[0].1 == 1.0, "{run:?}");
        assert_eq!(run[1], (1.0, 0.0));
        // A line that leaves and comes back is two pieces, each cut at the edge.
        let points = [(0.0, 0.0), (0.25, 3.0), (0.5, 0.0), (1.0, -3.0)];
        let runs = axis_runs(&points, false, (0.0, 1.0), (-1.0, 1.0));
        assert_eq!(runs.len(), 2, "{runs:?}");
        for p in runs.iter().flatten() {
            assert!(inside(*p, (0.0, 1.0), (-1.0, 1.0)), "{p:?}");
        }
    }

    #[test]
    fn a_log_panel_breaks_the_line_at_zeros_and_sign_changes() {
        let points = [
            (0.0, 1e-3),
            (1.0, 1e-4),
            (2.0, 0.0),
            (3.0, 1e-5),
            (4.0, -1e-5),
            (5.0, 1e-6),
            (6.0, 1e-7),
        ];
        let runs = axis_runs(&points, true, (0.0, 6.0), (-8.0, 0.0));
        // No value is made up for 0 or -1e-5: the line stops before them
        // and starts again after; a point alone between gaps is no line.
        assert_eq!(
            runs,
            vec![
                vec![(0.0, -3.0), (1.0, -4.0)],
                vec![(5.0, -6.0), (6.0, -7.0)]
            ]
        );
    }

    /// Draws `panel` alone on a 600 x 400 bitmap; returns its pixels.
    fn pixels(panel: Panel) -> Vec<u8> {
        register_font();
        let size = (600u32, 400u32);
        let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
        let heading = Heading {
            title: "test",
            caption: "",
        };
        draw_grid(
            BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
            heading,
            &[panel],
            1,
        )
        .unwrap();
        rgb
    }

    #[test]
    fn a_stopped_run_is_drawn_over_a_run_along_the_same_line() {
        let (red, blue) = (RGBColor(200, 0, 0), RGBColor(0, 0, 200));
        let line: Vec<(f64, f64)> = (0..100)
            .map(|k| (k as f64, (k as f64 * 0.1).sin()))
            .collect();
        let stopped = Series {
            stopped_at: Some(50.0),
            ..Series::line("stopped", red, 2, line[..51].to_vec())
        };
        let after = Series::line("goes on", blue, 2, line.clone());
        let rgb = pixels(Panel {
            series: vec![stopped, after],
            ..Default::default()
        });
        let count = |c: RGBColor| rgb.chunks(3).filter(|p| *p == [c.0, c.1, c.2]).count();
        assert!(
            count(red) > 200,
            "the stopped run is hidden: {} red pixels",
            count(red)
        );
        assert!(count(blue) > 200);
    }

    #[test]
    fn the_legend_goes_where_there_is_no_data_or_makes_room() {
        let area_rgb = &mut vec![255u8; 600 * 400 * 3];
        let area = BitMapBackend::with_buffer(area_rgb, (600, 400)).into_drawing_area();
        register_font();
        let step = |left: f64, right: f64| {
            let points = vec![(0.0, left), (0.5, left), (0.5001, right), (1.0, right)];
            Panel {
                series: vec![Series::line("a line", RGBColor(0, 0, 0), 1, points)],
                x_range: Some((0.0, 1.0)),
                y_range: Some((0.0, 1.0)),
                ..Default::default()
            }
        };
        // High on the left, low on the right: the upper right is free.
        let (corner, y) = step(1.0, 0.0).place_legend(&area, (0.0, 1.0), (0.0, 1.0));
        assert_eq!((corner, y), (Legend::UpperRight, (0.0, 1.0)));
        // The other way round: the upper left.
        let (corner, y) = step(0.0, 1.0).place_legend(&area, (0.0, 1.0), (0.0, 1.0));
        assert_eq!((corner, y), (Legend::UpperLeft, (0.0, 1.0)));
        // Data across the whole height on both sides: the range grows, and
        // then nothing lies under the legend.
        let wide = Panel {
            series: vec![Series::line(
                "a line",
                RGBColor(0, 0, 0),
                1,
                (0..=100)
                    .map(|k| (k as f64 / 100.0, (k % 2) as f64))
                    .collect(),
            )],
            ..step(0.0, 0.0)
        };
        let (corner, y) = wide.place_legend(&area, (0.0, 1.0), (0.0, 1.0));
        assert!(y.1 - y.0 > 1.0, "{y:?}");
        let upper = matches!(corner, Legend::UpperRight | Legend::UpperLeft);
        let (again, same) = wide.place_legend(&area, (0.0, 1.0), y);
        assert_eq!(
            (again, same),
            (corner, y),
            "room made for the legend is enough"
        );
        assert!(upper || y.0 < 0.0);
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
