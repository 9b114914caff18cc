//! The figure of `mecanum check --out`: how one noise sample of a
//! measurement moves each controller's wheel torques, at once and in the
//! samples after it ([`mecanum_sim::studies::noise_gain::impulse`]).

use std::path::{Path, PathBuf};

use mecanum_control::error::Num;
use mecanum_sim::ControllerId;
use mecanum_sim::studies::noise_gain::ImpulseResponse;

use crate::figures::{Figure, controller_color, label, layered, write};
use crate::panel::{Panel, PlotError, Series};

/// Writes `<scenario>-noise-gain` into `dir`: one panel per channel of
/// `responses`, one line per controller, the gain in N m per unit of the
/// channel on a log scale against the time after the noise sample.
pub fn noise_figure(
    scenario: &str,
    responses: &[(ControllerId, ImpulseResponse)],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut channels: Vec<_> = responses.iter().map(|(_, r)| r.channel).collect();
    channels.dedup();
    let panels = channels
        .iter()
        .map(|&channel| {
            // FXAFC-G and FXAFC share their velocity loop: drawn wider
            // first, so neither hides the other.
            let series = layered(
                responses
                    .iter()
                    .filter(|(_, r)| r.channel == channel)
                    .map(|(id, r)| {
                        Series::line(
                            label(*id),
                            controller_color(*id),
                            2,
                            r.gains.iter().map(|&(t, g)| (1e3 * t, g)).collect(),
                        )
                    })
                    .collect(),
            );
            let step = responses
                .iter()
                .find(|(_, r)| r.channel == channel)
                .map_or(0.0, |(_, r)| r.step);
            Panel {
                title: format!(
                    "one noise sample on {}: {} {}",
                    channel.name(),
                    Num(step),
                    channel.unit()
                ),
                x_label: "time after the sample (ms)".into(),
                y_label: format!("torque moved (N m per {}), log scale", channel.unit()),
                series,
                y_log: true,
                ..Panel::default()
            }
        })
        .collect();
    write(
        vec![Figure {
            name: crate::names::noise_figure(scenario),
            title: format!("{scenario}: how one noise sample moves the wheel torques"),
            panels,
            cols: 2,
            caption: "the largest wheel's torque change per unit; the robot is held on the reference, so what the integrators take in stays; a gap is a zero".into(),
            size: (620, 380),
        }],
        dir,
    )
}
