//! The figures of `mecanum compare`: for one scenario, every controller's
//! tracking errors with the prescribed funnel `eta(t)` and, for a controller
//! that widened its own (FXAFC-GS), the funnel `rho(t)` it enforced; the
//! wheel torques of every controller with the limit; and every controller's
//! grip, each wheel's traction ratio with the floor's limit.

use std::path::{Path, PathBuf};

use mecanum_sim::SimulationResponse;

use crate::figures::{
    Figure, LIMIT, UNITS, WHEELS, controller_color, error_extent, funnel, funnel_bound, label,
    letter, seconds, series, stop_line, stopped_note, symmetric, torque_limits, wheel_caption,
    wheel_colours, wheel_torque, write,
};
use plotters::style::RGBColor;

use crate::panel::{Panel, PlotError, Series};

/// The transient window of the figures: the first 10 s (or the run).
fn transient(runs: &[&SimulationResponse]) -> (f64, f64) {
    let t_end = runs.iter().map(|r| r.t_end).fold(0.0, f64::max);
    (0.0, t_end.min(10.0))
}

/// True if the run's controller widened its funnel on some axis.
fn widened(r: &SimulationResponse) -> bool {
    r.metrics.axes.iter().any(|a| a.widening.max_ratio > 1.0)
}

/// The prescribed funnel, dark and on top of any widened one (which shows
/// beside it only where it widened).
fn prescribed_style(s: Series) -> Series {
    Series {
        color: PRESCRIBED,
        width: 2,
        ..s
    }
}

/// `c` mixed half with white.
fn paler(RGBColor(r, g, b): RGBColor) -> RGBColor {
    let half = |c: u8| ((u16::from(c) + 255) / 2) as u8;
    RGBColor(half(r), half(g), half(b))
}

/// The colour of the prescribed funnel.
const PRESCRIBED: RGBColor = RGBColor(70, 70, 70);

/// `+-rho` of a run that widened its funnel: dashed, thin and in a paler
/// shade of its colour, so it is not read as the run's error (solid).
fn widened_funnel(r: &SimulationResponse, axis: usize, both_sides: bool) -> Vec<Series> {
    let upper = Series::line(
        format!("rho, {}'s widened funnel", label(r.controller)),
        paler(controller_color(r.controller)),
        2,
        r.trace.iter().map(|s| (s.t, s.funnel[axis])).collect(),
    )
    .dashed();
    let mut out = vec![];
    if both_sides {
        out.push(Series {
            label: String::new(),
            points: upper.points.iter().map(|&(t, v)| (t, -v)).collect(),
            ..upper.clone()
        });
    }
    out.insert(0, upper);
    out
}

/// The errors of every run on each axis: the transient with `+-eta` (and
/// `+-rho` where widened), and `|e|` over the whole run on a log scale.
fn errors_figure(scenario: &str, runs: &[&SimulationResponse]) -> Figure {
    let window = transient(runs);
    let mut panels = vec![];
    for axis in 0..3 {
        let mut lines: Vec<Series> = runs
            .iter()
            .map(|r| series(r, &r.trace, |s| s.error[axis]))
            .collect();
        let mut abs_lines: Vec<Series> = runs
            .iter()
            .map(|r| Series {
                label: format!("|e| {}", label(r.controller)),
                ..series(r, &r.trace, |s| s.error[axis].abs())
            })
            .collect();
        // A widened funnel under the prescribed one, so that the prescribed
        // one stays visible where they agree; eta from the longest run (a
        // run that stopped early has it only up to its stop).
        for r in runs.iter().filter(|r| widened(r)) {
            lines.extend(widened_funnel(r, axis, true));
            abs_lines.extend(widened_funnel(r, axis, false));
        }
        if let Some(r) = runs.iter().max_by_key(|r| r.trace.len()) {
            lines.extend(funnel(&r.trace, axis).map(prescribed_style));
            abs_lines.push(prescribed_style(funnel_bound(&r.trace, axis)));
        }
        let extent = error_extent(runs, axis, window.0, window.1);
        panels.push(Panel {
            title: format!(
                "({}) e{} transient, {}-{} s",
                letter(2 * axis),
                axis + 1,
                seconds(window.0),
                seconds(window.1)
            ),
            x_label: "t (s)".into(),
            y_label: format!("e{} ({})", axis + 1, UNITS[axis]),
            series: lines,
            x_range: Some(window),
            y_range: Some(symmetric(extent * 1.6)),
            ..Default::default()
        });
        panels.push(Panel {
            title: format!("({}) |e{}| whole run", letter(2 * axis + 1), axis + 1),
            x_label: "t (s)".into(),
            y_label: format!("|e{}| ({}), log scale", axis + 1, UNITS[axis]),
            series: abs_lines,
            y_log: true,
            ..Default::default()
        });
    }
    Figure {
        name: crate::names::compare_figures(scenario)[0].clone(),
        title: format!(
            "{scenario}: tracking errors, the prescribed funnel eta (dark) and any widened funnel rho"
        ),
        panels,
        cols: 2,
        caption: String::new(),
        size: (760, 330),
    }
}

/// The wheel torques of every run over the transient, with `+-limit`.
fn torques_figure(scenario: &str, runs: &[&SimulationResponse], limit: f64) -> Figure {
    let window = transient(runs);
    let panels = runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let room = (-1.2 * limit, 1.2 * limit);
            let mut lines: Vec<Series> = (0..4).map(|w| wheel_torque(w, &r.trace)).collect();
            lines.extend(torque_limits(limit, window));
            lines.extend(stop_line(r, room));
            Panel {
                title: format!(
                    "({}) {}: {}-{} s{}",
                    letter(k),
                    label(r.controller),
                    seconds(window.0),
                    seconds(window.1),
                    stopped_note(r)
                ),
                x_label: "t (s)".into(),
                y_label: "tau (N m)".into(),
                series: lines,
                x_range: Some(window),
                y_range: Some(room),
                ..Default::default()
            }
        })
        .collect();
    Figure {
        name: crate::names::compare_figures(scenario)[1].clone(),
        title: format!("{scenario}: wheel torques"),
        panels,
        cols: runs.len().clamp(1, 2),
        caption: wheel_caption(limit),
        size: (700, 320),
    }
}

/// Every run's grip over the whole run: each wheel's traction ratio
/// `|F_i| / (mu N_i)` (the floor force it transmits against the most the
/// floor's friction gives), the floor's limit 1 dashed. The titles give
/// the peak and the share of steps at the limit, from every step (the
/// lines are the trace's rows, which may miss a spike between them).
fn grip_figure(scenario: &str, runs: &[&SimulationResponse]) -> Figure {
    let top = runs
        .iter()
        .map(|r| r.metrics.grip.peak_traction_ratio)
        .filter(|p| p.is_finite())
        .fold(1.0, f64::max);
    let panels = runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let span = (0.0, r.t_end);
            let mut lines: Vec<Series> = (0..4)
                .map(|w| {
                    Series::line(
                        "",
                        WHEELS[w],
                        1,
                        r.trace.iter().map(|s| (s.t, s.traction_ratio[w])).collect(),
                    )
                })
                .collect();
            lines.push(Series::line("", LIMIT, 1, vec![(span.0, 1.0), (span.1, 1.0)]).dashed());
            lines.extend(stop_line(r, (0.0, 1.1 * top)));
            let g = &r.metrics.grip;
            Panel {
                title: format!(
                    "({}) {}: peak {:.2}, {:.2} % of steps at the limit{}",
                    letter(k),
                    label(r.controller),
                    g.peak_traction_ratio,
                    100.0 * g.grip_limited_fraction,
                    stopped_note(r)
                ),
                x_label: "t (s)".into(),
                y_label: "|F| / (mu N)".into(),
                series: lines,
                x_range: Some(span),
                y_range: Some((0.0, 1.1 * top)),
                ..Default::default()
            }
        })
        .collect();
    Figure {
        name: crate::names::compare_figures(scenario)[2].clone(),
        title: format!("{scenario}: grip, each wheel's floor force against mu times its load"),
        panels,
        cols: runs.len().clamp(1, 2),
        caption: format!(
            "{}; 1 (dashed grey) is the most the floor's friction gives; a black line where a run stopped",
            wheel_colours("wheel ")
        ),
        size: (700, 320),
    }
}

/// Writes the figures of one scenario's runs into `dir` (PNG and SVG):
/// `<scenario>-errors`, `<scenario>-torques` and `<scenario>-grip`.
/// Returns the files' stems.
pub fn compare_figures(
    scenario: &str,
    runs: &[&SimulationResponse],
    dir: &Path,
    torque_limit: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    write(
        vec![
            errors_figure(scenario, runs),
            torques_figure(scenario, runs, torque_limit),
            grip_figure(scenario, runs),
        ],
        dir,
    )
}
