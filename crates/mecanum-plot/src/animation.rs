//! `mecanum animate`: the top view of the robot as an animated GIF, the
//! drawing of the browser page (`web/src/robot.js`) frame for frame: the
//! reference path (dashed) and its moving target with its heading, each
//! run's trail and chassis to scale (half-length `L1` along the body `x_r`
//! axis, half-width `L2` along `y_r`), the four wheels (rolling along `y_r`,
//! wheel 1 at `(+L1, +L2)`, then counter-clockwise, as the kinematics `J+`
//! of docs/model.md §2 numbers them) with the axes of their ground rollers,
//! the heading arrow, and per-wheel torque bars against the limit.

use std::path::Path;

use mecanum_sim::files::trace_csv::TraceTable;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::figures::WHEELS;
use crate::panel::{PlotError, register_font};

/// One run to draw: its label, colour and trace.
pub struct AnimatedRun<'a> {
    /// The legend's name.
    pub label: String,
    /// The run's colour (the controller's, `figures::controller_hex`).
    pub color: RGBColor,
    /// The trace.
    pub trace: &'a TraceTable,
}

/// What the animation shows and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationSettings {
    /// Frame size in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// Frames per second of the GIF.
    pub fps: f64,
    /// Simulated seconds per second of the GIF.
    pub speed: f64,
    /// The span of the traces drawn, s.
    pub from: f64,
    /// End of the span, s (clipped to the traces' end).
    pub to: f64,
    /// `L1`, `L2` and the wheel radius `r`, m.
    pub geometry: [f64; 3],
    /// The wheel torque limit, N m.
    pub torque_limit: f64,
}

/// The most frames an animation takes (a minute at 30 frames per second).
pub const MAX_FRAMES: usize = 1800;

/// Wheel `i`'s corner in body axes and its ground rollers' axis direction
/// (the page's `WHEELS`).
const WHEEL_LAYOUT: [([f64; 2], [f64; 2]); 4] = [
    ([1.0, 1.0], [-1.0, 1.0]),
    ([-1.0, 1.0], [1.0, 1.0]),
    ([-1.0, -1.0], [-1.0, 1.0]),
    ([1.0, -1.0], [1.0, 1.0]),
];

/// The frame times of `settings` over traces that end at `end` (at most
/// [`MAX_FRAMES`]).
pub fn frame_times(settings: &AnimationSettings, end: f64) -> Vec<f64> {
    let step = settings.speed / settings.fps;
    let n = frame_count(settings, end);
    let n = if n.is_finite() && n > 0.0 {
        n.min(MAX_FRAMES as f64) as usize
    } else {
        0
    };
    (0..n).map(|k| settings.from + k as f64 * step).collect()
}

/// The frames `settings` asks of traces that end at `end`, before the
/// [`MAX_FRAMES`] cap.
///
/// A float, so that a span over a tiny step is a huge count (or infinite)
/// to refuse, not an integer that wrapped.
pub fn frame_count(settings: &AnimationSettings, end: f64) -> f64 {
    let step = settings.speed / settings.fps;
    ((settings.to.min(end) - settings.from) / step).floor() + 1.0
}

/// The time the longest of the traces of `runs` ends at, s.
pub fn traces_end(runs: &[AnimatedRun<'_>]) -> f64 {
    runs.iter()
        .filter_map(|r| r.trace.column("t").and_then(|t| t.last().copied()))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Draws the animation of `runs` and encodes it as a GIF (looping); the
/// bytes, for the caller to write atomically.
pub fn animation_gif(
    runs: &[AnimatedRun<'_>],
    settings: &AnimationSettings,
    path: &Path,
) -> Result<Vec<u8>, PlotError> {
    let fail = |message: String| PlotError {
        path: path.to_path_buf(),
        message,
    };
    register_font();
    let (w, h) = (settings.width, settings.height);
    let times = frame_times(settings, traces_end(runs));
    let view = View::new(runs, settings);
    let mut bytes = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut bytes, w as u16, h as u16, &[])
            .map_err(|e| fail(e.to_string()))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| fail(e.to_string()))?;
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        for &t in &times {
            rgb.fill(255);
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw_frame(&root, runs, t, settings, &view).map_err(|e| fail(e.to_string()))?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            let mut frame = gif::Frame::from_rgb_speed(w as u16, h as u16, &rgb, 20);
            frame.delay = (100.0 / settings.fps).round() as u16;
            encoder
                .write_frame(&frame)
                .map_err(|e| fail(e.to_string()))?;
        }
    }
    Ok(bytes)
}

/// One frame at time `t`, as RGB bytes (`width * height * 3`).
pub fn frame_rgb(
    runs: &[AnimatedRun<'_>],
    settings: &AnimationSettings,
    t: f64,
) -> Result<Vec<u8>, String> {
    register_font();
    let (w, h) = (settings.width, settings.height);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_frame(&root, runs, t, settings, &View::new(runs, settings))
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

/// The pixel of world point `(x, y)` in the frames of `runs`.
pub fn pixel_of(
    runs: &[AnimatedRun<'_>],
    settings: &AnimationSettings,
    x: f64,
    y: f64,
) -> (i32, i32) {
    View::new(runs, settings).px(x, y)
}

/// The world box every trace and the robot fit in, and its map to pixels.
struct View {
    box_: [f64; 4],
    scale: f64,
    x0: f64,
    y0: f64,
    width: f64,
    height: f64,
}

impl View {
    fn new(runs: &[AnimatedRun<'_>], s: &AnimationSettings) -> View {
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for r in runs {
            for (cx, cy) in [("x", "y"), ("x_ref", "y_ref")] {
                let (Some(xs), Some(ys)) = (r.trace.column(cx), r.trace.column(cy)) else {
                    continue;
                };
                for (&x, &y) in xs.iter().zip(ys) {
                    if x.is_finite() && y.is_finite() {
                        b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
                    }
                }
            }
        }
        let pad = s.geometry[0].hypot(s.geometry[1]) + 0.3;
        let box_ = [b[0] - pad, b[1] + pad, b[2] - pad, b[3] + pad];
        let (x0, y0) = (10.0, 30.0);
        let width = s.width as f64 - bars_width(runs.len()) - 20.0;
        let height = s.height as f64 - 40.0;
        let scale = (width / (box_[1] - box_[0])).min(height / (box_[3] - box_[2]));
        View {
            box_,
            scale,
            x0,
            y0,
            width,
            height,
        }
    }

    fn px(&self, x: f64, y: f64) -> (i32, i32) {
        let cx = (self.box_[0] + self.box_[1]) / 2.0;
        let cy = (self.box_[2] + self.box_[3]) / 2.0;
        (
            (self.x0 + self.width / 2.0 + (x - cx) * self.scale).round() as i32,
            (self.y0 + self.height / 2.0 - (y - cy) * self.scale).round() as i32,
        )
    }
}

/// The most grid lines across the box's wider side.
const MAX_GRID_LINES: f64 = 12.0;

/// The grid's spacing for a box `extent` metres wide: 1 m, or the smallest
/// of 2, 5 and 10 times a power of ten that keeps about a dozen lines.
pub fn grid_step(extent: f64) -> f64 {
    if !(extent.is_finite() && extent > MAX_GRID_LINES) {
        return 1.0;
    }
    let rough = extent / MAX_GRID_LINES;
    let decade = 10f64.powf(rough.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|s| *s >= rough)
        .unwrap_or(10.0 * decade)
}

/// The multiples of `step` in `[low, high]` (none for a box that is not finite).
fn grid_lines(low: f64, high: f64, step: f64) -> impl Iterator<Item = f64> {
    let (first, last) = ((low / step).ceil(), (high / step).floor());
    let count = if first.is_finite() && last.is_finite() && last >= first {
        ((last - first) as u64 + 1).min(4 * MAX_GRID_LINES as u64)
    } else {
        0
    };
    (0..count).map(move |k| (first + k as f64) * step)
}

fn bars_width(runs: usize) -> f64 {
    44.0 + 64.0 * runs as f64
}

/// A point of the body frame of a robot at `(x, y, theta)`, in world coordinates.
fn body_to_world(pose: [f64; 3], bx: f64, by: f64) -> (f64, f64) {
    let (s, c) = pose[2].sin_cos();
    (pose[0] + c * bx - s * by, pose[1] + s * bx + c * by)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult<'a> =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>>;

fn draw_frame<'a>(
    root: &Area<'a>,
    runs: &[AnimatedRun<'_>],
    t: f64,
    s: &AnimationSettings,
    view: &View,
) -> DrawResult<'a> {
    root.fill(&WHITE)?;
    let font = |size: f64| ("sans-serif", size).into_font();
    // Grid, 1 m apart, or a wider round step when the box spans more than
    // a dozen metres: at most about a dozen lines, whatever the data.
    let grid = RGBColor(235, 235, 235);
    let b = view.box_;
    let step = grid_step((b[1] - b[0]).max(b[3] - b[2]));
    for x in grid_lines(b[0], b[1], step) {
        root.draw(&PathElement::new(
            vec![view.px(x, b[2]), view.px(x, b[3])],
            grid,
        ))?;
        let (px, py) = view.px(x, b[2]);
        root.draw(&Text::new(
            format!("{x} m"),
            (px + 2, py - 14),
            font(11.0).color(&RGBColor(136, 136, 136)),
        ))?;
    }
    for y in grid_lines(b[2], b[3], step) {
        root.draw(&PathElement::new(
            vec![view.px(b[0], y), view.px(b[1], y)],
            grid,
        ))?;
    }
    let Some(first) = runs.first() else {
        return Ok(());
    };
    // The reference path, dashed, and the target at t with its heading.
    let column = |r: &AnimatedRun<'_>, name: &str| r.trace.column(name).unwrap_or(&[]).to_vec();
    let (xr, yr, thr) = (
        column(first, "x_ref"),
        column(first, "y_ref"),
        column(first, "theta_ref"),
    );
    let path: Vec<(i32, i32)> = xr.iter().zip(&yr).map(|(&x, &y)| view.px(x, y)).collect();
    root.draw(&DashedPathElement::new(path, 6, 4, BLACK.stroke_width(1)))?;
    let k = first.trace.row_at(t);
    let target = view.px(xr[k], yr[k]);
    root.draw(&Circle::new(target, 6, BLACK.stroke_width(2)))?;
    let tip = (
        target.0 + (22.0 * thr[k].cos()).round() as i32,
        target.1 - (22.0 * thr[k].sin()).round() as i32,
    );
    arrow(root, target, tip, BLACK)?;
    let [l1, l2, r] = s.geometry;
    for run in runs {
        let (x, y, th) = (column(run, "x"), column(run, "y"), column(run, "theta"));
        let i = run.trace.row_at(t);
        let trail: Vec<(i32, i32)> = x[..=i]
            .iter()
            .zip(&y[..=i])
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(&a, &b)| view.px(a, b))
            .collect();
        root.draw(&PathElement::new(trail, run.color.stroke_width(2)))?;
        let pose = [x[i], y[i], th[i]];
        if !pose.iter().all(|v| v.is_finite()) {
            continue;
        }
        let polygon = |points: &[(f64, f64)]| -> Vec<(i32, i32)> {
            points
                .iter()
                .map(|&(bx, by)| {
                    let (wx, wy) = body_to_world(pose, bx, by);
                    view.px(wx, wy)
                })
                .collect()
        };
        let chassis = polygon(&[(l1, l2), (-l1, l2), (-l1, -l2), (l1, -l2)]);
        root.draw(&Polygon::new(chassis.clone(), run.color.mix(0.2).filled()))?;
        let mut outline = chassis;
        outline.push(outline[0]);
        root.draw(&PathElement::new(outline, run.color.stroke_width(2)))?;
        let hw = 0.4 * r;
        for (wheel, (corner, roller)) in WHEEL_LAYOUT.iter().enumerate() {
            let (cx, cy) = (corner[0] * l1, corner[1] * l2);
            let tyre = polygon(&[
                (cx - hw, cy - r),
                (cx + hw, cy - r),
                (cx + hw, cy + r),
                (cx - hw, cy + r),
            ]);
            root.draw(&Polygon::new(tyre, RGBColor(68, 68, 68).filled()))?;
            for off in [-0.6, 0.0, 0.6] {
                let ends = polygon(&[
                    (
                        cx - roller[0] * hw * 0.9,
                        cy + off * r - roller[1] * hw * 0.9,
                    ),
                    (
                        cx + roller[0] * hw * 0.9,
                        cy + off * r + roller[1] * hw * 0.9,
                    ),
                ]);
                root.draw(&PathElement::new(ends, WHEELS[wheel].stroke_width(1)))?;
            }
        }
        let (hx, hy) = body_to_world(pose, l1 + 0.15, 0.0);
        arrow(root, view.px(pose[0], pose[1]), view.px(hx, hy), run.color)?;
    }
    bars(root, runs, t, s)?;
    root.draw(&Text::new(format!("t = {t:.2} s"), (12, 6), font(15.0)))?;
    let mut lx = 110;
    for run in runs {
        root.draw(&Rectangle::new(
            [(lx, 9), (lx + 14, 23)],
            run.color.filled(),
        ))?;
        root.draw(&Text::new(run.label.clone(), (lx + 18, 8), font(13.0)))?;
        lx += 28 + (run.label.len() as i32) * 7;
    }
    let bottom = s.height as i32 - 18;
    root.draw(&Text::new(
        "- - reference   o target (heading)",
        (12, bottom),
        font(12.0),
    ))?;
    Ok(())
}

fn arrow<'a>(root: &Area<'a>, from: (i32, i32), to: (i32, i32), color: RGBColor) -> DrawResult<'a> {
    root.draw(&PathElement::new(vec![from, to], color.stroke_width(2)))?;
    let a = ((to.1 - from.1) as f64).atan2((to.0 - from.0) as f64);
    let head = |da: f64| {
        (
            to.0 - (8.0 * (a + da).cos()).round() as i32,
            to.1 - (8.0 * (a + da).sin()).round() as i32,
        )
    };
    root.draw(&Polygon::new(
        vec![to, head(-0.4), head(0.4)],
        color.filled(),
    ))?;
    Ok(())
}

fn bars<'a>(
    root: &Area<'a>,
    runs: &[AnimatedRun<'_>],
    t: f64,
    s: &AnimationSettings,
) -> DrawResult<'a> {
    let width = bars_width(runs.len());
    let x0 = (s.width as f64 - width - 4.0) as i32;
    let (y0, h) = (30, s.height as i32 - 60);
    let mid = y0 + h / 2;
    let half = (h / 2 - 14) as f64;
    let font = ("sans-serif", 12.0).into_font();
    root.draw(&Text::new("wheel torques", (x0 + 4, y0 - 20), font.clone()))?;
    let grey = RGBColor(153, 153, 153);
    for yy in [mid - half as i32, mid + half as i32] {
        root.draw(&DashedPathElement::new(
            vec![(x0 + 30, yy), (x0 + width as i32, yy)],
            4,
            3,
            grey,
        ))?;
    }
    let limit = s.torque_limit;
    root.draw(&Text::new(
        format!("+{limit}"),
        (x0, mid - half as i32 - 8),
        font.clone(),
    ))?;
    root.draw(&Text::new(
        format!("-{limit}"),
        (x0, mid + half as i32 - 8),
        font.clone(),
    ))?;
    root.draw(&Text::new("0", (x0 + 14, mid - 8), font))?;
    for (j, run) in runs.iter().enumerate() {
        let i = run.trace.row_at(t);
        let bx = x0 + 36 + 64 * j as i32;
        for wheel in 0..4 {
            let tau = run
                .trace
                .column(&format!("tau{}", wheel + 1))
                .map_or(0.0, |c| c[i]);
            let v = (tau / limit).clamp(-1.0, 1.0);
            let v = if v.is_nan() { 0.0 } else { v };
            let top = if v >= 0.0 {
                mid - (v * half) as i32
            } else {
                mid
            };
            let height = ((v.abs() * half) as i32).max(1);
            let left = bx + 13 * wheel as i32;
            root.draw(&Rectangle::new(
                [(left, top), (left + 10, top + height)],
                WHEELS[wheel].filled(),
            ))?;
        }
        let strip = mid + half as i32 + 8;
        root.draw(&Rectangle::new(
            [(bx, strip), (bx + 49, strip + 4)],
            run.color.filled(),
        ))?;
    }
    root.draw(&PathElement::new(
        vec![(x0 + 30, mid), (x0 + width as i32, mid)],
        BLACK,
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot driving along x at 1 m/s, heading 0, for 4 s.
    fn straight_run() -> TraceTable {
        let names: Vec<String> = mecanum_sim::files::trace_csv::DRAWN_COLUMNS
            .iter()
            .map(|s| s.to_string())
            .collect();
        let ts: Vec<f64> = (0..=40).map(|k| k as f64 * 0.1).collect();
        let columns = names
            .iter()
            .map(|n| match n.as_str() {
                "t" => ts.clone(),
                "x" | "x_ref" => ts.clone(),
                "tau1" => vec![6.0; ts.len()],
                _ => vec![0.0; ts.len()],
            })
            .collect();
        TraceTable { names, columns }
    }

    #[test]
    fn the_robot_is_drawn_where_the_trace_puts_it() {
        let trace = straight_run();
        let red = RGBColor(214, 39, 40);
        let runs = [AnimatedRun {
            label: "test-fxafc-g".into(),
            color: red,
            trace: &trace,
        }];
        let settings = AnimationSettings {
            width: 400,
            height: 300,
            fps: 10.0,
            speed: 1.0,
            from: 0.0,
            to: 4.0,
            geometry: [0.35, 0.25, 0.05],
            torque_limit: 12.0,
        };
        assert_eq!(frame_times(&settings, 4.0).len(), 41);
        // At t = 3 s the chassis is at x = 3 m, not at x = 1 m.
        let rgb = frame_rgb(&runs, &settings, 3.0).unwrap();
        let tinted = |x: f64| {
            let (px, py) = pixel_of(&runs, &settings, x, 0.1);
            let i = ((py * 400 + px) * 3) as usize;
            let (r, g, b) = (rgb[i], rgb[i + 1], rgb[i + 2]);
            r > g && r > b && g < 250
        };
        assert!(tinted(3.0), "the chassis' tint at x = 3 m");
        assert!(!tinted(1.0), "no chassis at x = 1 m");
        let gif = animation_gif(&runs, &settings, Path::new("test.gif")).unwrap();
        let mut decoder = gif::DecodeOptions::new().read_info(gif.as_slice()).unwrap();
        let mut frames = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            frames += 1;
        }
        assert_eq!(frames, 41);
    }
}
