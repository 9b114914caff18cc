//! `mecanum identify`: the robot's mass, inertias and wheel friction fitted
//! to its logs (`mecanum_sim::studies::identify`, docs/model.md §15), written
//! as a scenario that extends the base one.

use std::path::{Component, Path, PathBuf};

use mecanum_plot::identify_figures::identify_figure;
use mecanum_plot::names::IDENTIFY_MOTION;
use mecanum_sim::Scenario;
use mecanum_sim::files::motion_log::MotionLog;
use mecanum_sim::files::output_plan::{Existing, OutputPlan};
use mecanum_sim::files::writers::{write_atomic, write_json};
use mecanum_sim::studies::identify::equations::Balance;
use mecanum_sim::studies::identify::parameter::{parse_bound, parse_fixed, parse_prior};
use mecanum_sim::studies::identify::{FrictionForm, Identification, IdentifyOptions, identify};

use crate::error::CliError;

/// Arguments of `mecanum identify`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Logs: trace CSVs (columns t, tau1..tau4, x, y, theta; w1..w4 where
    /// the wheel speeds were logged) or MCAP robot logs (`.mcap`), each
    /// evenly sampled.
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// The base scenario: its geometry, and the values a fit starts from and
    /// compares with. `identified.toml` extends it.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Hold a parameter: `name=value`, or `name` for the base scenario's value
    /// (mass, yaw_inertia, wheel_inertia, friction1..friction4,
    /// friction_amplitude1..4). Repeat or separate by commas.
    #[arg(long, value_delimiter = ',')]
    pub fix: Vec<String>,
    /// Bound a fitted parameter: `name=low..high` (an end may be left out).
    #[arg(long, value_delimiter = ',')]
    pub bound: Vec<String>,
    /// What is known of a fitted parameter before the log:
    /// `name=mean+-half_width`, a Gaussian with that 95 % half-width (as the
    /// intervals are reported), combined with what the log says.
    #[arg(long, value_delimiter = ',')]
    pub prior: Vec<String>,
    /// The friction's form: `constant` (one D_i per wheel), or `varying`
    /// (also the amplitudes of the base scenario's D(t), at its frequencies
    /// and phases; the log's time must be the scenario's).
    #[arg(long, default_value = "constant")]
    pub friction: String,
    /// The smoothing differentiator's window, s (default: chosen among
    /// 0.02, 0.05, 0.1, 0.2 and 0.5 s as the one whose estimates are the
    /// most precise and the least biased by the log's noise).
    #[arg(long)]
    pub window: Option<f64>,
    /// The balance fitted: `wheels` (needs wheel speeds) or `chassis`
    /// (default: wheels when every log has wheel speeds).
    #[arg(long)]
    pub balance: Option<String>,
    /// Keep the least-squares fit of poses as it is (default: refined by
    /// output error, the model's simulated poses fitted to the logged ones).
    #[arg(long)]
    pub no_refine: bool,
    /// Replace the files an earlier command wrote in --out.
    #[arg(long)]
    pub force: bool,
}

/// The largest MCAP log read, bytes.
const MCAP_LIMIT: u64 = 2_000_000_000;

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let input = |m: String| CliError::Input(m);
    let mut options = IdentifyOptions::default();
    for text in &args.fix {
        options
            .fixed
            .push(parse_fixed(text).map_err(|e| input(format!("--fix: {e}")))?);
    }
    for text in &args.bound {
        options
            .bounds
            .push(parse_bound(text).map_err(|e| input(format!("--bound: {e}")))?);
    }
    for text in &args.prior {
        options
            .priors
            .push(parse_prior(text).map_err(|e| input(format!("--prior: {e}")))?);
    }
    options.friction = match args.friction.as_str() {
        "constant" => FrictionForm::Constant,
        "varying" => FrictionForm::Varying,
        other => {
            return Err(input(format!(
                "--friction {other:?}: expected `constant` or `varying`"
            )));
        }
    };
    options.balance = match args.balance.as_deref() {
        None => None,
        Some("wheels") => Some(Balance::Wheels),
        Some("chassis") => Some(Balance::Chassis),
        Some(other) => {
            return Err(input(format!(
                "--balance {other:?}: expected `wheels` or `chassis`"
            )));
        }
    };
    if let Some(w) = args.window {
        if !(w.is_finite() && w > 0.0) {
            return Err(input(format!(
                "--window {w}: must be a finite number of seconds > 0"
            )));
        }
    }
    options.window = args.window;
    options.no_refine = args.no_refine;
    let scenario = Scenario::load(&args.scenario)?;
    options.plant = scenario.plant.model;
    for log in &args.logs {
        super::check_regular_file(log, "LOG")?;
    }
    let mut plan = OutputPlan::new(&args.out);
    plan.file("identified.toml", "the identified scenario")?;
    plan.file("identify.json", "the fit")?;
    plan.file("identify.md", "the fit's report")?;
    plan.figure(IDENTIFY_MOTION, "of the logged and predicted motion")?;
    plan.scenario(&args.scenario, &scenario);
    for log in &args.logs {
        plan.input(log);
    }
    // Everything is read and fitted before the directory is taken: a bad
    // log or a fit that fails writes nothing.
    let logs: Vec<MotionLog> = args
        .logs
        .iter()
        .map(|path| MotionLog::read(path, MCAP_LIMIT))
        .collect::<Result<_, _>>()
        .map_err(|e| input(e.to_string()))?;
    let (fit, motions) = identify(&logs, &scenario.robot, &scenario.friction, &options)
        .map_err(|e| input(e.to_string()))?;
    let _outputs = plan.take(args.force, Existing::Refuse)?;
    let failed = |e: &dyn std::fmt::Display| CliError::Failed(e.to_string());
    let extends = relative_to(&args.scenario, &args.out);
    write_atomic(
        &args.out.join("identified.toml"),
        identified_toml(&fit, &scenario, &extends, &args.logs).as_bytes(),
    )
    .map_err(|e| failed(&e))?;
    write_json(&args.out.join("identify.json"), &fit).map_err(|e| failed(&e))?;
    write_atomic(
        &args.out.join("identify.md"),
        identify_markdown(&fit).as_bytes(),
    )
    .map_err(|e| failed(&e))?;
    identify_figure(&args.out, IDENTIFY_MOTION, &motions[0], &fit).map_err(|e| failed(&e))?;
    print!("{}", summary(&fit));
    for note in &fit.notes {
        eprintln!("note: {note}");
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

/// `base` as `identified.toml` in `dir` names it: relative where both
/// resolve, absolute otherwise.
fn relative_to(base: &Path, dir: &Path) -> String {
    let (Ok(base), Ok(dir)) = (std::fs::canonicalize(base), std::fs::canonicalize(dir)) else {
        return base.display().to_string();
    };
    let (b, d): (Vec<Component>, Vec<Component>) =
        (base.components().collect(), dir.components().collect());
    let common = b.iter().zip(&d).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..d.len() {
        out.push("..");
    }
    for c in &b[common..] {
        out.push(c.as_os_str());
    }
    out.display().to_string().replace('\\', "/")
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// The scenario that extends the base with the fitted `[robot]` and `[friction]`.
fn identified_toml(
    fit: &Identification,
    base: &Scenario,
    extends: &str,
    logs: &[PathBuf],
) -> String {
    let number = |v: f64| format!("{v:.6e}").parse::<f64>().map_or(v, |x| x);
    let list = |v: [f64; 4]| {
        let items: Vec<String> = v.iter().map(|x| number(*x).to_string()).collect();
        format!("[{}]", items.join(", "))
    };
    let names: Vec<String> = logs.iter().map(|l| l.display().to_string()).collect();
    let mut out = String::new();
    out.push_str(&format!(
        "# Identified by `mecanum identify` from {} (docs/model.md §15):\n# {} balance, window {} s. The values below replace the base scenario's;\n# identify.md gives each with its 95 % interval.\n",
        names.join(", "),
        match fit.balance {
            Balance::Wheels => "the wheels'",
            Balance::Chassis => "the chassis'",
        },
        fit.window.span
    ));
    out.push_str(&format!("extends = {}\n\n", toml_string(extends)));
    out.push_str(&format!(
        "name = {}\n",
        toml_string(&format!("{}-identified", base.name))
    ));
    out.push_str(&format!(
        "description = {}\n\n",
        toml_string(&format!(
            "{} with the robot identified from its logs",
            base.name
        ))
    ));
    let held = |name: &str| {
        fit.estimates
            .iter()
            .find(|e| e.parameter.name() == name)
            .and_then(|e| e.held.clone())
            .map_or(String::new(), |why| format!("   # held: {why}"))
    };
    out.push_str("[robot]\n");
    out.push_str(&format!(
        "mass = {}{}\n",
        number(fit.robot.mass),
        held("mass")
    ));
    out.push_str(&format!(
        "yaw_inertia = {}{}\n",
        number(fit.robot.yaw_inertia),
        held("yaw_inertia")
    ));
    out.push_str(&format!(
        "wheel_inertia = {}{}\n\n",
        number(fit.robot.wheel_inertia),
        held("wheel_inertia")
    ));
    out.push_str("[friction]\n");
    out.push_str(&format!("base = {}\n", list(fit.friction.base)));
    out.push_str(&format!("amplitude = {}\n", list(fit.friction.amplitude)));
    if base.mismatch != Default::default() {
        out.push_str(
            "\n[mismatch]                # the identified model is the plant: nothing scaled\nmass = 1.0\nyaw_inertia = 1.0\nwheel_inertia = 1.0\nfriction = 1.0\n",
        );
    }
    if !base.plant.model.is_analytic() {
        out.push_str(&format!(
            "\n# The base runs the {} plant, which this file keeps: `replay`, `tune` and\n# `check` read the model above; a run of this file builds that plant from it.\n",
            base.plant.model.name()
        ));
    }
    out
}

fn interval(value: f64, half: Option<f64>) -> String {
    match half {
        Some(h) => format!("{value:.5} +- {h:.5}"),
        None => format!("{value:.5}"),
    }
}

/// An enum's name as `identify.json` writes it (`wheels`, `wheel-space`).
fn name_in_json(value: serde_json::Result<serde_json::Value>) -> String {
    value
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// `identify.md`.
fn identify_markdown(fit: &Identification) -> String {
    let mut out = String::from("# Identification\n\n");
    out.push_str(&format!(
        "Balance fitted: {}; chassis model: {}; friction: {}; smoothing window {} s (squared Hann kernel) ({}).\n\n",
        name_in_json(serde_json::to_value(fit.balance)),
        name_in_json(serde_json::to_value(fit.model)),
        name_in_json(serde_json::to_value(fit.friction_form)),
        fit.window.span,
        if fit.window.given {
            "given"
        } else {
            "the candidate with the least imprecision plus noise share"
        }
    ));
    out.push_str(
        "| parameter | identified (95 % interval) | base | unit | note |\n|---|---|---|---|---|\n",
    );
    for e in &fit.estimates {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            e.parameter,
            interval(e.value, e.half_width),
            e.base,
            e.unit,
            match (&e.held, &e.prior) {
                (Some(why), _) => why.clone(),
                (None, Some(prior)) => format!("with the prior {prior}"),
                (None, None) => String::new(),
            }
        ));
    }
    let eff = &fit.effective;
    out.push_str(&format!(
        "| m + 4 I_M/r^2 | {} | {:.5} | kg | what the chassis moves with |\n| Iz + 4 I_M L^2/r^2 | {} | {:.5} | kg m^2 | what the chassis turns with |\n\n",
        interval(eff.translation.value, Some(eff.translation.half_width)),
        eff.translation.base,
        interval(eff.rotation.value, Some(eff.rotation.half_width)),
        eff.rotation.base
    ));
    out.push_str(
        "## Residuals\n\n| equation | residual RMS | torque side RMS | unit |\n|---|---|---|---|\n",
    );
    for r in &fit.residuals {
        out.push_str(&format!(
            "| {} | {:.4} | {:.4} | {} |\n",
            r.group, r.rms, r.torque_rms, r.unit
        ));
    }
    out.push_str(&format!(
        "\nUnexplained share of the weighted torques: {:.3e}; conditioning (smallest over largest singular value, columns scaled): {:.3e}.\n\n",
        fit.unexplained, fit.conditioning
    ));
    out.push_str("Windows tried: the one chosen makes imprecision plus noise share least (imprecision: the geometric mean of the relative 95 % half-widths of the effective inertias, a free I_M and each friction; noise share: the largest share of a filtered acceleration's variance that is the log's own noise, which biases least squares towards zero by about as much):\n\n| window (s) | unexplained | imprecision | noise share |\n|---|---|---|---|\n");
    for c in &fit.window.candidates {
        out.push_str(&format!(
            "| {} | {:.3e} | {:.3e} | {:.3e} |\n",
            c.span, c.unexplained, c.imprecision, c.noise_share
        ));
    }
    out.push_str("\n## Excitation\n\n| log | samples | step (s) | duration (s) | peak speed (m/s) | peak turn rate (rad/s) | heading range (rad) | null-space share | torque RMS (N m) |\n|---|---|---|---|---|---|---|---|---|\n");
    for l in &fit.logs {
        out.push_str(&format!(
            "| {} | {} | {} | {:.2} | {:.3} | {:.3} | {:.3} | {} | {:.2}, {:.2}, {:.2}, {:.2} |\n",
            l.file,
            l.samples,
            l.step,
            l.duration,
            l.peak_speed,
            l.peak_turn_rate,
            l.heading_range,
            l.null_space_share
                .map_or("(no wheel speeds)".to_string(), |s| format!(
                    "{:.2} %",
                    100.0 * s
                )),
            l.torque_rms[0],
            l.torque_rms[1],
            l.torque_rms[2],
            l.torque_rms[3]
        ));
    }
    let p = &fit.prediction;
    out.push_str(&format!(
        "\n## Predicted motion\n\nEach model driven by the logged torques, restarted from the logged state every {} s; pose error RMS:\n\n| model | x (mm) | y (mm) | theta (mrad) |\n|---|---|---|---|\n| base | {:.2} | {:.2} | {:.2} |\n| identified | {:.2} | {:.2} | {:.2} |\n\n![logged against predicted motion]({}.png)\n",
        p.segment,
        1e3 * p.base.rms[0],
        1e3 * p.base.rms[1],
        1e3 * p.base.rms[2],
        1e3 * p.identified.rms[0],
        1e3 * p.identified.rms[1],
        1e3 * p.identified.rms[2],
        IDENTIFY_MOTION
    ));
    if !fit.notes.is_empty() {
        out.push_str("\n## Notes\n\n");
        for n in &fit.notes {
            out.push_str(&format!("- {n}\n"));
        }
    }
    out
}

/// The terminal's summary.
fn summary(fit: &Identification) -> String {
    let mut out = String::new();
    for e in &fit.estimates {
        out.push_str(&format!(
            "{:<20} {:<28} {}{}\n",
            e.parameter.name(),
            interval(e.value, e.half_width),
            e.unit,
            match (&e.held, &e.prior) {
                (Some(_), _) => " (held)".to_string(),
                (None, Some(prior)) => format!(" (prior {prior})"),
                (None, None) => String::new(),
            }
        ));
    }
    out.push_str(&format!(
        "{:<20} {:<28} kg\n{:<20} {:<28} kg m^2\n",
        "m + 4 I_M/r^2",
        interval(
            fit.effective.translation.value,
            Some(fit.effective.translation.half_width)
        ),
        "Iz + 4 I_M L^2/r^2",
        interval(
            fit.effective.rotation.value,
            Some(fit.effective.rotation.half_width)
        ),
    ));
    out.push_str(&format!(
        "pose error over {} s segments: base {:.1}/{:.1} mm, {:.1} mrad -> identified {:.1}/{:.1} mm, {:.1} mrad\n",
        fit.prediction.segment,
        1e3 * fit.prediction.base.rms[0],
        1e3 * fit.prediction.base.rms[1],
        1e3 * fit.prediction.base.rms[2],
        1e3 * fit.prediction.identified.rms[0],
        1e3 * fit.prediction.identified.rms[1],
        1e3 * fit.prediction.identified.rms[2],
    ));
    out
}
