//! The figure of `mecanum replay` with a log of measured poses: the
//! model's pose error against the robot's, per axis.

use std::path::{Path, PathBuf};

use mecanum_sim::studies::model_error::ModelError;
use plotters::style::RGBColor;

use crate::figures::{Figure, write};
use crate::panel::{Panel, PlotError, Series};

/// Writes `<name>.png` and `<name>.svg` into `dir`: `q_model - q_logged`
/// for x, y (mm) and theta (mrad) against time.
pub fn model_error_figure(
    dir: &Path,
    name: &str,
    error: &ModelError,
    log: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let rms = error.rms();
    let axis = |i: usize, label: &str, unit: &str| Panel {
        title: format!("{label}: model minus log (RMS {:.3} {unit})", 1e3 * rms[i]),
        x_label: "t (s)".into(),
        y_label: format!("error ({unit})"),
        series: vec![Series::line(
            format!("{label} error"),
            RGBColor(31, 119, 180),
            2,
            error
                .times
                .iter()
                .zip(&error.errors)
                .map(|(t, e)| (*t, 1e3 * e[i]))
                .collect(),
        )],
        ..Panel::default()
    };
    write(
        vec![Figure {
            name: name.to_string(),
            title: format!("the model against the logged poses ({log})"),
            panels: vec![
                axis(0, "x", "mm"),
                axis(1, "y", "mm"),
                axis(2, "theta", "mrad"),
            ],
            cols: 1,
            caption: format!(
                "open-loop replay of the logged torques from the first logged pose; {} logged poses compared",
                error.times.len()
            ),
            size: (900, 300),
        }],
        dir,
    )
}
