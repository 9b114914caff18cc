//! The figure of `mecanum tune`: how the search converged.

use std::path::{Path, PathBuf};

use mecanum_sim::studies::tune::{TuneResults, Tuning};
use plotters::style::RGBColor;

use crate::figures::{Figure, write};
use crate::panel::{Panel, PlotError, Series};

/// Distinct colours for the parameters' lines (Tableau 10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Writes `tune-convergence` into `dir`: every candidate's objective with
/// the best so far (log scale), and the best candidate's parameters so far,
/// each as a share of its range.
pub fn tune_figure(
    dir: &Path,
    tuning: &Tuning,
    results: &TuneResults,
) -> Result<Vec<PathBuf>, PlotError> {
    let evaluations = &results.evaluations;
    let dots = |feasible: bool| -> Vec<(f64, f64)> {
        evaluations
            .iter()
            .enumerate()
            .filter(|(_, e)| e.score.feasible == feasible)
            .map(|(i, e)| (i as f64, e.score.objective))
            .collect()
    };
    let best_index = results.best_so_far();
    let best_so_far = best_index
        .iter()
        .enumerate()
        .map(|(i, &b)| (i as f64, evaluations[b].score.objective))
        .collect();
    let feasible = dots(true);
    let none_feasible = feasible.is_empty();
    // The line first and thin, the dots over it: a candidate on the best
    // value so far stays visible.
    let mut objective = vec![
        Series::line("best so far", RGBColor(0, 0, 0), 1, best_so_far),
        Series::dots(
            "infeasible candidates (a sample failed)",
            RGBColor(150, 150, 150),
            dots(false),
        ),
        Series::dots("feasible candidates", RGBColor(44, 160, 44), feasible),
    ];
    objective.retain(|s| !s.points.is_empty());
    // Both panels on one x axis, with room on the right for the legends.
    let x_range = Some((0.0, 1.45 * evaluations.len().max(2) as f64));
    // The keys without the tuned controller's table, which all share.
    let table = format!("controllers.{}.", tuning.controller);
    let parameters = tuning
        .parameters
        .iter()
        .enumerate()
        .map(|(j, p)| {
            Series::line(
                p.key.strip_prefix(&table).unwrap_or(&p.key).to_string(),
                PALETTE[j % PALETTE.len()],
                2,
                best_index
                    .iter()
                    .enumerate()
                    .map(|(i, &b)| (i as f64, p.unit(evaluations[b].values[j])))
                    .collect(),
            )
        })
        .collect();
    write(
        vec![Figure {
            name: crate::names::TUNE_CONVERGENCE.into(),
            title: format!("tuning {} ({})", tuning.controller, tuning.file.display()),
            panels: vec![
                Panel {
                    title: if none_feasible {
                        "objective of every candidate (none feasible: each failed a sample)".into()
                    } else {
                        "objective of every candidate".into()
                    },
                    x_label: "candidate (in the order evaluated)".into(),
                    y_label: "objective, log scale".into(),
                    series: objective,
                    y_log: true,
                    x_range,
                    ..Panel::default()
                },
                Panel {
                    title: format!(
                        "the best candidate so far ({} ...)",
                        table.trim_end_matches('.')
                    ),
                    x_label: "candidate (in the order evaluated)".into(),
                    y_label: "share of the parameter's range".into(),
                    series: parameters,
                    y_range: Some((-0.02, 1.02)),
                    x_range,
                    ..Panel::default()
                },
            ],
            cols: 1,
            caption: format!(
                "{} candidates on samples 0..{} of {}; the objective adds a penalty per failed sample",
                evaluations.len(),
                tuning.samples,
                tuning.sweep.file.display(),
            ),
            size: (900, 420),
        }],
        dir,
    )
}
