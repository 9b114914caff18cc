//! The figure of `mecanum identify`: a log's measured motion against what
//! the base scenario's model and the identified one predict from its
//! torques, per axis, over the prediction segments.

use std::path::{Path, PathBuf};

use mecanum_sim::studies::identify::{Identification, PredictedMotion};
use plotters::style::RGBColor;

use crate::figures::{Figure, write};
use crate::panel::{Panel, PlotError, Series};

/// The most points drawn per series (the log is thinned evenly).
const MAX_POINTS: usize = 3000;

/// Writes `<dir>/<name>.png` and `.svg` for the first log of `motions`.
pub fn identify_figure(
    dir: &Path,
    name: &str,
    motion: &PredictedMotion,
    identification: &Identification,
) -> Result<Vec<PathBuf>, PlotError> {
    let every = motion.t.len().div_ceil(MAX_POINTS).max(1);
    let points = |poses: &[[f64; 3]], axis: usize| -> Vec<(f64, f64)> {
        motion
            .t
            .iter()
            .zip(poses)
            .step_by(every)
            .map(|(t, q)| (*t, q[axis]))
            .collect()
    };
    let (base, identified) = (
        identification.prediction.base.rms,
        identification.prediction.identified.rms,
    );
    let errors = |poses: &[[f64; 3]], axis: usize, scale: f64| -> Vec<(f64, f64)> {
        motion
            .t
            .iter()
            .zip(poses.iter().zip(&motion.measured))
            .step_by(every)
            .map(|(t, (p, m))| (*t, scale * (p[axis] - m[axis])))
            .collect()
    };
    let error_panel = |axis: usize, label: &str, unit: &str, scale: f64| Panel {
        title: format!(
            "{label}: model minus log, RMS {:.1} {unit} (base) -> {:.1} {unit} (identified)",
            scale * base[axis],
            scale * identified[axis]
        ),
        x_label: "t (s)".into(),
        y_label: format!("error ({unit})"),
        series: vec![
            Series::line(
                "base model",
                RGBColor(255, 127, 14),
                2,
                errors(&motion.base, axis, scale),
            ),
            Series::line(
                "identified",
                RGBColor(31, 119, 180),
                2,
                errors(&motion.identified, axis, scale),
            ),
        ],
        ..Panel::default()
    };
    let panel = |axis: usize, label: &str| Panel {
        title: format!("{label}: logged and predicted"),
        x_label: "t (s)".into(),
        y_label: format!("{label} ({})", if axis < 2 { "m" } else { "rad" }),
        series: vec![
            Series::line(
                "logged",
                RGBColor(0, 0, 0),
                3,
                points(&motion.measured, axis),
            ),
            Series::line(
                "base model",
                RGBColor(255, 127, 14),
                2,
                points(&motion.base, axis),
            )
            .dashed(),
            Series::line(
                "identified",
                RGBColor(31, 119, 180),
                2,
                points(&motion.identified, axis),
            ),
        ],
        ..Panel::default()
    };
    write(
        vec![Figure {
            name: name.to_string(),
            title: format!("logged against predicted motion ({})", motion.file),
            panels: vec![
                panel(0, "x"),
                error_panel(0, "x", "mm", 1e3),
                panel(1, "y"),
                error_panel(1, "y", "mm", 1e3),
                panel(2, "theta"),
                error_panel(2, "theta", "mrad", 1e3),
            ],
            cols: 2,
            caption: format!(
                "each model driven by the logged torques, restarted from the logged state every {} s",
                identification.prediction.segment
            ),
            size: (700, 300),
        }],
        dir,
    )
}
