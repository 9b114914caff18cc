//! `mecanum check`: validates a scenario without running it and prints what
//! the theory says about its gains (see `mecanum_sim::studies::theory` for the
//! formulas and the quantities the paper leaves open).

use std::path::PathBuf;

use mecanum_control::error::Num;
use mecanum_control::nalgebra::Matrix2;
use mecanum_control::{FxafcParameters, Fxeso, LinearEso, Observer, StsmcParameters};
use mecanum_sim::simulation::scenario::{ControllerSet, Scenario};
use mecanum_sim::studies::feasibility::{Feasibility, feasibility};
use mecanum_sim::studies::theory::{
    companion_poles, fixed_time_bound, lyapunov_rates, observer_bound, symmetric_extremes,
};

use super::changes::ScenarioChanges;
use crate::error::CliError;

/// Arguments of `mecanum check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Changes to the scenario, as `run` applies them.
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// `p` of Lemma 1, 0 < p < 1 (not fixed by the paper).
    #[arg(long, default_value_t = 0.5)]
    pub p: f64,
    /// `phi` of Lemma 1, 0 < phi < 1 (not fixed by the paper).
    #[arg(long, default_value_t = 0.5)]
    pub phi: f64,
    /// Override `alpha` of Lemma 1 (default: from the gains, proof of Theorem 1).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Override `beta` of Lemma 1 (default: from the gains).
    #[arg(long)]
    pub beta: Option<f64>,
    /// `Q1` of Lemma 5 as `q11,q12,q22` (default: identity).
    #[arg(long)]
    pub q1: Option<String>,
    /// `Q2` of Lemma 5 as `q11,q12,q22` (default: identity).
    #[arg(long)]
    pub q2: Option<String>,
    /// `varpi` of Lemma 5 (not defined in the paper; default: lambda_min(Omega_2)).
    #[arg(long)]
    pub varpi: Option<f64>,
    /// Accept a run of more than 1e8 steps, as `run --allow-long` does.
    #[arg(long)]
    pub allow_long: bool,
    /// Accept a trace file of more than 2 GB, as `run --allow-large` does.
    #[arg(long)]
    pub allow_large: bool,
    /// Also draw the noise figure (`<scenario>-noise-gain`, PNG and SVG)
    /// into this directory: how one noise sample moves each controller's
    /// torques over the next samples.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With `--out`: replace what an earlier command wrote there.
    #[arg(long)]
    pub force: bool,
}

fn open_unit(name: &str, v: f64) -> Result<f64, CliError> {
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(CliError::Input(format!("--{name} {v}: must be in (0, 1)")))
    }
}

fn positive(name: &str, v: Option<f64>) -> Result<Option<f64>, CliError> {
    match v {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(CliError::Input(format!(
            "--{name} {v}: must be a finite number > 0"
        ))),
        other => Ok(other),
    }
}

fn weight(name: &str, text: &Option<String>) -> Result<Matrix2<f64>, CliError> {
    let Some(text) = text else {
        return Ok(Matrix2::identity());
    };
    let bad = || {
        CliError::Input(format!(
            "--{name} {text:?}: give q11,q12,q22 of a symmetric positive definite matrix, e.g. 1,0,1"
        ))
    };
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    let [a, b, c] = v[..] else { return Err(bad()) };
    let m = Matrix2::new(a, b, b, c);
    if !(m.iter().all(|x| x.is_finite()) && symmetric_extremes(&m).0 > 0.0) {
        return Err(bad());
    }
    Ok(m)
}

fn poles(g1: f64, g2: f64) -> String {
    companion_poles(g1, g2)
        .iter()
        .map(|(re, im)| {
            if *im == 0.0 {
                format!("{re:.4}")
            } else {
                format!(
                    "{re:.4} {} {:.4}i",
                    if *im < 0.0 { "-" } else { "+" },
                    im.abs()
                )
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let p = open_unit("p", args.p)?;
    let phi = open_unit("phi", args.phi)?;
    let alpha_override = positive("alpha", args.alpha)?;
    let beta_override = positive("beta", args.beta)?;
    let varpi = positive("varpi", args.varpi)?;
    let q1 = weight("q1", &args.q1)?;
    let q2 = weight("q2", &args.q2)?;
    let scenario = args.changes.load(&args.scenario)?;
    // What `run` would refuse beyond the file itself.
    let settings = mecanum_sim::RunSettings::from_scenario(&scenario);
    let what = args.scenario.display().to_string();
    super::check_step_count(&what, &settings, args.allow_long)?;
    super::check_trace_files(&what, [&settings], args.allow_large)?;
    // The figure's directory is checked and taken before any work.
    let taken = match &args.out {
        Some(dir) => Some(super::noise_report::take_noise_figure(
            &args.scenario,
            &scenario,
            dir,
            args.force,
        )?),
        None => None,
    };
    let trace_bytes = settings.trace_rows() as f64
        * mecanum_sim::simulation::runner::settings::TRACE_FILE_ROW_BYTES as f64;
    let mut out = format!(
        "# `mecanum check {}`\n\n## The file is valid\n\nEvery value passes the checks that `run` applies. The run takes {} steps and writes a trace of {} rows, about {} per controller. Scenario `{}`: plant `{}`, dt = {} s, t_end = {} s, steady state from {} s, {}, {}.\n\n## What the theory says about these gains\n\nBounds and conditions from the paper's lemmas. They do not make the file invalid: a condition that does not hold means the paper's proof does not cover these gains, not that the run fails.\n",
        args.scenario.display(),
        settings.steps(),
        settings.trace_rows(),
        mecanum_sim::simulation::runner::settings::size_words(trace_bytes),
        scenario.name,
        scenario.plant.model.name(),
        scenario.simulation.dt,
        scenario.simulation.t_end,
        Num(scenario.simulation.steady_state_from),
        match scenario.simulation.detail_window {
            Some([a, b]) => format!("every step recorded in [{}, {}] s", Num(a), Num(b)),
            None => "no detail window".into(),
        },
        match &scenario.sampling {
            Some(s) => format!("sampled at {} Hz", s.rate),
            None => "continuous mode".into(),
        }
    );
    let lemmas = Lemmas {
        p,
        phi,
        alpha: alpha_override,
        beta: beta_override,
        varpi,
        q1,
        q2,
    };
    for spec in scenario.controllers.iter() {
        let id = spec.id();
        let heading = format!("\n### {} (`[{}.{id}]`)\n\n", id.label(), ControllerSet::KEY);
        out.push_str(&heading);
        // The theory `check` knows, by family; a controller of another
        // family is listed with nothing to check.
        if let Some(s) = spec.parameters::<FxafcParameters>() {
            out.push_str(&fxafc_report(&scenario, s, &lemmas));
        } else if let Some(s) = spec.parameters::<StsmcParameters>() {
            out.push_str(&observer_poles(&s.observer));
        } else {
            out.push_str("No theory to check for this controller.\n");
        }
    }
    out.push_str(&feasibility_report(&scenario));
    out.push_str(&super::noise_report::noise_report(&scenario));
    if let (Some(dir), Some(taken)) = (&args.out, &taken) {
        let figure = super::noise_report::noise_figure(&scenario, dir, taken)?;
        out.push_str(&format!(
            "\nThe noise figure: {}.png and .svg.\n",
            figure.display()
        ));
    }
    out.push_str("\nQuantities the paper leaves open and what `check` assumes: p and phi of Lemma 1 (default 1/2), sigma_i (its lower bound 1/eta0), varpi of Lemma 5 (lambda_min(Omega2)), Q1 = Q2 = I, and the first Lyapunov equation read in the standard form.\n");
    print!("{}", readable_numbers(&out));
    Ok(())
}

/// The quantities of Lemmas 1 and 5 that the paper leaves open, as chosen on the command line.
struct Lemmas {
    p: f64,
    phi: f64,
    alpha: Option<f64>,
    beta: Option<f64>,
    varpi: Option<f64>,
    q1: Matrix2<f64>,
    q2: Matrix2<f64>,
}

/// FXAFC-G / FXAFC: the funnel at t = 0, the observer and the Lemma 1 bound.
fn fxafc_report(scenario: &Scenario, s: &FxafcParameters, lemmas: &Lemmas) -> String {
    let mut out = String::new();
    let (pose, _) = scenario.initial_state();
    let r0 = mecanum_control::Reference::sample(&scenario.reference, 0.0);
    let g = &s.gains;
    let q = g.power.q();
    let sigma = match &s.funnel {
        Some(f) => {
            out.push_str("Funnel at t = 0 (must hold strictly on every axis):\n\n| axis | abs e(0) | eta(0) | margin |\n|---|---|---|---|\n");
            for (i, axis) in ["x", "y", "theta"].iter().enumerate() {
                let e = (pose[i] - r0.pose[i]).abs();
                out.push_str(&format!("| {axis} | {e} | {} | {} |\n", f.eta0, f.eta0 - e));
            }
            out.push('\n');
            [1.0 / f.eta0; 3]
        }
        None => [1.0; 3],
    };
    match &s.observer {
        Observer::FixedTime(o) => out.push_str(&fxeso_report(o, lemmas)),
        Observer::Linear(LinearEso { beta1, beta2 }) => out.push_str(&format!(
            "Linear ESO: poles {} (Lemma 5 is for the FXESO only).\n\n",
            poles(*beta1, *beta2)
        )),
    }
    let (alpha, beta) = lyapunov_rates(
        g.a_position,
        g.b_position,
        g.a_velocity,
        g.b_velocity,
        g.gamma_f,
        g.kappa_f,
        g.lambda_f,
        sigma,
        q,
    );
    let alpha_given = lemmas.alpha.is_some();
    let beta_given = lemmas.beta.is_some();
    let alpha = lemmas.alpha.unwrap_or(alpha);
    let beta = lemmas.beta.unwrap_or(beta);
    let (p, phi) = (lemmas.p, lemmas.phi);
    if alpha > 0.0 && beta > 0.0 && q > 1.0 {
        out.push_str(&format!(
            "Lemma 1 / (47): q = {q:.4} (2q - 1 = {}/{}), sigma >= {:.4} (1/eta0; 1 without a funnel), alpha = {alpha:.5}{}, beta = {beta:.5}{}, p = {p}, phi = {phi}.\n**Tracking fixed-time bound T <= {:.3} s.**\n",
            g.power.numerator,
            g.power.denominator,
            sigma[0],
            if alpha_given { " (given)" } else { "" },
            if beta_given { " (given)" } else { "" },
            fixed_time_bound(alpha, beta, p, q, phi)
        ));
    } else {
        out.push_str(&format!(
            "Lemma 1 / (47) gives no bound: alpha = {alpha:.5}, beta = {beta:.5} must be > 0 (alpha needs 2 a_j > 1 and gamma_f > 0; beta needs kappa_f > 0).\n"
        ));
    }
    out
}

/// The FXESO's error matrices and the Lemma 5 bound.
fn fxeso_report(o: &Fxeso, lemmas: &Lemmas) -> String {
    let Fxeso {
        k_x,
        h_x,
        k_d,
        h_d,
        mu1,
        nu1,
        ..
    } = *o;
    let (q1, q2, varpi) = (&lemmas.q1, &lemmas.q2, lemmas.varpi);
    let mut out = format!(
        "FXESO (33): P1 = [[-{k_x}, 1], [-{k_d}, 0]] eigenvalues {}; P2 = [[-{h_x}, 1], [-{h_d}, 0]] eigenvalues {} (Hurwitz).\n\n",
        poles(k_x, k_d),
        poles(h_x, h_d)
    );
    match observer_bound([k_x, k_d, h_x, h_d], mu1, nu1, q1, q2, varpi) {
        Some(b) => out.push_str(&format!(
            "Lemma 5 (Q1 = {q1:?}, Q2 = {q2:?}, standard Lyapunov form P^T O + O P = -Q): Omega1 = [[{:.5}, {:.5}], [{:.5}, {:.5}]], Omega2 = [[{:.5}, {:.5}], [{:.5}, {:.5}]], gamma1 = {:.5}, gamma2 = {:.5}, theta = 1 - mu1 = {:.3}, s = nu1 - 1 = {:.3}, varpi = {:.5}{}; condition s <= lambda_min(Omega2): {}.\n**Observer fixed-time bound T_b <= {:.4} s.**\n\n",
            b.omega1[(0, 0)], b.omega1[(0, 1)], b.omega1[(1, 0)], b.omega1[(1, 1)],
            b.omega2[(0, 0)], b.omega2[(0, 1)], b.omega2[(1, 0)], b.omega2[(1, 1)],
            b.gamma1, b.gamma2, b.theta, b.varsigma, b.varpi,
            if varpi.is_none() { " (assumed lambda_min(Omega2))" } else { " (given)" },
            if b.condition_holds { "holds" } else { "**does not hold**" },
            b.settling_time
        )),
        None => out.push_str("Lemma 5: no bound for these gains and weights: a Lyapunov equation is singular, or its solution overflows (weights or gains far out of range).\n\n"),
    }
    out
}

/// The observer's error-dynamics poles, one line.
fn observer_poles(o: &Observer) -> String {
    match o {
        Observer::Linear(LinearEso { beta1, beta2 }) => {
            format!("Linear ESO: poles {}.\n", poles(*beta1, *beta2))
        }
        Observer::FixedTime(f) => format!(
            "FXESO: P1 eigenvalues {}, P2 eigenvalues {}.\n",
            poles(f.k_x, f.k_d),
            poles(f.h_x, f.h_d)
        ),
    }
}

/// The sufficient condition of `mecanum_sim::studies::feasibility` for the scoring
/// (prescribed) funnel: the margin per axis and a warning where it is tight.
fn feasibility_report(scenario: &Scenario) -> String {
    let funnel = scenario.scoring_funnel();
    let heading =
        "\n## Can the prescribed funnel be followed under the torque limit and the grip?\n\n";
    let f = match feasibility(scenario, &funnel) {
        Ok(f) => f,
        Err(not_shown) => return format!("{heading}**warning:** {not_shown}.\n"),
    };
    let limit = f.torque_limit;
    let mut out = format!(
        "{heading}A sufficient condition (docs/model.md §12): each axis catches up with the reference bang-coast-bang (acceleration a, the error rate capped at the least v_c that keeps it inside {:.0} % of the funnel eta = ({} - {}) e^(-{} t) + {}; of 25 accelerations, the one with the best torque margin); the wheel torques of that motion (heading included) follow from the design model and the input map (17), with the scenario's friction, disturbance and [mismatch]. A positive margin means a motion inside the funnel exists that the drives (limit {limit} N m) can produce; a negative one means the condition does not show it (it is sufficient, not necessary).\n\n| axis | catch-up acceleration a | speed cap v_c | caught up at (s) | torque margin, this axis catching up (N m) | at t (s) | |\n|---|---|---|---|---|---|---|\n",
        100.0 * mecanum_sim::studies::feasibility::WITNESS_SHARE,
        funnel.eta0,
        funnel.eta_inf,
        funnel.decay_rate,
        funnel.eta_inf,
    );
    if !scenario.plant.model.is_analytic() {
        out.insert_str(
            out.find("\n\n| axis").unwrap_or(out.len()),
            " On the MuJoCo plant this is the model's answer, not the floor's: the rollers, the grip and the soft contact are not in it (docs/mujoco.md).",
        );
    }
    for (i, (axis, unit)) in [("x", "m/s"), ("y", "m/s"), ("theta", "rad/s")]
        .iter()
        .enumerate()
    {
        let a = &f.axes[i];
        out.push_str(&format!(
            "| {axis} | {:.4} {unit}^2 | {:.4} {unit} | {:.2} | {:.3} | {:.2} | {} |\n",
            a.authority,
            a.speed_cap,
            a.caught_up_at,
            a.torque_margin,
            a.tightest_at,
            if a.torque_margin <= 0.0 {
                "**not shown feasible**"
            } else if f.is_tight(i) {
                "**tight**"
            } else {
                "ok"
            }
        ));
    }
    out.push_str(&format!(
        "\nAll axes catching up together: margin {:.3} N m (tightest at t = {:.2} s, wheel {}); following the reference alone: margin {:.3} N m.\n",
        f.torque_margin, f.tightest_at, f.tightest_wheel, f.reference_margin
    ));
    out.push_str(&format!(
        "\nGrip (docs/model.md §14): the least floor force each wheel must transmit for the motion, sqrt(2) |f_i| with f = J^T R^T (m xddot, m yddot, Iz thetaddot) / r, against mu m g / 4 with mu = {} (plant.floor_friction). The witness asks for at most {:.3} of it, the reference alone {:.3}: {} (The torque pattern that asks this least of the floor has a torque margin of {:.3} N m. The design model's own torques (17), what a controller commands, differ from it in the wheels' null space: on wheels that roll they ask {:.3} of the floor's limit along the witness and {:.3} along the reference alone, the null-space part of the wheels' unequal friction included; `[actuator] null_space_friction` lets the drives supply that part, docs/model.md §14.)\n",
        f.floor_friction,
        f.grip.peak_traction,
        f.reference_grip.peak_traction,
        if f.grip.peak_traction < 1.0 {
            "the floor can carry the witness's motion."
        } else {
            "**the floor cannot carry the witness's motion**: above 1, a real robot's wheels would slip."
        },
        f.grip.torque_margin,
        f.grip.design_peak_traction,
        f.reference_grip.design_peak_traction,
    ));
    for line in feasibility_warnings(&f) {
        out.push_str(&format!("\n**warning:** {line}\n"));
    }
    out
}

/// The warnings of a feasibility check, one line each (empty if it holds
/// with room on every axis).
pub fn feasibility_warnings(f: &Feasibility) -> Vec<String> {
    let names = ["x", "y", "theta"];
    let mut lines = Vec::new();
    if !f.holds() {
        lines.push(format!(
            "the prescribed funnel is not shown to be followable under the {} N m torque limit: a sufficient condition did not hold, which is not a failure. The one motion tried (the witness, catching up with the reference inside the funnel) needs {:.3} N m more than the limit at t = {:.2} s (wheel {}), so a controller that keeps this funnel may saturate there and FXAFC-G may leave it; the runs show whether it does (docs/results.md, \"Beyond the paper: the torque limit\")",
            f.torque_limit, -f.torque_margin, f.tightest_at, f.tightest_wheel
        ));
    }
    if f.grip.peak_traction >= 1.0 {
        lines.push(format!(
            "the witness asks the floor for {:.2} times what its friction gives (mu = {}): on a real floor its wheels would slip, so the funnel is not shown followable there, whatever the drives can do; runs on the analytic plants cannot show this (their wheels never slip), the MuJoCo plant can",
            f.grip.peak_traction, f.floor_friction
        ));
    }
    for (i, name) in names.iter().enumerate() {
        if f.holds() && f.is_tight(i) {
            lines.push(format!(
                "the funnel is tight on axis {name}: {:.3} N m of margin (below {:.0} % of the limit) at t = {:.2} s",
                f.axes[i].torque_margin,
                100.0 * mecanum_sim::studies::feasibility::TIGHT_SHARE,
                f.axes[i].tightest_at
            ));
        }
    }
    lines
}

/// The report with every number of more than 9 digits before its point
/// (`1e300` printed in full by `{:.4}`) in scientific notation: the one place
/// the report's text leaves, so no value prints as hundreds of digits.
/// A value that is not finite reads "not finite".
fn readable_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let starts = bytes[i].is_ascii_digit() && (i == 0 || !is_word(bytes[i - 1]));
        if starts {
            let mut j = i;
            while j < bytes.len() && bytes[j].is_ascii_digit() {
                j += 1;
            }
            let integer_digits = j - i;
            if j < bytes.len() && bytes[j] == b'.' {
                j += 1;
                while j < bytes.len() && bytes[j].is_ascii_digit() {
                    j += 1;
                }
            }
            let token = &text[i..j];
            match token.parse::<f64>() {
                Ok(v) if integer_digits > 9 => out.push_str(&format!("{v:.3e}")),
                _ => out.push_str(token),
            }
            i = j;
        } else {
            out.push(text[i..].chars().next().expect("in bounds"));
            i += text[i..].chars().next().map_or(1, char::len_utf8);
        }
    }
    out.replace("NaN", "not finite")
        .replace("inf s", "infinite s")
}

/// Part of a word or a name (a digit there is not a number of its own).
fn is_word(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_' || b == b'.'
}

#[cfg(test)]
mod tests {
    use super::readable_numbers;

    #[test]
    fn long_numbers_are_written_in_scientific_notation() {
        let huge = format!("| x | {:.4} | 0.01 |", 1e300);
        assert_eq!(readable_numbers(&huge), "| x | 1.000e300 | 0.01 |");
        assert_eq!(readable_numbers("T_b <= NaN s"), "T_b <= not finite s");
        // Names with digits and moderate numbers are left as they are.
        let text = "fxafc-g2 at t = 123456789.5 s, rho1, 2q - 1 = 5/3";
        assert_eq!(readable_numbers(text), text);
    }
}
