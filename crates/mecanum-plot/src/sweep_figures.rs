//! Figures of a Monte Carlo sweep: the ECDF of the steady-state error per
//! controller, and the error against each swept parameter.

use std::path::{Path, PathBuf};

use mecanum_sim::studies::sweep::SweepRow;
use plotters::style::RGBColor;

use crate::figures::{controller_color, label, legend_once};
use crate::panel::{Heading, Panel, PlotError, Series, render};
use mecanum_sim::ControllerId;
use mecanum_sim::simulation::metric_columns::MetricId;

fn log_ss_rmse(r: &SweepRow) -> Option<f64> {
    let v = r.metrics.as_ref()?.get(MetricId::SsRmse)?;
    (r.succeeded() && v > 0.0).then(|| v.log10())
}

/// Writes `sweep-ecdf` and `sweep-parameters` (PNG and SVG) into `dir`; returns the stems.
pub fn sweep_figures(
    dir: &Path,
    title: &str,
    rows: &[SweepRow],
    controllers: &[ControllerId],
    keys: &[String],
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let stem = dir.join(crate::names::SWEEP_ECDF);
    render(
        &stem,
        Heading { title, caption: "" },
        &[ecdf_panel(rows, controllers)],
        1,
        (900, 520),
    )?;
    written.push(stem);
    if !keys.is_empty() {
        let mut panels: Vec<Panel> = keys
            .iter()
            .map(|k| parameter_panel(rows, controllers, k))
            .collect();
        legend_once(&mut panels);
        let cols = panels.len().min(2);
        let stem = dir.join(crate::names::SWEEP_PARAMETERS);
        render(
            &stem,
            Heading { title, caption: "" },
            &panels,
            cols,
            (620, 380),
        )?;
        written.push(stem);
    }
    Ok(written)
}

/// `log10 ss_rmse (m, rad)`: the figure's axis label, its unit from its column.
fn log_ss_rmse_label() -> String {
    format!("log10 {}", MetricId::SsRmse.column().header_with_unit())
}

/// The ECDF of the steady-state RMSE per controller (successful runs).
fn ecdf_panel(rows: &[SweepRow], controllers: &[ControllerId]) -> Panel {
    let ecdf_series: Vec<Series> = controllers
        .iter()
        .map(|c| {
            let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.controller == *c).collect();
            let mut values: Vec<f64> = mine.iter().filter_map(|r| log_ss_rmse(r)).collect();
            values.sort_by(f64::total_cmp);
            let n = mine.len().max(1) as f64;
            // A staircase; failed runs never reach the curve, so it tops out at the success rate.
            let mut points = Vec::with_capacity(2 * values.len());
            for (i, v) in values.iter().enumerate() {
                points.push((*v, i as f64 / n));
                points.push((*v, (i + 1) as f64 / n));
            }
            let feasible: Vec<&&SweepRow> = mine.iter().filter(|r| r.feasible()).collect();
            let of_feasible = if feasible.is_empty() {
                String::new()
            } else {
                format!(
                    "; {} of the {} feasible draws",
                    feasible.iter().filter(|r| r.succeeded()).count(),
                    feasible.len()
                )
            };
            Series {
                label: format!(
                    "{} ({} of {} inside the paper's funnel{of_feasible})",
                    label(*c),
                    values.len(),
                    mine.len()
                ),
                color: controller_color(*c),
                width: 2,
                points,
                markers: false,
                dashed: false,
                stopped_at: None,
            }
        })
        .collect();
    Panel {
        title: "ECDF of the steady-state RMSE (runs inside the paper's funnel)".into(),
        x_label: log_ss_rmse_label(),
        y_label: "fraction of runs".into(),
        series: ecdf_series,
        y_range: Some((0.0, 1.02)),
        ..Panel::default()
    }
}

/// The steady-state RMSE against swept key `k`, failed runs in grey on a
/// line above the successful ones (so the region where runs fail shows).
/// The key's values are in the units of the scenario file.
fn parameter_panel(rows: &[SweepRow], controllers: &[ControllerId], k: &str) -> Panel {
    let top = rows
        .iter()
        .filter_map(log_ss_rmse)
        .fold(f64::NEG_INFINITY, f64::max);
    let failed_at = if top.is_finite() { top + 0.25 } else { 0.0 };
    let mut series: Vec<Series> = controllers
        .iter()
        .map(|c| Series {
            label: label(*c),
            color: controller_color(*c),
            width: 2,
            points: rows
                .iter()
                .filter(|r| r.controller == *c)
                .filter_map(|r| Some((*r.parameters.get(k)?, log_ss_rmse(r)?)))
                .collect(),
            markers: true,
            dashed: false,
            stopped_at: None,
        })
        .collect();
    series.push(Series {
        label: "left the funnel or diverged (any controller)".into(),
        color: RGBColor(120, 120, 120),
        width: 2,
        points: rows
            .iter()
            .filter(|r| !r.succeeded())
            .filter_map(|r| Some((*r.parameters.get(k)?, failed_at)))
            .collect(),
        markers: true,
        dashed: false,
        stopped_at: None,
    });
    let bottom = rows
        .iter()
        .filter_map(log_ss_rmse)
        .fold(f64::INFINITY, f64::min);
    let (bottom, top) = if bottom.is_finite() {
        (bottom, failed_at)
    } else {
        (failed_at - 1.0, failed_at)
    };
    let span = (top - bottom).max(0.5);
    Panel {
        title: format!("ss_rmse against {k} (failed runs on the top row)"),
        x_label: format!("{k} (as in the scenario file)"),
        y_label: log_ss_rmse_label(),
        series,
        y_range: Some((bottom - 0.1 * span, top + 0.1 * span)),
        ..Panel::default()
    }
}
