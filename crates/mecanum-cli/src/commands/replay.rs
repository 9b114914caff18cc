//! `mecanum replay`: drive a plant open-loop with a torque log (zero-order hold).

use std::path::{Path, PathBuf};

use mecanum_control::nalgebra::Vector3;
use mecanum_control::{RobotModel, RobotParameters};
use mecanum_sim::files::replay_trace::{push_replay_row, replay_header};
use mecanum_sim::files::robot_log::{LogTopics, LoggedPose, read_mcap};
use mecanum_sim::files::torque_log::{LogRow, LogRows, LogSpan, TorqueLogError, scan};
use mecanum_sim::files::writers::{StreamFile, with_suffix};
use mecanum_sim::studies::model_error::{ModelError, PoseMatcher};
use mecanum_sim::studies::replay::{ReplayError, replay_rows};
use mecanum_sim::{Plant, PlantKind, Scenario, ViscousFriction, WheelDisturbance};

use crate::error::CliError;
use mecanum_sim::files::output_plan::{Inputs, check_output_file};

/// Arguments of `mecanum replay`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// CSV with columns t,tau1,tau2,tau3,tau4 (N m), one row per sample, or
    /// a robot's MCAP log (`.mcap`); the torques are held between rows.
    #[arg(long)]
    pub torques: PathBuf,
    /// MCAP log: the topic of the applied wheel torques (fields wheel1..wheel4, N m).
    #[arg(long, default_value = mecanum_sim::files::mcap_trace::APPLIED_TORQUE_TOPIC)]
    pub torque_topic: String,
    /// MCAP log: the topic of the measured poses (fields x, y, theta; optional
    /// xdot, ydot, thetadot). When the log has it, the replay starts at the
    /// first logged pose and reports the model's error against every logged
    /// pose, per axis, with the figure `<out stem>-model-error.png`.
    /// Default: `/mecanum/pose`, if the log has it.
    #[arg(long)]
    pub pose_topic: Option<String>,
    /// Plant model: wheel-space, rigid-body, design, or mujoco (a build
    /// with the `mujoco` feature). Default: the scenario's plant with
    /// --scenario, else wheel-space.
    #[arg(long)]
    pub plant: Option<String>,
    /// The step, s (RK4's, or MuJoCo's). Default: the scenario's
    /// simulation.dt with --scenario, else 1e-4.
    #[arg(long)]
    pub dt: Option<f64>,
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
    /// Output CSV: t,x,y,theta,xdot,ydot,thetadot,w1..w4,tau1..tau4 (the
    /// torque held from each row's time): a motion log `identify` reads.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Run even if the replay takes more than 1e8 steps.
    #[arg(long)]
    pub allow_long: bool,
}

/// The step without a scenario, s.
const DEFAULT_DT: f64 = 1e-4;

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
    let kind = match &args.plant {
        None => None,
        Some(name) => match PlantKind::from_name(name) {
            Some(kind) => Some(kind),
            None => {
                return Err(CliError::Input(format!(
                    "--plant {name:?}: unknown plant; choose wheel-space, rigid-body, design or mujoco"
                )));
            }
        },
    };
    if let Some(dt) = args.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CliError::Input(format!(
                "--dt {dt}: must be a finite number > 0"
            )));
        }
    }
    if args.every == Some(0) {
        return Err(CliError::Input("--every must be at least 1".into()));
    }
    check_output(&args)?;
    let Replayed {
        plant,
        limit,
        record_interval,
        dt,
    } = plant_from(&args, kind)?;
    if plant.kind == PlantKind::Mujoco {
        let whose = match kind {
            Some(_) => "--plant mujoco",
            None => "the scenario's plant is mujoco",
        };
        mecanum_sim::simulation::mujoco::availability()
            .map_err(|e| CliError::Input(format!("{whose}: {e}")))?;
    }
    let log = if is_mcap(&args.torques) {
        let topics = LogTopics {
            torque: args.torque_topic.clone(),
            pose: args
                .pose_topic
                .clone()
                .unwrap_or_else(|| mecanum_sim::files::mcap_trace::POSE_TOPIC.to_string()),
            pose_required: args.pose_topic.is_some(),
        };
        super::check_regular_file(&args.torques, "--torques")?;
        Some(
            read_mcap(&args.torques, &topics, MCAP_LIMIT)
                .map_err(|e| CliError::Input(e.to_string()))?,
        )
    } else {
        if args.pose_topic.is_some() {
            return Err(CliError::Input(format!(
                "--pose-topic: {} is a CSV torque log, which has no topics; give an MCAP log (.mcap)",
                args.torques.display()
            )));
        }
        None
    };
    let span = match &log {
        Some(log) => {
            for note in &log.notes {
                eprintln!("{}: {note}", args.torques.display());
            }
            LogSpan {
                start: log.start(),
                end: log.end(),
                rows: log.torques.times.len() as u64,
            }
        }
        None => scan(&args.torques).map_err(|e| CliError::Input(e.to_string()))?,
    };
    if dt > span.end - span.start {
        return Err(CliError::Input(format!(
            "the step {dt} s (--dt) is longer than the log's time span"
        )));
    }
    super::check_span(
        &args.torques.display().to_string(),
        span.end - span.start,
        dt,
        args.allow_long,
    )?;
    let stride = args
        .every
        .unwrap_or_else(|| mecanum_sim::simulation::runner::trace_stride(record_interval, dt));
    match &log {
        Some(log) => {
            let figure = figure_stem(&args.out);
            if !log.poses.is_empty() && !args.force {
                for suffix in mecanum_sim::files::output_plan::FIGURE_SUFFIXES {
                    let path = with_suffix(&figure, suffix);
                    if path.exists() {
                        return Err(CliError::Input(format!(
                            "{} exists; pass --force to overwrite it",
                            path.display()
                        )));
                    }
                }
            }
            let first = log.poses.first();
            let start = Start {
                pose: first.map_or(Vector3::zeros(), |p| Vector3::from(p.pose)),
                velocity: first
                    .and_then(|p| p.velocity)
                    .map_or(Vector3::zeros(), Vector3::from),
            };
            write_replay(
                &args,
                &plant,
                log.torques.rows(),
                &span,
                dt,
                limit,
                stride,
                start,
                &log.poses,
            )
        }
        None => {
            let rows = LogRows::open(&args.torques).map_err(|e| CliError::Input(e.to_string()))?;
            write_replay(
                &args,
                &plant,
                rows,
                &span,
                dt,
                limit,
                stride,
                Start::default(),
                &[],
            )
        }
    }
}

/// The most of an MCAP log `replay` reads into memory, bytes.
const MCAP_LIMIT: u64 = 2_000_000_000;

/// An MCAP file: named `.mcap`, or starting with MCAP's magic bytes.
fn is_mcap(path: &Path) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        return true;
    }
    let mut magic = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok_and(|()| &magic == b"\x89MCAP0\r\n")
}

/// `--out` without `.csv`: the stem of the files written beside it.
fn out_stem(out: &Path) -> PathBuf {
    let text = out.as_os_str().to_string_lossy();
    PathBuf::from(text.strip_suffix(".csv").unwrap_or(&text))
}

/// `<out stem>-model-error`: the model-error figure's stem.
fn figure_stem(out: &Path) -> PathBuf {
    PathBuf::from(mecanum_plot::names::model_error_figure(
        &out_stem(out).to_string_lossy(),
    ))
}

/// Where the replay starts.
#[derive(Clone, Copy, Debug, Default)]
struct Start {
    pose: Vector3<f64>,
    velocity: Vector3<f64>,
}

/// What a replay drives, and how.
struct Replayed {
    plant: Plant,
    /// The per-wheel torque limit, N m.
    limit: f64,
    /// The record interval, s.
    record_interval: f64,
    /// The step, s.
    dt: f64,
}

/// The plant, torque limit, record interval and step: from `--scenario`,
/// or the paper's robot with `--friction`, `--disturbance` and
/// `--torque-limit`; `--plant` and `--dt` where given.
fn plant_from(args: &Args, kind: Option<PlantKind>) -> Result<Replayed, CliError> {
    if let Some(path) = &args.scenario {
        let s = Scenario::load(path)?;
        // The scenario's plant, its [mismatch] applied, on the --plant model.
        let mut plant = s.plant();
        if let Some(kind) = kind {
            plant.kind = kind;
        }
        return Ok(Replayed {
            plant,
            limit: s.actuator.torque_limit,
            record_interval: s.simulation.record_interval,
            dt: args.dt.unwrap_or(s.simulation.dt),
        });
    }
    let kind = kind.unwrap_or(PlantKind::WheelSpace);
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
        floor_friction: mecanum_sim::simulation::floor::DEFAULT_FLOOR_FRICTION,
        mujoco: Default::default(),
    };
    Ok(Replayed {
        plant,
        limit: args.torque_limit,
        record_interval: DEFAULT_RECORD_INTERVAL,
        dt: args.dt.unwrap_or(DEFAULT_DT),
    })
}

/// Where a replay that diverges writes its rows: `<out without .csv>.partial.csv`.
fn partial_path(out: &Path) -> PathBuf {
    with_suffix(&out_stem(out), "partial.csv")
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
    // An MCAP log may hold poses, whose model-error figure goes beside --out.
    let figure = figure_stem(out);
    for suffix in mecanum_sim::files::output_plan::FIGURE_SUFFIXES {
        inputs.refuse(&with_suffix(&figure, suffix), "the model-error figure")?;
    }
    Ok(check_output_file(out, "the replay", &inputs, args.force)?)
}

/// Streams the replay into `out.tmp` and renames it to `--out`, or, if the
/// replay diverges, to the `.partial.csv` beside it (exit 1).
///
/// With logged `poses`, every step is matched against them and the model's
/// error is printed per axis and drawn.
fn write_replay(
    args: &Args,
    plant: &Plant,
    rows: impl Iterator<Item = Result<LogRow, TorqueLogError>>,
    span: &LogSpan,
    dt: f64,
    limit: f64,
    stride: u64,
    start: Start,
    poses: &[LoggedPose],
) -> Result<(), CliError> {
    let failed = |e: String| CliError::Failed(e);
    let out = &args.out;
    let mut file = StreamFile::create(out).map_err(|e| failed(e.to_string()))?;
    let mut line = replay_header();
    let mut matcher = PoseMatcher::new(poses, dt);
    let mut step = 0u64;
    let mut written = 0u64;
    let mut record = |s: &mecanum_sim::files::replay_trace::ReplaySample| {
        matcher.observe(s);
        let k = step;
        step += 1;
        if k % stride != 0 {
            return Ok(());
        }
        written += 1;
        push_replay_row(&mut line, s);
        let r = file.write_all(line.as_bytes());
        line.clear();
        r
    };
    // Every step goes to `record`, which writes every `stride`-th.
    let result = replay_rows(
        plant,
        rows,
        span,
        dt,
        limit,
        1,
        start.pose,
        start.velocity,
        &mut record,
    );
    match result {
        Ok(_) => {
            file.finish(out).map_err(|e| failed(e.to_string()))?;
            eprintln!("wrote {written} rows to {}", out.display());
            if !poses.is_empty() {
                report_model_error(args, &matcher.error)?;
            }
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
        // MuJoCo refused the model or became unstable: nothing is kept.
        Err(e) => Err(failed(e.to_string())),
    }
}

/// Prints the model's error against the logged poses per axis and draws it.
fn report_model_error(args: &Args, error: &ModelError) -> Result<(), CliError> {
    if error.times.is_empty() {
        eprintln!("no logged pose falls on the replay's steps: nothing to compare");
        return Ok(());
    }
    let (rms, max, last) = (error.rms(), error.max_abs(), error.last());
    println!(
        "the model against {} logged poses of {} (model minus log):\n",
        error.times.len(),
        args.torques.display()
    );
    println!("| axis | RMS | max abs | at the end |\n|---|---|---|---|");
    for (i, (axis, unit)) in [("x", "m"), ("y", "m"), ("theta", "rad")]
        .iter()
        .enumerate()
    {
        println!(
            "| {axis} | {:.3e} {unit} | {:.3e} {unit} | {:.3e} {unit} |",
            rms[i], max[i], last[i]
        );
    }
    let stem = figure_stem(&args.out);
    let dir = stem
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = stem.file_name().expect("a file name").to_string_lossy();
    let written =
        mecanum_plot::model_error_figure(dir, &name, error, &args.torques.display().to_string())
            .map_err(|e| CliError::Failed(e.to_string()))?;
    for stem in written {
        eprintln!("wrote {}", with_suffix(&stem, "png").display());
    }
    Ok(())
}
