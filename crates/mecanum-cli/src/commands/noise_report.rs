//! `check`'s report of where measurement noise goes: each controller's
//! small-signal gain from each measurement channel to the wheel torques
//! ([`mecanum_sim::studies::noise_gain`]), and the term of its law that carries it.

use std::path::{Path, PathBuf};

use mecanum_control::error::Num;
use mecanum_sim::Scenario;
use mecanum_sim::studies::noise_gain::{Channel, impulse};

use crate::error::CliError;
use mecanum_sim::files::output_plan::{Existing, OutputPlan};
use mecanum_sim::simulation::metric_columns::Style;
use mecanum_sim::studies::noise_gain::{DEFAULT_STEP, noise_gains};

/// The section of `check`'s report, in Markdown.
pub fn noise_report(scenario: &Scenario) -> String {
    let mut out = format!(
        "\n## Where measurement noise goes\n\nThe gain from each measurement channel to the wheel torques at the steady state on the reference (t = {} s): N m of the largest wheel's torque per unit of the channel, at once with the controller's state held (direct), and one sample later through its states (observer, command filter, adaptation). Each is taken with a step of the sensor's noise sigma (or {} without one), so `direct x step` is how far one noise sample moves the torque. The largest term is the part of the control law that carries most of the direct gain.\n",
        Num(scenario.simulation.steady_state_from),
        Num(DEFAULT_STEP)
    );
    for id in scenario.controller_ids() {
        out.push_str(&format!("\n### {}\n\n", id.label()));
        let gains = match noise_gains(scenario, id) {
            Ok(g) => g,
            Err(e) => {
                out.push_str(&format!("Not available: {e}.\n"));
                continue;
            }
        };
        out.push_str("| channel | step | direct (N m per unit) | after one sample | torque moved by one step (N m) | largest term |\n|---|---|---|---|---|---|\n");
        for g in &gains {
            let largest = match g.largest_term() {
                Some((_, 0.0)) => "none: no direct path".into(),
                Some((name, gain)) if g.terms.len() > 1 => {
                    format!("{name}: {}", gain_cell(gain))
                }
                _ => "- (the law is not split)".into(),
            };
            out.push_str(&format!(
                "| {} ({}) | {} | {} | {} | {} | {largest} |\n",
                g.channel.name(),
                g.channel.unit(),
                Num(g.step),
                gain_cell(g.direct),
                gain_cell(g.after_one_sample),
                gain_cell(g.direct * g.step),
            ));
        }
        // Every term, for one pose and one velocity channel.
        for g in gains.iter().filter(|g| g.terms.len() > 1).step_by(3) {
            let terms: Vec<String> = g
                .terms
                .iter()
                .map(|(name, gain)| format!("{name} {}", gain_cell(*gain)))
                .collect();
            out.push_str(&format!(
                "
By term, channel {}: {}.
",
                g.channel.name(),
                terms.join(", ")
            ));
        }
    }
    out
}

/// A gain in three significant digits: `2.80e5`.
fn gain_cell(v: f64) -> String {
    Style::Scientific(2).format(Some(v))
}

/// How many samples after a noise sample the figure shows.
const FIGURE_SAMPLES: usize = 200;

/// The noise figure's output directory, taken (locked, checked against the
/// inputs) before any work: [`noise_figure`] draws into it.
pub struct NoiseFigureOutputs {
    /// Held: the directory stays locked until the figure is written.
    _outputs: mecanum_sim::files::output_plan::Outputs,
}

/// Takes `dir` for the noise figure of `scenario` (read from `file`).
pub fn take_noise_figure(
    file: &Path,
    scenario: &Scenario,
    dir: &Path,
    force: bool,
) -> Result<NoiseFigureOutputs, CliError> {
    let mut plan = OutputPlan::new(dir);
    plan.scenario(file, scenario);
    plan.figure(
        &mecanum_plot::names::noise_figure(&scenario.name),
        "the noise figure",
    )?;
    Ok(NoiseFigureOutputs {
        _outputs: plan.take(force, Existing::Refuse)?,
    })
}

/// Draws `<scenario>-noise-gain` into `dir`, taken by [`take_noise_figure`]:
/// the impulse response of the torques to one noise sample on `x` and on
/// `xdot`, every controller of the scenario. Returns the figure's stem.
pub fn noise_figure(
    scenario: &Scenario,
    dir: &Path,
    _taken: &NoiseFigureOutputs,
) -> Result<PathBuf, CliError> {
    let name = mecanum_plot::names::noise_figure(&scenario.name);
    let mut responses = Vec::new();
    for channel in [Channel::Pose(0), Channel::Velocity(0)] {
        for id in scenario.controller_ids() {
            let r = impulse(scenario, id, channel, FIGURE_SAMPLES)
                .map_err(|e| CliError::Failed(e.to_string()))?;
            responses.push((id, r));
        }
    }
    mecanum_plot::noise_figure(&scenario.name, &responses, dir)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    Ok(dir.join(name))
}
