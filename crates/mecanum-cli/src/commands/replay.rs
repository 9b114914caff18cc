//! `mecanum replay`: drive a plant open-loop with a torque log (zero-order hold).

use std::path::PathBuf;

use mecanum_control::nalgebra::Vector3;
use mecanum_control::{RobotModel, RobotParameters};
use mecanum_sim::replay::{TorqueLog, replay, replay_csv};
use mecanum_sim::writers::write_atomic;
use mecanum_sim::{Plant, PlantKind, Scenario, ViscousFriction, WheelDisturbance};

use crate::error::CliError;

/// Arguments of `mecanum replay`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// CSV with columns t,tau1,tau2,tau3,tau4 (N m), one row per sample; held between rows.
    #[arg(long)]
    pub torques: PathBuf,
    /// Plant model: wheel-space, rigid-body or design.
    #[arg(long, default_value = "wheel-space")]
    pub plant: String,
    /// RK4 step, s.
    #[arg(long, default_value_t = 1e-4)]
    pub dt: f64,
    /// Friction: `paper` (time-varying D(t)), `none`, or `constant:D1,D2,D3,D4`.
    #[arg(long, default_value = "paper")]
    pub friction: String,
    /// Disturbance: `none` or `paper` ([sin 5t, sin 4t, cos 5t, cos 4t]).
    #[arg(long, default_value = "none")]
    pub disturbance: String,
    /// Take robot parameters, torque limit, friction and disturbance from a scenario file instead.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Per-wheel torque limit, N m.
    #[arg(long, default_value_t = 12.0)]
    pub torque_limit: f64,
    /// Write every Nth step (1 = every step).
    #[arg(long, default_value_t = 1)]
    pub every: u64,
    /// Output CSV: t,x,y,theta,xdot,ydot,thetadot,w1..w4.
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_friction(s: &str) -> Result<ViscousFriction, CliError> {
    match s {
        "paper" => Ok(ViscousFriction::paper()),
        "none" => Ok(ViscousFriction::constant([0.0; 4])),
        _ => {
            let values = s.strip_prefix("constant:").map(|v| {
                v.split(',')
                    .map(|x| x.trim().parse::<f64>())
                    .collect::<Result<Vec<_>, _>>()
            });
            match values {
                Some(Ok(v)) if v.len() == 4 && v.iter().all(|d| d.is_finite() && *d >= 0.0) => {
                    Ok(ViscousFriction::constant([v[0], v[1], v[2], v[3]]))
                }
                _ => Err(CliError::Input(format!(
                    "--friction {s:?}: expected `paper`, `none` or `constant:D1,D2,D3,D4` with four finite values >= 0"
                ))),
            }
        }
    }
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let kind = PlantKind::from_name(&args.plant).ok_or_else(|| {
        CliError::Input(format!(
            "--plant {:?}: unknown plant; choose wheel-space, rigid-body or design",
            args.plant
        ))
    })?;
    if !(args.dt.is_finite() && args.dt > 0.0) {
        return Err(CliError::Input(format!(
            "--dt {}: must be a finite number > 0",
            args.dt
        )));
    }
    if args.every == 0 {
        return Err(CliError::Input("--every must be at least 1".into()));
    }
    let (model, friction, disturbance, limit) = match &args.scenario {
        Some(path) => {
            let s = Scenario::load(path)?;
            (
                s.robot_model(),
                s.friction.clone(),
                s.disturbance.clone(),
                s.actuator.torque_limit,
            )
        }
        None => {
            if !(args.torque_limit.is_finite() && args.torque_limit > 0.0) {
                return Err(CliError::Input(format!(
                    "--torque-limit {}: must be > 0",
                    args.torque_limit
                )));
            }
            let disturbance = match args.disturbance.as_str() {
                "none" => WheelDisturbance::none(),
                "paper" => WheelDisturbance::paper(),
                d => {
                    return Err(CliError::Input(format!(
                        "--disturbance {d:?}: expected `none` or `paper`"
                    )));
                }
            };
            let model =
                RobotModel::new(RobotParameters::default()).expect("paper parameters are valid");
            (
                model,
                parse_friction(&args.friction)?,
                disturbance,
                args.torque_limit,
            )
        }
    };
    let log = TorqueLog::read(&args.torques).map_err(|e| CliError::Input(e.to_string()))?;
    if args.dt > log.times[log.times.len() - 1] - log.times[0] {
        return Err(CliError::Input(format!(
            "--dt {} is longer than the log's time span",
            args.dt
        )));
    }
    let plant = Plant {
        kind,
        model,
        friction,
        disturbance,
    };
    let samples = replay(&plant, &log, args.dt, limit, args.every, Vector3::zeros());
    write_atomic(&args.out, replay_csv(&samples).as_bytes())
        .map_err(|e| CliError::Failed(e.to_string()))?;
    eprintln!("wrote {} rows to {}", samples.len(), args.out.display());
    Ok(())
}
