//! `mecanum animate`: trace CSVs as an animated GIF of the robot seen from
//! above, the drawing of the browser page (`mecanum_plot::animation`), for
//! a slide or a README.

use std::path::{Path, PathBuf};

use mecanum_plot::animation::{
    AnimatedRun, AnimationSettings, MAX_FRAMES, animation_gif, frame_count, traces_end,
};
use mecanum_sim::files::trace_csv::{DRAWN_COLUMNS, TraceTable};
use mecanum_sim::files::writers::write_atomic;
use mecanum_sim::{ControllerId, Scenario};
use plotters::style::RGBColor;

use crate::error::CliError;
use mecanum_sim::files::output_plan::{Inputs, check_output_file};

/// Arguments of `mecanum animate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Trace CSVs (of `run`, `compare`, the Python package or the page),
    /// drawn together; a file named `<scenario>-<controller>.csv` takes the
    /// controller's colour.
    #[arg(required = true)]
    pub traces: Vec<PathBuf>,
    /// The GIF to write.
    #[arg(long, default_value = "robot.gif")]
    pub out: PathBuf,
    /// The scenario the traces ran, for the chassis, the wheels and the
    /// torque limit (default: the paper's scenario A).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Frames per second.
    #[arg(long, default_value_t = 12.0)]
    pub fps: f64,
    /// Simulated seconds per second of the GIF.
    #[arg(long, default_value_t = 2.0)]
    pub speed: f64,
    /// Start of the span drawn, s.
    #[arg(long, default_value_t = 0.0)]
    pub from: f64,
    /// End of the span drawn, s (default: the traces' end).
    #[arg(long)]
    pub to: Option<f64>,
    /// Frame width, pixels.
    #[arg(long, default_value_t = 720)]
    pub width: u32,
    /// Frame height, pixels.
    #[arg(long, default_value_t = 440)]
    pub height: u32,
    /// Overwrite the GIF if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Colours of traces whose file names name no controller.
const OTHER_COLORS: [RGBColor; 3] = [
    RGBColor(0, 0, 0),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let bad = |m: String| Err(CliError::Input(m));
    if !args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"))
    {
        return bad(format!(
            "--out {}: the animation is a GIF; name a .gif file",
            args.out.display()
        ));
    }
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 50.0) {
        return bad(format!(
            "--fps {}: give frames per second in (0, 50]",
            args.fps
        ));
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return bad(format!(
            "--speed {}: must be a finite number > 0",
            args.speed
        ));
    }
    for (flag, v) in [("--width", args.width), ("--height", args.height)] {
        if !(200..=2000).contains(&v) {
            return bad(format!("{flag} {v}: give 200 to 2000 pixels"));
        }
    }
    let scenario_path = args
        .scenario
        .clone()
        .unwrap_or_else(|| super::shipped_scenario("paper-nominal.toml"));
    // Every file read (the traces, the scenario and what it reads) is
    // checked against the GIF before anything is drawn.
    let mut given = args.traces.clone();
    given.push(scenario_path.clone());
    let scenario = Scenario::load(&scenario_path)?;
    given.extend(scenario.files_read().into_iter().map(Path::to_path_buf));
    check_output_file(
        &args.out,
        "the animation",
        &Inputs::resolve(&given),
        args.force,
    )?;
    let mut tables = Vec::with_capacity(args.traces.len());
    for path in &args.traces {
        tables.push(TraceTable::read(path, &DRAWN_COLUMNS)?);
    }
    let mut others = OTHER_COLORS.iter().cycle();
    let runs: Vec<AnimatedRun<'_>> = args
        .traces
        .iter()
        .zip(&tables)
        .map(|(path, trace)| {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().trim_end_matches(".partial").to_string())
                .unwrap_or_default();
            let color = ControllerId::of_trace_stem(&stem)
                .map(mecanum_plot::figures::controller_color)
                .unwrap_or_else(|| *others.next().expect("cycles"));
            AnimatedRun {
                label: stem,
                color,
                trace,
            }
        })
        .collect();
    let end = traces_end(&runs);
    let to = args.to.unwrap_or(end);
    if !(args.from.is_finite() && to.is_finite() && args.from < to) {
        return bad(format!(
            "--from {} --to {}: give a span with from < to{}",
            brief(args.from),
            brief(to),
            if args.to.is_none() {
                format!(" (the traces end at t = {} s)", brief(end))
            } else {
                String::new()
            }
        ));
    }
    let robot = scenario.robot;
    let settings = AnimationSettings {
        width: args.width,
        height: args.height,
        fps: args.fps,
        speed: args.speed,
        from: args.from,
        to,
        geometry: [robot.half_length, robot.half_width, robot.wheel_radius],
        torque_limit: scenario.actuator.torque_limit,
    };
    // A float: a tiny --speed or a huge span is a count to refuse, never a wrapped integer.
    let frames = frame_count(&settings, end);
    if !(frames >= 1.0 && frames <= MAX_FRAMES as f64) {
        return bad(format!(
            "{} frames ({} s at {}x, {} frames/s); an animation takes 1 to {MAX_FRAMES}: raise --speed or shorten --from/--to",
            brief(frames),
            brief(to.min(end) - args.from),
            brief(args.speed),
            args.fps
        ));
    }
    let frames = frames as usize;
    let bytes =
        animation_gif(&runs, &settings, &args.out).map_err(|e| CliError::Failed(e.to_string()))?;
    write_atomic(&args.out, &bytes).map_err(|e| CliError::Failed(e.to_string()))?;
    println!(
        "wrote {} ({frames} frames, {:.1} s at {} frames/s, {} kB)",
        args.out.display(),
        frames as f64 / args.fps,
        args.fps,
        bytes.len() / 1000
    );
    Ok(())
}

/// A number for a message: as written when short, else in three significant digits.
fn brief(x: f64) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:.3e}")
    }
}
