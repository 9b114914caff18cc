//! The paper's figures from the six responses, and the figures of one run.
//!
//! Errors are drawn as `|e|` on a log scale wherever the controllers differ
//! by orders of magnitude (the steady state), with the funnel `eta(t)` of
//! FXAFC-G; the torques with the +-limit dashed.

use std::path::{Path, PathBuf};

use mecanum_control::error::Num;
use mecanum_sim::{ControllerId, SimulationResponse, TraceSample};
use plotters::style::RGBColor;

pub(crate) use crate::panel::seconds;
use crate::panel::{Heading, Panel, PlotError, Series, render};

/// Colours per controller and for the reference.
const REFERENCE: RGBColor = RGBColor(0, 0, 0);
pub(crate) const FUNNEL: RGBColor = RGBColor(150, 150, 150);
pub(crate) const WHEELS: [RGBColor; 4] = [
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(227, 119, 194),
    RGBColor(57, 59, 121),
];

/// The names of [`WHEELS`], for captions.
const WHEEL_COLOR_NAMES: [&str; 4] = ["teal", "olive", "pink", "navy"];

/// The colour of wheel `w` (0..4, `tau1`..`tau4`) in every figure, as
/// `#rrggbb`: a palette of its own, which no controller's colour
/// ([`controller_hex`]) shares, so a colour names a controller or a wheel,
/// never both. The page and the Python package take theirs from here.
///
/// ```
/// assert_eq!(mecanum_plot::figures::wheel_hex(0), "#17becf");
/// ```
pub fn wheel_hex(w: usize) -> String {
    hex(WHEELS[w % WHEELS.len()])
}

/// A colour as `#rrggbb`.
fn hex(RGBColor(r, g, b): RGBColor) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// The caption of a wheel-torque figure: which colour is which wheel (the
/// panels carry no legend, which would cover the torques), and the limit.
pub(crate) fn wheel_caption(limit: f64) -> String {
    format!(
        "{}; the ±{} N m limit dashed grey; a black line where a run stopped",
        wheel_colours("tau"),
        Num(limit)
    )
}

/// Which colour is which wheel, each named `<prefix><n>`: `tau1 teal, tau2 olive, ...`.
pub(crate) fn wheel_colours(prefix: &str) -> String {
    let wheels: Vec<String> = WHEEL_COLOR_NAMES
        .iter()
        .enumerate()
        .map(|(w, name)| format!("{prefix}{} {name}", w + 1))
        .collect();
    wheels.join(", ")
}

/// Wheel `w`'s torque over `samples`, without a legend ([`wheel_caption`]).
pub(crate) fn wheel_torque(w: usize, samples: &[TraceSample]) -> Series {
    Series::line(
        "",
        WHEELS[w],
        1,
        samples.iter().map(|s| (s.t, s.torque[w])).collect(),
    )
}

/// `", stopped at 4.428 s"` for a title if `r` stopped early, else empty.
pub(crate) fn stopped_note(r: &SimulationResponse) -> String {
    r.stopped_at
        .map(|t| format!(", stopped at {} s", seconds(t)))
        .unwrap_or_default()
}

/// A black vertical line at the time `r` stopped, over `(lo, hi)`, if it
/// stopped early.
pub(crate) fn stop_line(r: &SimulationResponse, (lo, hi): (f64, f64)) -> Option<Series> {
    r.stopped_at
        .map(|t| Series::line("", REFERENCE, 2, vec![(t, lo), (t, hi)]))
}

/// One colour per controller, in [`ControllerId::ALL`] order (a controller
/// added later takes the next; the palette repeats after it runs out).
const CONTROLLER_COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
];

/// The colour of controller `id` in every figure (and the animation).
/// None is a wheel's colour ([`wheel_hex`]).
pub fn controller_color(id: ControllerId) -> RGBColor {
    CONTROLLER_COLORS[id.index() % CONTROLLER_COLORS.len()]
}

/// The colour of controller `id` in every figure, as `#rrggbb` (the
/// Python package's `CONTROLLER_COLORS`, so its figures match these).
///
/// ```
/// use mecanum_sim::ControllerId;
/// assert_eq!(mecanum_plot::figures::controller_hex(ControllerId::FxafcG), "#d62728");
/// ```
pub fn controller_hex(id: ControllerId) -> String {
    hex(controller_color(id))
}

pub(crate) fn label(id: ControllerId) -> String {
    id.label()
}

const AXES: [&str; 3] = ["x", "y", "theta"];
pub(crate) const UNITS: [&str; 3] = ["m", "m", "rad"];
pub(crate) const LIMIT: RGBColor = RGBColor(120, 120, 120);
/// The reference's heading ticks: apart from the reference's black.
const HEADING: RGBColor = RGBColor(148, 103, 189);
/// The colour of a path's waypoints in the path figure.
const WAYPOINT: RGBColor = RGBColor(140, 86, 75);

/// The responses of one scenario, in controller order.
pub struct FigureSet<'a> {
    /// Nominal scenario runs.
    pub nominal: Vec<&'a SimulationResponse>,
    /// Disturbed scenario runs.
    pub disturbed: Vec<&'a SimulationResponse>,
}

/// The line of one run.
pub(crate) fn series(
    r: &SimulationResponse,
    samples: &[TraceSample],
    f: impl Fn(&TraceSample) -> f64,
) -> Series {
    Series {
        stopped_at: r.stopped_at,
        ..Series::line(
            label(r.controller),
            controller_color(r.controller),
            2,
            samples.iter().map(|s| (s.t, f(s))).collect(),
        )
    }
}

/// Lines that may lie on one another (the controllers' torques agree to a
/// line's width), each drawn wider than the ones drawn after it, so every
/// one shows at least as a rim.
pub(crate) fn layered(mut lines: Vec<Series>) -> Vec<Series> {
    let n = lines.len() as u32;
    for (k, s) in lines.iter_mut().enumerate() {
        s.width = 2 + 2 * (n - 1 - k as u32).min(2);
    }
    lines
}

/// `+-eta` of the funnel, dashed grey (the lower one without a legend).
pub(crate) fn funnel(samples: &[TraceSample], axis: usize) -> [Series; 2] {
    let upper = Series::line(
        "±eta, FXAFC-G's funnel",
        FUNNEL,
        1,
        samples.iter().map(|s| (s.t, s.bound[axis])).collect(),
    )
    .dashed();
    let lower = Series {
        label: String::new(),
        points: upper.points.iter().map(|&(t, v)| (t, -v)).collect(),
        ..upper.clone()
    };
    [upper, lower]
}

/// `eta` alone, for `|e|` panels.
pub(crate) fn funnel_bound(samples: &[TraceSample], axis: usize) -> Series {
    Series::line(
        "eta, FXAFC-G's funnel",
        FUNNEL,
        1,
        samples.iter().map(|s| (s.t, s.bound[axis])).collect(),
    )
    .dashed()
}

/// `+-limit` as two dashed lines over `[t0, t1]`.
pub(crate) fn torque_limits(limit: f64, (t0, t1): (f64, f64)) -> [Series; 2] {
    let upper = Series::line("", LIMIT, 1, vec![(t0, limit), (t1, limit)]).dashed();
    let lower = Series {
        label: String::new(),
        points: vec![(t0, -limit), (t1, -limit)],
        ..upper.clone()
    };
    [upper, lower]
}

/// The XY paths, the reference dashed on top, the starts marked, and the
/// reference's heading every 10 s.
fn trajectory(runs: &[&SimulationResponse], title: &str, waypoints: &[[f64; 3]]) -> Panel {
    let mut lines = vec![];
    if let Some(r) = runs.first() {
        // Heading arrows: a short segment along theta_d every 10 s.
        let mut first = true;
        for s in r
            .trace
            .iter()
            .filter(|s| (s.t / 10.0 - (s.t / 10.0).round()).abs() < 1e-9)
        {
            let (x, y, th) = (s.reference[0], s.reference[1], s.reference[2]);
            let len = 0.45;
            lines.push(Series::line(
                if first {
                    "reference heading, every 10 s"
                } else {
                    ""
                },
                HEADING,
                3,
                vec![(x, y), (x + len * th.cos(), y + len * th.sin())],
            ));
            first = false;
        }
    }
    for r in runs {
        lines.push(Series {
            points: r.trace.iter().map(|s| (s.pose[0], s.pose[1])).collect(),
            ..series(r, &[], |_| 0.0)
        });
    }
    if let Some(r) = runs.first() {
        let path: Vec<(f64, f64)> = r
            .trace
            .iter()
            .map(|s| (s.reference[0], s.reference[1]))
            .collect();
        lines.push(Series::line("reference path", REFERENCE, 2, path).dashed());
        if let Some(s0) = r.trace.first() {
            lines.push(Series {
                markers: true,
                ..Series::line("robot start", REFERENCE, 5, vec![(s0.pose[0], s0.pose[1])])
            });
            lines.push(Series {
                markers: true,
                ..Series::line(
                    "reference start",
                    RGBColor(120, 120, 120),
                    5,
                    vec![(s0.reference[0], s0.reference[1])],
                )
            });
        }
    }
    if !waypoints.is_empty() {
        lines.push(Series {
            markers: true,
            ..Series::line(
                "the path's poses (waypoints)",
                WAYPOINT,
                4,
                waypoints.iter().map(|p| (p[0], p[1])).collect(),
            )
        });
    }
    Panel {
        title: title.into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series: lines,
        equal_aspect: true,
        ..Default::default()
    }
}

/// A linear error panel with the funnel (clipped at the panel's edge).
fn error_panel(
    runs: &[&SimulationResponse],
    axis: usize,
    title: String,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
) -> Panel {
    let mut s: Vec<Series> = runs
        .iter()
        .map(|r| series(r, &r.trace, |t| t.error[axis]))
        .collect();
    if let Some(r) = runs.first() {
        s.extend(funnel(&r.trace, axis));
    }
    Panel {
        title,
        x_label: "t (s)".into(),
        y_label: format!("e{} ({})", axis + 1, UNITS[axis]),
        series: s,
        x_range,
        y_range,
        ..Default::default()
    }
}

/// `|e|` on a log scale with `eta`.
fn abs_error_panel(
    runs: &[&SimulationResponse],
    axis: usize,
    title: String,
    x_range: Option<(f64, f64)>,
) -> Panel {
    let mut s: Vec<Series> = runs
        .iter()
        .map(|r| Series {
            label: format!("|e| {}", label(r.controller)),
            ..series(r, &r.trace, |t| t.error[axis].abs())
        })
        .collect();
    if let Some(r) = runs.first() {
        s.push(funnel_bound(&r.trace, axis));
    }
    Panel {
        title,
        x_label: "t (s)".into(),
        y_label: format!("|e{}| ({}), log scale", axis + 1, UNITS[axis]),
        series: s,
        x_range,
        y_log: true,
        ..Default::default()
    }
}

/// Largest |e| of any run on `axis` for t in `[t0, t1]`, for symmetric zoom ranges.
pub(crate) fn error_extent(runs: &[&SimulationResponse], axis: usize, t0: f64, t1: f64) -> f64 {
    runs.iter()
        .flat_map(|r| r.trace.iter())
        .filter(|s| s.t >= t0 && s.t <= t1)
        .map(|s| s.error[axis].abs())
        .fold(0.0, f64::max)
        .max(1e-12)
}

/// Panel letters: (a), (b), ...
pub(crate) fn letter(i: usize) -> char {
    (b'a' + (i % 26) as u8) as char
}

/// One figure: file stem, title and a grid of panels.
pub(crate) struct Figure {
    pub(crate) name: String,
    pub(crate) title: String,
    pub(crate) panels: Vec<Panel>,
    pub(crate) cols: usize,
    pub(crate) size: (u32, u32),
    /// One line under the title (empty for none).
    pub(crate) caption: String,
}

/// Writes every figure into `dir`; returns the files' stems.
pub fn paper_figures(
    set: &FigureSet<'_>,
    dir: &Path,
    steady_state_from: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    let nominal = &set.nominal;
    let disturbed = &set.disturbed;
    let t_end = nominal.first().map(|r| r.t_end).unwrap_or(100.0);
    let limit = torque_limit(nominal);
    let mut figures = vec![
        fig2_trajectory(nominal),
        fig3_states(nominal),
        fig4_torques(nominal, limit),
        fig5_errors(nominal, steady_state_from, t_end),
    ];
    if !disturbed.is_empty() {
        figures.push(fig6_disturbed(disturbed, steady_state_from, t_end));
        figures.push(fig_observers(disturbed, steady_state_from));
    }
    write(figures, dir)
}

/// The figures of one run (`mecanum run`): the path (with the reference's
/// `waypoints`, the poses it was interpolated through, if any), the errors
/// with the funnel and the torques with the limit.
pub fn run_figures(
    r: &SimulationResponse,
    dir: &Path,
    steady_state_from: f64,
    torque_limit: f64,
    waypoints: &[[f64; 3]],
) -> Result<Vec<PathBuf>, PlotError> {
    let runs = [r];
    let [path_name, errors_name, torques_name] =
        crate::names::run_figures(&format!("{}-{}", r.scenario, r.controller));
    let t_end = r.t_end;
    let mut errors = vec![];
    for axis in 0..3 {
        errors.push(error_panel(
            &runs,
            axis,
            format!(
                "({}) e{} transient, 0-{:.0} s (funnel clipped at the edge)",
                letter(2 * axis),
                axis + 1,
                t_end.min(10.0)
            ),
            Some((0.0, t_end.min(10.0))),
            Some(symmetric(
                error_extent(&runs, axis, 0.0, t_end.min(10.0)) * 1.15,
            )),
        ));
        errors.push(abs_error_panel(
            &runs,
            axis,
            format!("({}) |e{}| whole run", letter(2 * axis + 1), axis + 1),
            None,
        ));
    }
    let figures = vec![
        Figure {
            name: path_name,
            title: format!("{} on {}: path", label(r.controller), r.scenario),
            panels: vec![trajectory(&runs, "XY path", waypoints)],
            cols: 1,
            caption: String::new(),
            size: (900, 700),
        },
        Figure {
            name: errors_name,
            title: format!("{} on {}: tracking errors", label(r.controller), r.scenario),
            panels: errors,
            cols: 2,
            caption: String::new(),
            size: (700, 320),
        },
        Figure {
            name: torques_name,
            title: format!("{} on {}: wheel torques", label(r.controller), r.scenario),
            panels: torque_panels(r, torque_limit, 0, steady_state_from),
            cols: 3,
            caption: wheel_caption(torque_limit),
            size: (560, 320),
        },
    ];
    write(figures, dir)
}

pub(crate) fn write(figures: Vec<Figure>, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    for mut f in figures {
        legend_once(&mut f.panels);
        let stem = dir.join(&f.name);
        let heading = Heading {
            title: &f.title,
            caption: &f.caption,
        };
        render(&stem, heading, &f.panels, f.cols, f.size)?;
        written.push(stem);
    }
    Ok(written)
}

/// Leaves a legend out of every panel whose labels an earlier panel of the
/// figure has already explained (the colours are the same in all panels),
/// so fewer legends crowd the data.
pub(crate) fn legend_once(panels: &mut [Panel]) {
    let mut shown: Vec<Vec<String>> = Vec::new();
    for panel in panels {
        let labels: Vec<String> = panel
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| s.label.clone())
            .collect();
        if labels.is_empty() {
            continue;
        }
        if shown.contains(&labels) {
            for s in &mut panel.series {
                s.label.clear();
            }
        } else {
            shown.push(labels);
        }
    }
}

/// The torque limit the runs were saturated at (the largest applied torque
/// of a saturated run is the limit; 12 N m, the paper's, otherwise).
fn torque_limit(runs: &[&SimulationResponse]) -> f64 {
    runs.iter()
        .filter(|r| r.metrics.torque.sat_fraction > 0.0)
        .map(|r| r.metrics.torque.max_abs_tau)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
        .unwrap_or(12.0)
}

/// The y range of a zoom window: its data's, with a tenth of the span
/// either side, so the detail shows (torques between 2.5 and 4.5 N m on a
/// +-6 axis looked flat and alike); the legend makes its own room
/// ([`crate::panel::Legend::Auto`]).
fn zoom_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-9 * hi.abs().max(1.0));
    (lo - 0.1 * span, hi + 0.1 * span)
}

pub(crate) fn symmetric(half: f64) -> (f64, f64) {
    (-half, half)
}

/// Fig. 2: the XY path of every controller with the reference.
fn fig2_trajectory(nominal: &[&SimulationResponse]) -> Figure {
    Figure {
        name: crate::names::PAPER_NOMINAL[0].into(),
        title: "Fig. 2: trajectory tracking, nominal scenario (equal axis scales)".into(),
        panels: vec![trajectory(nominal, "XY path", &[])],
        cols: 1,
        caption: String::new(),
        size: (900, 760),
    }
}

/// Fig. 3: x, y, theta against time with the reference, the whole run and
/// the transient.
fn fig3_states(nominal: &[&SimulationResponse]) -> Figure {
    let mut panels = vec![];
    for axis in 0..3 {
        for (k, window) in [None, Some((0.0, 10.0))].into_iter().enumerate() {
            let mut s: Vec<Series> = nominal
                .iter()
                .map(|r| series(r, &r.trace, |t| t.pose[axis]))
                .collect();
            // The reference last, dashed, so the controllers do not hide it.
            if let Some(r) = nominal.first() {
                s.push(
                    Series::line(
                        "reference",
                        REFERENCE,
                        2,
                        r.trace.iter().map(|t| (t.t, t.reference[axis])).collect(),
                    )
                    .dashed(),
                );
            }
            panels.push(Panel {
                title: format!(
                    "({}) {} against time{}",
                    letter(2 * axis + k),
                    AXES[axis],
                    if window.is_some() {
                        ", transient 0-10 s"
                    } else {
                        ""
                    }
                ),
                x_label: "t (s)".into(),
                y_label: format!("{} ({})", AXES[axis], UNITS[axis]),
                series: s,
                x_range: window,
                ..Default::default()
            });
        }
    }
    Figure {
        name: crate::names::PAPER_NOMINAL[1].into(),
        title: "Fig. 3: tracking in x, y, theta (nominal)".into(),
        panels,
        cols: 2,
        caption: String::new(),
        size: (700, 330),
    }
}

/// Wheel torques of one run: the whole run and the start-up burst (with the
/// limit dashed), and the detail window recorded at every step.
fn torque_panels(
    r: &SimulationResponse,
    limit: f64,
    first: usize,
    steady_state_from: f64,
) -> Vec<Panel> {
    let room = (-1.2 * limit, 1.2 * limit);
    let t_end = r.t_end;
    let with_limits = |samples: &[TraceSample], window: (f64, f64)| {
        let mut s: Vec<Series> = (0..4).map(|w| wheel_torque(w, samples)).collect();
        s.extend(torque_limits(limit, window));
        s.extend(stop_line(r, room));
        s
    };
    let start = (0.0, t_end.min(8.0));
    let detail = if r.detail.is_empty() {
        &r.trace
    } else {
        &r.detail
    };
    let (a, b) = (
        detail.first().map(|s| s.t).unwrap_or(steady_state_from),
        detail.last().map(|s| s.t).unwrap_or(t_end),
    );
    let zoom = zoom_range(
        detail
            .iter()
            .filter(|s| s.t >= a && s.t <= b)
            .flat_map(|s| s.torque.iter().copied()),
    );
    let who = label(r.controller);
    vec![
        Panel {
            title: format!("({}) {who}: whole run{}", letter(first), stopped_note(r)),
            x_label: "t (s)".into(),
            y_label: "tau (N m)".into(),
            series: with_limits(&r.trace, (0.0, t_end)),
            y_range: Some(room),
            ..Default::default()
        },
        Panel {
            title: format!(
                "({}) {who}: start-up, 0-{:.0} s",
                letter(first + 1),
                start.1
            ),
            x_label: "t (s)".into(),
            y_label: "tau (N m)".into(),
            series: with_limits(
                if r.detail.is_empty() || a > 0.0 {
                    &r.trace
                } else {
                    detail
                },
                start,
            ),
            x_range: Some(start),
            y_range: Some(room),
            ..Default::default()
        },
        Panel {
            title: format!(
                "({}) {who}: {}-{} s, every step",
                letter(first + 2),
                seconds(a),
                seconds(b)
            ),
            x_label: "t (s)".into(),
            y_label: "tau (N m)".into(),
            series: (0..4).map(|w| wheel_torque(w, detail)).collect(),
            x_range: Some((a, b)),
            y_range: Some(zoom),
            ..Default::default()
        },
    ]
}

/// Fig. 4: wheel torques, the whole run, the start-up and the detail window.
fn fig4_torques(nominal: &[&SimulationResponse], limit: f64) -> Figure {
    let panels = nominal
        .iter()
        .enumerate()
        .flat_map(|(k, r)| torque_panels(r, limit, 3 * k, 60.0))
        .collect();
    Figure {
        name: crate::names::PAPER_NOMINAL[2].into(),
        title: "Fig. 4: wheel torques (nominal)".into(),
        panels,
        cols: 3,
        caption: wheel_caption(limit),
        size: (560, 320),
    }
}

/// Fig. 5: errors with the funnel: the transient (linear, funnel clipped),
/// and |e| on a log scale over the whole run and in the steady state.
fn fig5_errors(nominal: &[&SimulationResponse], steady_state_from: f64, t_end: f64) -> Figure {
    let mut panels = vec![];
    for axis in 0..3 {
        let early = error_extent(nominal, axis, 0.0, 10.0) * 1.15;
        panels.push(error_panel(
            nominal,
            axis,
            format!(
                "({}) e{} transient, 0-10 s (funnel clipped at the edge)",
                letter(3 * axis),
                axis + 1
            ),
            Some((0.0, 10.0)),
            Some(symmetric(early)),
        ));
        panels.push(abs_error_panel(
            nominal,
            axis,
            format!("({}) |e{}| whole run", letter(3 * axis + 1), axis + 1),
            None,
        ));
        panels.push(abs_error_panel(
            nominal,
            axis,
            format!(
                "({}) |e{}| steady state, t >= {steady_state_from:.0} s",
                letter(3 * axis + 2),
                axis + 1
            ),
            Some((steady_state_from, t_end)),
        ));
    }
    Figure {
        name: crate::names::PAPER_NOMINAL[3].into(),
        title: "Fig. 5: tracking errors with the FXAFC-G funnel eta (nominal)".into(),
        panels,
        cols: 3,
        caption: String::new(),
        size: (620, 330),
    }
}

/// Fig. 6: the disturbed scenario: path, |e| (log) with the funnel, and the
/// torques that reject the disturbance.
fn fig6_disturbed(disturbed: &[&SimulationResponse], steady_state_from: f64, t_end: f64) -> Figure {
    // The path's legend would cover it in this wide panel: it is Fig. 2's.
    let mut path = trajectory(
        disturbed,
        "(a) XY path under disturbance (lines as in Fig. 2)",
        &[],
    );
    for s in &mut path.series {
        s.label.clear();
    }
    let mut panels = vec![path];
    for axis in 0..3 {
        panels.push(abs_error_panel(
            disturbed,
            axis,
            format!(
                "({}) |e{}|, t >= {steady_state_from:.0} s",
                letter(axis + 1),
                axis + 1
            ),
            Some((steady_state_from, t_end)),
        ));
    }
    let window = (steady_state_from, (steady_state_from + 5.0).min(t_end));
    for (w, panel) in [0usize, 1].into_iter().enumerate() {
        let s = layered(
            disturbed
                .iter()
                .map(|r| series(r, &r.trace, move |t| t.torque[w]))
                .collect(),
        );
        let zoom = zoom_range(
            disturbed
                .iter()
                .flat_map(|r| r.trace.iter())
                .filter(|t| t.t >= window.0 && t.t <= window.1)
                .map(|t| t.torque[w]),
        );
        panels.push(Panel {
            title: format!(
                "({}) wheel {} torque, {}-{} s",
                letter(4 + panel),
                w + 1,
                seconds(window.0),
                seconds(window.1)
            ),
            x_label: "t (s)".into(),
            y_label: format!("tau{} (N m)", w + 1),
            series: s,
            x_range: Some(window),
            y_range: Some(zoom),
            ..Default::default()
        });
    }
    Figure {
        name: crate::names::PAPER_DISTURBED[0].into(),
        title: "Fig. 6: tracking under d = [sin 5t, sin 4t, cos 5t, cos 4t] N m".into(),
        panels,
        cols: 2,
        caption: String::new(),
        size: (760, 400),
    }
}

/// The observers: dhat against the true lumped disturbance, one 5 s window.
fn fig_observers(disturbed: &[&SimulationResponse], steady_state_from: f64) -> Figure {
    let (w0, w1) = (steady_state_from, steady_state_from + 5.0);
    let mut panels = vec![];
    for axis in 0..3 {
        for r in disturbed {
            let truth = Series::line(
                "true lumped",
                REFERENCE,
                1,
                r.trace
                    .iter()
                    .map(|s| (s.t, s.lumped_disturbance[axis]))
                    .collect(),
            );
            let est = Series {
                label: format!("dhat ({})", label(r.controller)),
                ..series(r, &r.trace, |s| s.disturbance_estimate[axis])
            };
            panels.push(Panel {
                title: format!("{}: axis {}", label(r.controller), AXES[axis]),
                x_label: "t (s)".into(),
                y_label: format!(
                    "disturbance ({})",
                    if axis < 2 { "m/s^2" } else { "rad/s^2" }
                ),
                series: vec![truth, est],
                x_range: Some((w0, w1)),
                ..Default::default()
            });
        }
    }
    Figure {
        name: crate::names::PAPER_DISTURBED[1].into(),
        title: "Observer estimates dhat against qddot - F(theta) qdot - taubar_applied (disturbed)"
            .into(),
        caption: "FXAFC-G's and FXAFC's observer estimates what their fuzzy system leaves \
                  unexplained (qddot - thetahat·xi - taubar), so it sits off the black line \
                  by the fuzzy part; STSMC's estimates the black line itself"
            .into(),
        cols: disturbed.len().max(1),
        panels,
        size: (560, 300),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A colour names a controller or a wheel, never both (issue 35, item 6).
    #[test]
    fn no_wheel_shares_a_colour_with_a_controller() {
        for wheel in WHEELS {
            for controller in CONTROLLER_COLORS {
                assert_ne!(wheel, controller);
            }
        }
        let distinct: std::collections::BTreeSet<String> = (0..4).map(wheel_hex).collect();
        assert_eq!(distinct.len(), 4);
    }
}
