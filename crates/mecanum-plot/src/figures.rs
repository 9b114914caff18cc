//! The paper's figures from the six responses.

use std::path::{Path, PathBuf};

use mecanum_sim::{ControllerId, SimulationResponse, TraceSample};
use plotters::style::RGBColor;

use crate::panel::{Panel, PlotError, Series, render};

/// Colours per controller and for the reference.
const REFERENCE: RGBColor = RGBColor(0, 0, 0);
const FUNNEL: RGBColor = RGBColor(150, 150, 150);
const WHEELS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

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

pub(crate) fn controller_color(id: ControllerId) -> RGBColor {
    CONTROLLER_COLORS[id.index() % CONTROLLER_COLORS.len()]
}

pub(crate) fn label(id: ControllerId) -> String {
    id.label()
}

const AXES: [&str; 3] = ["x", "y", "theta"];
const UNITS: [&str; 3] = ["m", "m", "rad"];

/// The responses of one scenario, in controller order.
pub struct FigureSet<'a> {
    /// Nominal scenario runs.
    pub nominal: Vec<&'a SimulationResponse>,
    /// Disturbed scenario runs.
    pub disturbed: Vec<&'a SimulationResponse>,
}

fn series(
    r: &SimulationResponse,
    samples: &[TraceSample],
    f: impl Fn(&TraceSample) -> f64,
) -> Series {
    Series {
        markers: false,
        label: label(r.controller),
        color: controller_color(r.controller),
        width: 2,
        points: samples.iter().map(|s| (s.t, f(s))).collect(),
    }
}

fn funnel(samples: &[TraceSample], axis: usize) -> [Series; 2] {
    let upper = Series {
        markers: false,
        label: "±eta (FXAFC-G)".into(),
        color: FUNNEL,
        width: 1,
        points: samples.iter().map(|s| (s.t, s.bound[axis])).collect(),
    };
    let lower = Series {
        markers: false,
        label: String::new(),
        points: upper.points.iter().map(|&(t, v)| (t, -v)).collect(),
        ..upper.clone()
    };
    [upper, lower]
}

/// Fig. 2: XY trajectories with the reference.
fn trajectory(runs: &[&SimulationResponse], title: &str) -> Panel {
    let mut series = vec![];
    if let Some(r) = runs.first() {
        series.push(Series {
            markers: false,
            label: "reference (48)".into(),
            color: REFERENCE,
            width: 1,
            points: r
                .trace
                .iter()
                .map(|s| (s.reference[0], s.reference[1]))
                .collect(),
        });
    }
    for r in runs {
        series.push(Series {
            points: r.trace.iter().map(|s| (s.pose[0], s.pose[1])).collect(),
            ..series_stub(r)
        });
    }
    Panel {
        title: title.into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series,
        ..Default::default()
    }
}

fn series_stub(r: &SimulationResponse) -> Series {
    Series {
        markers: false,
        label: label(r.controller),
        color: controller_color(r.controller),
        width: 2,
        points: vec![],
    }
}

fn error_panel(
    runs: &[&SimulationResponse],
    axis: usize,
    title: String,
    x_range: Option<(f64, f64)>,
    with_funnel: bool,
    y_range: Option<(f64, f64)>,
) -> Panel {
    let mut s: Vec<Series> = runs
        .iter()
        .map(|r| series(r, &r.trace, |t| t.error[axis]))
        .collect();
    if with_funnel {
        if let Some(r) = runs.first() {
            s.extend(funnel(&r.trace, axis));
        }
    }
    Panel {
        title,
        x_label: "t (s)".into(),
        y_label: format!("e{} ({})", axis + 1, UNITS[axis]),
        series: s,
        x_range,
        y_range,
    }
}

/// Largest |e| of any run on `axis` for t in `[t0, t1]`, for symmetric zoom ranges.
fn error_extent(runs: &[&SimulationResponse], axis: usize, t0: f64, t1: f64) -> f64 {
    runs.iter()
        .flat_map(|r| r.trace.iter())
        .filter(|s| s.t >= t0 && s.t <= t1)
        .map(|s| s.error[axis].abs())
        .fold(0.0, f64::max)
        .max(1e-12)
}

/// One figure: file stem, title and a grid of panels.
struct Figure {
    name: &'static str,
    title: String,
    panels: Vec<Panel>,
    cols: usize,
    size: (u32, u32),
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
    let mut figures = vec![
        fig2_trajectory(nominal),
        fig3_states(nominal),
        fig4_torques(nominal),
        fig5_errors(nominal, steady_state_from, t_end),
    ];
    if !disturbed.is_empty() {
        figures.push(fig6_disturbed(disturbed, steady_state_from, t_end));
        figures.push(fig_observers(disturbed, steady_state_from));
    }
    let mut written = Vec::new();
    for f in figures {
        let stem = dir.join(f.name);
        render(&stem, &f.title, &f.panels, f.cols, f.size)?;
        written.push(stem);
    }
    Ok(written)
}

/// Fig. 2: the XY path of every controller with the reference.
fn fig2_trajectory(nominal: &[&SimulationResponse]) -> Figure {
    Figure {
        name: "fig2-trajectory",
        title: "Fig. 2: trajectory tracking, nominal scenario".into(),
        panels: vec![trajectory(nominal, "XY path")],
        cols: 1,
        size: (900, 700),
    }
}

/// Fig. 3: x, y, theta against time with the reference.
fn fig3_states(nominal: &[&SimulationResponse]) -> Figure {
    let mut panels = vec![];
    for axis in 0..3 {
        let mut s = vec![];
        if let Some(r) = nominal.first() {
            s.push(Series {
                markers: false,
                label: "reference".into(),
                color: REFERENCE,
                width: 1,
                points: r.trace.iter().map(|t| (t.t, t.reference[axis])).collect(),
            });
        }
        s.extend(
            nominal
                .iter()
                .map(|r| series(r, &r.trace, |t| t.pose[axis])),
        );
        panels.push(Panel {
            title: format!("{} against time", AXES[axis]),
            x_label: "t (s)".into(),
            y_label: format!("{} ({})", AXES[axis], UNITS[axis]),
            series: s,
            ..Default::default()
        });
    }
    Figure {
        name: "fig3-states",
        title: "Fig. 3: tracking in x, y, theta (nominal)".into(),
        panels,
        cols: 1,
        size: (1100, 330),
    }
}

/// Fig. 4: wheel torques, the whole run and the detail window.
fn fig4_torques(nominal: &[&SimulationResponse]) -> Figure {
    let mut panels = vec![];
    for r in nominal {
        let wheel = |w: usize, samples: &[TraceSample]| Series {
            markers: false,
            label: format!("tau{}", w + 1),
            color: WHEELS[w],
            width: 1,
            points: samples.iter().map(|s| (s.t, s.torque[w])).collect(),
        };
        panels.push(Panel {
            title: format!("(a) {}: wheel torques", label(r.controller)),
            x_label: "t (s)".into(),
            y_label: "tau (N m)".into(),
            series: (0..4).map(|w| wheel(w, &r.trace)).collect(),
            y_range: Some((-13.0, 13.0)),
            ..Default::default()
        });
        let detail = if r.detail.is_empty() {
            &r.trace
        } else {
            &r.detail
        };
        let (a, b) = (
            detail.first().map(|s| s.t).unwrap_or(0.0),
            detail.last().map(|s| s.t).unwrap_or(1.0),
        );
        panels.push(Panel {
            title: format!(
                "(b) {}: zoom {a:.0}-{b:.0} s, every step",
                label(r.controller)
            ),
            x_label: "t (s)".into(),
            y_label: "tau (N m)".into(),
            series: (0..4).map(|w| wheel(w, detail)).collect(),
            ..Default::default()
        });
    }
    Figure {
        name: "fig4-torques",
        title: "Fig. 4: wheel torques (nominal)".into(),
        panels,
        cols: 2,
        size: (800, 320),
    }
}

/// Fig. 5: errors with the funnel: transient zoom, whole run, steady state.
fn fig5_errors(nominal: &[&SimulationResponse], steady_state_from: f64, t_end: f64) -> Figure {
    let mut panels = vec![];
    for axis in 0..3 {
        let early = error_extent(nominal, axis, 0.0, 10.0) * 1.1;
        panels.push(error_panel(
            nominal,
            axis,
            format!("(a) e{} transient, 0-10 s", axis + 1),
            Some((0.0, 10.0)),
            true,
            Some((-early, early)),
        ));
        panels.push(error_panel(
            nominal,
            axis,
            format!("(b) e{} whole run", axis + 1),
            None,
            false,
            None,
        ));
        let late = error_extent(nominal, axis, steady_state_from, t_end) * 1.2;
        panels.push(error_panel(
            nominal,
            axis,
            format!(
                "(c) e{} steady state, t >= {steady_state_from:.0} s",
                axis + 1
            ),
            Some((steady_state_from, t_end)),
            false,
            Some((-late, late)),
        ));
    }
    Figure {
        name: "fig5-errors",
        title: "Fig. 5: tracking errors with the FXAFC-G funnel (nominal)".into(),
        panels,
        cols: 3,
        size: (620, 320),
    }
}

/// Fig. 6: the disturbed scenario's path and steady-state errors.
fn fig6_disturbed(disturbed: &[&SimulationResponse], steady_state_from: f64, t_end: f64) -> Figure {
    let mut panels = vec![trajectory(disturbed, "(a) XY path under disturbance")];
    for axis in 0..3 {
        let late = error_extent(disturbed, axis, steady_state_from, t_end) * 1.2;
        panels.push(error_panel(
            disturbed,
            axis,
            format!("e{} steady state, t >= {steady_state_from:.0} s", axis + 1),
            Some((steady_state_from, t_end)),
            false,
            Some((-late, late)),
        ));
    }
    Figure {
        name: "fig6-disturbed",
        title: "Fig. 6: tracking under d = [sin 5t, sin 4t, cos 5t, cos 4t] N m".into(),
        panels,
        cols: 2,
        size: (800, 420),
    }
}

/// The observers: dhat against the true lumped disturbance, one 5 s window.
fn fig_observers(disturbed: &[&SimulationResponse], steady_state_from: f64) -> Figure {
    let (w0, w1) = (steady_state_from, steady_state_from + 5.0);
    let mut panels = vec![];
    for axis in 0..3 {
        for r in disturbed {
            let truth = Series {
                markers: false,
                label: "true lumped".into(),
                color: REFERENCE,
                width: 1,
                points: r
                    .trace
                    .iter()
                    .map(|s| (s.t, s.lumped_disturbance[axis]))
                    .collect(),
            };
            let est = Series {
                markers: false,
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
                y_range: None,
            });
        }
    }
    Figure {
        name: "fig-observers",
        title: "Observer estimates dhat against qddot - F(theta) qdot - taubar_applied (disturbed)"
            .into(),
        cols: disturbed.len().max(1),
        panels,
        size: (560, 300),
    }
}
