//! The paper's figures from the six responses.

use std::path::{Path, PathBuf};

use mecanum_sim::{SimulationResponse, TraceSample};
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

pub(crate) fn controller_color(name: &str) -> RGBColor {
    match name {
        "fxafc-g" => RGBColor(214, 39, 40),
        "fxafc" => RGBColor(31, 119, 180),
        _ => RGBColor(44, 160, 44),
    }
}

pub(crate) fn label(name: &str) -> String {
    name.to_uppercase()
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
        label: label(&r.controller),
        color: controller_color(&r.controller),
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
        label: label(&r.controller),
        color: controller_color(&r.controller),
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

/// Writes every figure into `dir`; returns the files' stems.
pub fn paper_figures(
    set: &FigureSet<'_>,
    dir: &Path,
    steady_state_from: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let nominal = &set.nominal;
    let t_end = nominal.first().map(|r| r.t_end).unwrap_or(100.0);
    let mut emit = |name: &str,
                    title: &str,
                    panels: Vec<Panel>,
                    cols: usize,
                    size: (u32, u32)|
     -> Result<(), PlotError> {
        let stem = dir.join(name);
        render(&stem, title, &panels, cols, size)?;
        written.push(stem);
        Ok(())
    };

    // Fig. 2
    emit(
        "fig2-trajectory",
        "Fig. 2: trajectory tracking, nominal scenario",
        vec![trajectory(nominal, "XY path")],
        1,
        (900, 700),
    )?;

    // Fig. 3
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
    emit(
        "fig3-states",
        "Fig. 3: tracking in x, y, theta (nominal)",
        panels,
        1,
        (1100, 330),
    )?;

    // Fig. 4: torques, full run and the detail window.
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
            title: format!("(a) {}: wheel torques", label(&r.controller)),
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
                label(&r.controller)
            ),
            x_label: "t (s)".into(),
            y_label: "tau (N m)".into(),
            series: (0..4).map(|w| wheel(w, detail)).collect(),
            ..Default::default()
        });
    }
    emit(
        "fig4-torques",
        "Fig. 4: wheel torques (nominal)",
        panels,
        2,
        (800, 320),
    )?;

    // Fig. 5: errors with the funnel: transient zoom, whole run, steady state.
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
    emit(
        "fig5-errors",
        "Fig. 5: tracking errors with the FXAFC-G funnel (nominal)",
        panels,
        3,
        (620, 320),
    )?;

    // Fig. 6: disturbed scenario.
    let disturbed = &set.disturbed;
    if !disturbed.is_empty() {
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
        emit(
            "fig6-disturbed",
            "Fig. 6: tracking under d = [sin 5t, sin 4t, cos 5t, cos 4t] N m",
            panels,
            2,
            (800, 420),
        )?;

        // Observers: dhat against the true lumped disturbance, one window.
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
                    label: format!("dhat ({})", label(&r.controller)),
                    ..series(r, &r.trace, |s| s.disturbance_estimate[axis])
                };
                panels.push(Panel {
                    title: format!("{}: axis {}", label(&r.controller), AXES[axis]),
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
        let cols = disturbed.len().max(1);
        emit(
            "fig-observers",
            "Observer estimates dhat against qddot - F(theta) qdot - taubar_applied (disturbed)",
            panels,
            cols,
            (560, 300),
        )?;
    }
    Ok(written)
}
