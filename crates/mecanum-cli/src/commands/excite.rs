//! `mecanum excite`: a torque sequence for a robot to run and log, which
//! `identify` turns into the robot's parameters
//! (`mecanum_sim::studies::excitation`, docs/model.md §15).

use std::path::PathBuf;

use mecanum_sim::Scenario;
use mecanum_sim::files::output_plan::{Existing, OutputPlan};
use mecanum_sim::files::trace_csv::push_row;
use mecanum_sim::files::writers::{write_atomic, write_json};
use mecanum_sim::studies::excitation::{Excitation, ExcitationSpec, excite};
use mecanum_sim::studies::identify::equations::ChassisModel;

use crate::error::CliError;

/// Arguments of `mecanum excite`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The base scenario: the robot the excitation is sized on, and its torque limit.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output directory: `excite.csv` (t,tau1..tau4), `excite.json`, `excite.md`.
    #[arg(long)]
    pub out: PathBuf,
    /// Length, s.
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// The side of the square floor area, centred on the start, the robot
    /// must stay in, m.
    #[arg(long, default_value_t = 3.0)]
    pub area: f64,
    /// The largest heading from the start, rad.
    #[arg(long, default_value_t = 1.0)]
    pub max_heading: f64,
    /// The share of the torque limit the peak wheel torque may reach.
    #[arg(long, default_value_t = 0.8)]
    pub margin: f64,
    /// Replace the files an earlier command wrote in --out.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let scenario = Scenario::load(&args.scenario)?;
    let spec = ExcitationSpec {
        duration: args.duration,
        rate: args.rate,
        area: args.area,
        max_heading: args.max_heading,
        margin: args.margin,
        ..ExcitationSpec::new(scenario.actuator.torque_limit)
    };
    let model = ChassisModel::of(scenario.plant.model);
    let mut plan = OutputPlan::new(&args.out);
    plan.file("excite.csv", "the torque sequence")?;
    plan.file("excite.json", "the excitation's description")?;
    plan.file("excite.md", "the excitation's report")?;
    plan.scenario(&args.scenario, &scenario);
    let excitation = excite(&spec, &scenario.robot, &scenario.friction, model)
        .map_err(|e| CliError::Input(e.to_string()))?;
    let _outputs = plan.take(args.force, Existing::Refuse)?;
    let failed = |e: &dyn std::fmt::Display| CliError::Failed(e.to_string());
    let mut csv = String::from("t,tau1,tau2,tau3,tau4\n");
    for (t, tau) in excitation.times.iter().zip(&excitation.torques) {
        push_row(&mut csv, &[*t, tau[0], tau[1], tau[2], tau[3]]);
    }
    write_atomic(&args.out.join("excite.csv"), csv.as_bytes()).map_err(|e| failed(&e))?;
    write_json(&args.out.join("excite.json"), &excitation).map_err(|e| failed(&e))?;
    let report = excite_markdown(
        &excitation,
        &args.scenario.display().to_string(),
        &args.out.display().to_string(),
    );
    write_atomic(&args.out.join("excite.md"), report.as_bytes()).map_err(|e| failed(&e))?;
    println!(
        "{} s of torques at {} Hz, peak {:.2} N m; the base model moves within |x| {:.2} m, |y| {:.2} m, |theta| {:.2} rad",
        spec.duration,
        spec.rate,
        excitation.peak_torque,
        excitation.extent[0],
        excitation.extent[1],
        excitation.extent[2]
    );
    println!("wrote {}", args.out.display());
    Ok(())
}

fn excite_markdown(e: &Excitation, scenario: &str, out: &str) -> String {
    let mut s = String::from("# Excitation\n\n");
    s.push_str(&format!(
        "{} s of wheel torques at {} Hz for the robot of `{scenario}`, peak {:.2} N m ({:.0} % of the {} N m limit). On that model it moves at most {:.2} m along x, {:.2} m along y and {:.2} rad in heading from its start (the area is {} m square, the heading bound {} rad), at up to {:.2} m/s.\n\n",
        e.spec.duration,
        e.spec.rate,
        e.peak_torque,
        100.0 * e.peak_torque / e.spec.torque_limit,
        e.spec.torque_limit,
        e.extent[0],
        e.extent[1],
        e.extent[2],
        e.spec.area,
        e.spec.max_heading,
        e.peak_speed
    ));
    s.push_str(
        "| mode | wheel pattern | amplitude (N m) | frequencies (Hz) |\n|---|---|---|---|\n",
    );
    for m in &e.modes {
        let f: Vec<String> = m.frequencies.iter().map(|f| format!("{f:.2}")).collect();
        s.push_str(&format!(
            "| {} | {:?} | {:.2} | {} |\n",
            m.mode,
            m.pattern,
            m.amplitude,
            f.join(", ")
        ));
    }
    s.push_str(&format!(
        "\nThe null-space mode spins the wheels without moving the chassis: it is what separates the wheel inertia from the mass and the yaw inertia. Run `excite.csv` on the robot open loop (each row's torques held to the next), log its poses and wheel speeds, and give the log to `mecanum identify --scenario {scenario}`. On a plant of this project, `mecanum replay --torques {out}/excite.csv --scenario ROBOT.toml --every 10 --out log.csv` writes such a log.\n"
    ));
    s
}
