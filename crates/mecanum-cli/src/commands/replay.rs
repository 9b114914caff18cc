//! `mecanum replay`: drive a plant open-loop with a torque log (zero-order hold).

use std::path::{Path, PathBuf};

use mecanum_control::nalgebra::Vector3;
use mecanum_control::{RobotModel, RobotParameters};
use mecanum_sim::replay::{
    LogRows, ReplayError, TorqueLogError, push_replay_row, replay_header, replay_rows, scan,
};
use mecanum_sim::writers::{StreamFile, with_suffix};
use mecanum_sim::{Plant, PlantKind, Scenario, ViscousFriction, WheelDisturbance};

use crate::error::CliError;
use crate::outputs::Inputs;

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
    /// Take robot parameters, torque limit, friction, disturbance and the
    /// record interval from a scenario file instead (not with --friction,
    /// --disturbance or --torque-limit).
    #[arg(long, conflicts_with_all = ["friction", "disturbance", "torque_limit"])]
    pub scenario: Option<PathBuf>,
    /// Per-wheel torque limit, N m.
    #[arg(long, default_value_t = 12.0)]
    pub torque_limit: f64,
    /// Write every Nth step (default: every 0.01 s, or the scenario's record interval).
    #[arg(long)]
    pub every: Option<u64>,
    /// Output CSV: t,x,y,theta,xdot,ydot,thetadot,w1..w4.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Run even if the replay takes more than 1e8 steps.
    #[arg(long)]
    pub allow_long: bool,
}

/// The record interval without a scenario, s.
const DEFAULT_RECORD_INTERVAL: f64 = 0.01;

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
    if args.every == Some(0) {
        return Err(CliError::Input("--every must be at least 1".into()));
    }
    check_output(&args)?;
    let (plant, limit, record_interval) = plant_from(&args, kind)?;
    let span = scan(&args.torques).map_err(|e| CliError::Input(e.to_string()))?;
    if args.dt > span.end - span.start {
        return Err(CliError::Input(format!(
            "--dt {} is longer than the log's time span",
            args.dt
        )));
    }
    super::check_span(
        &args.torques.display().to_string(),
        span.end - span.start,
        args.dt,
        args.allow_long,
    )?;
    let stride = args
        .every
        .unwrap_or_else(|| mecanum_sim::runner::trace_stride(record_interval, args.dt));
    write_replay(&args, &plant, &span, limit, stride)
}

/// The plant, torque limit and record interval: from `--scenario`, or the
/// paper's robot with `--friction`, `--disturbance` and `--torque-limit`.
fn plant_from(args: &Args, kind: PlantKind) -> Result<(Plant, f64, f64), CliError> {
    if let Some(path) = &args.scenario {
        let s = Scenario::load(path)?;
        let plant = Plant {
            kind,
            model: s.robot_model(),
            friction: s.friction.clone(),
            disturbance: s.disturbance.clone(),
        };
        return Ok((plant, s.actuator.torque_limit, s.simulation.record_interval));
    }
    if !(args.torque_limit.is_finite() && args.torque_limit > 0.0) {
        return Err(CliError::Input(format!(
            "--torque-limit {}: must be a finite number > 0 N m",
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
    let plant = Plant {
        kind,
        model: RobotModel::new(RobotParameters::default()).expect("paper parameters are valid"),
        friction: parse_friction(&args.friction)?,
        disturbance,
    };
    Ok((plant, args.torque_limit, DEFAULT_RECORD_INTERVAL))
}

/// Where a replay that diverges writes its rows: `<out without .csv>.partial.csv`.
fn partial_path(out: &Path) -> PathBuf {
    let text = out.as_os_str().to_string_lossy();
    match text.strip_suffix(".csv") {
        Some(stem) => with_suffix(Path::new(stem), "partial.csv"),
        None => with_suffix(out, "partial.csv"),
    }
}

/// Refuses an output that is an input (the torque log, the scenario or its
/// pose table, under any spelling of the path), a directory, or an
/// existing file without `--force`.
fn check_output(args: &Args) -> Result<(), CliError> {
    let out = &args.out;
    let mut given = vec![args.torques.clone()];
    if let Some(path) = &args.scenario {
        given.push(path.clone());
        if let Ok(s) = Scenario::load(path) {
            given.extend(s.files_read().into_iter().map(Path::to_path_buf));
        }
    }
    let inputs = Inputs::resolve(&given);
    inputs.refuse(out, "the replay")?;
    inputs.refuse(&partial_path(out), "the replay's partial rows")?;
    if out.is_dir() {
        return Err(CliError::Input(format!(
            "--out {} is a directory; give the output CSV file's path",
            out.display()
        )));
    }
    if out.exists() && !args.force {
        return Err(CliError::Input(format!(
            "--out {} exists; pass --force to overwrite it",
            out.display()
        )));
    }
    Ok(())
}

/// Streams the replay into `out.tmp` and renames it to `--out`, or, if the
/// replay diverges, to the `.partial.csv` beside it (exit 1).
fn write_replay(
    args: &Args,
    plant: &Plant,
    span: &mecanum_sim::replay::LogSpan,
    limit: f64,
    stride: u64,
) -> Result<(), CliError> {
    let failed = |e: String| CliError::Failed(e);
    let out = &args.out;
    let mut file = StreamFile::create(out).map_err(|e| failed(e.to_string()))?;
    let rows = LogRows::open(&args.torques).map_err(|e| CliError::Input(e.to_string()))?;
    let mut line = replay_header();
    let mut record = |s: &mecanum_sim::replay::ReplaySample| {
        push_replay_row(&mut line, s);
        let r = file.write_all(line.as_bytes());
        line.clear();
        r
    };
    let result = replay_rows(
        plant,
        rows,
        span,
        args.dt,
        limit,
        stride,
        Vector3::zeros(),
        &mut record,
    );
    match result {
        Ok(rows) => {
            file.finish(out).map_err(|e| failed(e.to_string()))?;
            eprintln!("wrote {rows} rows to {}", out.display());
            Ok(())
        }
        Err(ReplayError::Log(TorqueLogError::Diverged { t, what })) => {
            let partial = partial_path(out);
            file.finish(&partial).map_err(|e| failed(e.to_string()))?;
            Err(failed(format!(
                "the replay diverged at t = {t:.6} s: the plant state `{what}` became non-finite; the rows up to then are in {}",
                partial.display()
            )))
        }
        // A bad row further down the log: nothing is kept (the file is dropped).
        Err(ReplayError::Log(e)) => Err(CliError::Input(e.to_string())),
        Err(ReplayError::Output(e)) => Err(failed(format!("cannot write {}: {e}", out.display()))),
    }
}
