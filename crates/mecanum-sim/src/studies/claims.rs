//! The paper's claims (listed in `docs/model.md`, "The claims"), each
//! decided by a measured figure against a threshold of [`ClaimCriteria`].

use serde::Serialize;

use crate::simulation::controllers::ControllerId;
use crate::simulation::metrics::Metrics;
use crate::simulation::response::SimulationResponse;
use crate::simulation::scenario::Scenario;

/// The metrics of one run, labelled: one entry of `metrics.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunRecord {
    /// The controller.
    pub controller: ControllerId,
    /// The scenario's name (`nominal`, `disturbed`).
    pub scenario: String,
    /// Step, s.
    pub dt: f64,
    /// Horizon, s.
    pub t_end: f64,
    /// The metrics, at the same level as the labels.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// `eta_inf` of the scoring funnel, m or rad (not in `metrics.json`,
    /// whose keys predate it; 0 when read back, which leaves the figures
    /// relative to it undefined).
    #[serde(skip)]
    pub eta_inf: f64,
    /// When the run stopped early, s (not in `metrics.json`, like `eta_inf`).
    #[serde(skip)]
    pub stopped_at: Option<f64>,
}

impl RunRecord {
    /// The record of a run (finished, or up to its stop).
    pub fn of(r: &SimulationResponse) -> Self {
        RunRecord {
            controller: r.controller,
            scenario: r.scenario.clone(),
            dt: r.dt,
            t_end: r.t_end,
            metrics: r.metrics,
            eta_inf: r.eta_inf,
            stopped_at: r.stopped_at,
        }
    }

    /// What the table columns read ([`crate::simulation::metric_columns`]).
    pub fn score(&self) -> crate::simulation::metric_columns::RunScore<'_> {
        crate::simulation::metric_columns::RunScore {
            metrics: &self.metrics,
            stopped_at: self.stopped_at,
            eta_inf: self.eta_inf,
            reference_torque_margin: None,
        }
    }
}

/// `metrics.json`: `{"runs": [...]}`, keys in alphabetical order (the
/// layout of every version so far).
pub fn metrics_json(runs: &[RunRecord]) -> serde_json::Value {
    serde_json::json!({ "runs": runs })
}

/// One claim, its deciding figure and verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// Number in docs/model.md §8.
    pub number: u32,
    /// The claim as the paper states it.
    pub statement: String,
    /// The measured figure(s) that decide it.
    pub measured: String,
    /// Whether it holds by the stated criterion.
    pub holds: bool,
    /// The criterion, and caveats.
    pub criterion: String,
}

/// Thresholds that turn the paper's words into tests.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimCriteria {
    /// "Tracks": steady-state max |e| below this on every axis (m or rad).
    pub tracking_tolerance: f64,
    /// "Before 7.8 s": the paper's bound on the convergence time, s.
    pub convergence_time: f64,
    /// "Chatters": STSMC's torque variation rate at least this many times the adaptive controllers'.
    pub chattering_ratio: f64,
    /// "Far better": steady-state RMSE ratio at least this.
    pub rejection_ratio: f64,
    /// The torque limit, N m.
    pub torque_limit: f64,
    /// Start of the steady-state window of the `ss_*` figures, s.
    pub steady_state_from: f64,
    /// Error threshold of the settle time, m or rad.
    pub settle_threshold: f64,
    /// Scenario name of scenario A (`nominal`).
    pub nominal: String,
    /// Scenario name of scenario B (`disturbed`).
    pub disturbed: String,
    /// The runs that were started, as (scenario name, controller): claim 7
    /// needs all of them.
    pub expected_runs: Vec<(String, ControllerId)>,
}

impl Default for ClaimCriteria {
    fn default() -> Self {
        ClaimCriteria {
            tracking_tolerance: 0.05,
            convergence_time: 7.8,
            chattering_ratio: 2.0,
            rejection_ratio: 10.0,
            torque_limit: 12.0,
            steady_state_from: 20.0,
            settle_threshold: 0.05,
            nominal: "nominal".into(),
            disturbed: "disturbed".into(),
            expected_runs: Vec::new(),
        }
    }
}

impl ClaimCriteria {
    /// The paper's thresholds, with the torque limit, the steady-state
    /// window, the settle threshold, the names and the controllers of the two
    /// scenarios; `steady_state_from` as the runs used it.
    pub fn for_scenarios(nominal: &Scenario, disturbed: &Scenario, steady_state_from: f64) -> Self {
        let runs = |s: &Scenario| {
            s.controller_ids()
                .into_iter()
                .map(|c| (s.name.clone(), c))
                .collect::<Vec<_>>()
        };
        ClaimCriteria {
            torque_limit: nominal.actuator.torque_limit,
            steady_state_from,
            settle_threshold: nominal.simulation.settle_threshold,
            nominal: nominal.name.clone(),
            disturbed: disturbed.name.clone(),
            expected_runs: [runs(nominal), runs(disturbed)].concat(),
            ..ClaimCriteria::default()
        }
    }
}

fn find<'a>(
    runs: &'a [RunRecord],
    scenario: &str,
    controller: ControllerId,
) -> Option<&'a Metrics> {
    runs.iter()
        .find(|r| r.scenario == scenario && r.controller == controller)
        .map(|r| &r.metrics)
}

/// The three runs of one scenario that claims 4-6 compare.
fn comparison<'a>(runs: &'a [RunRecord], scenario: &str) -> Option<[&'a Metrics; 3]> {
    Some([
        find(runs, scenario, FXAFC_G)?,
        find(runs, scenario, FXAFC)?,
        find(runs, scenario, STSMC)?,
    ])
}

const FXAFC_G: ControllerId = ControllerId::FxafcG;
const FXAFC: ControllerId = ControllerId::Fxafc;
const STSMC: ControllerId = ControllerId::Stsmc;

fn missing(number: u32, statement: &str) -> Claim {
    Claim {
        number,
        statement: statement.to_string(),
        measured: "a run it needs failed or is missing".to_string(),
        holds: false,
        criterion: String::new(),
    }
}

fn fmt_opt(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.3} s"))
        .unwrap_or_else(|| "never".to_string())
}

/// Decides each claim from the runs of the two scenarios. Runs that are
/// missing (failed) make the claims that need them fail.
pub fn evaluate_claims(runs: &[RunRecord], c: &ClaimCriteria) -> Vec<Claim> {
    vec![
        tracking(runs, c),
        funnel_kept(runs, c),
        convergence(runs, c),
        steady_state_ranking(runs, c),
        chattering(runs, c),
        disturbance_rejection(runs, c),
        torque_limits(runs, c),
    ]
}

/// Claim 1: every controller of the nominal scenario tracks.
fn tracking(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s1 = "Every controller of the nominal scenario tracks the reference (Figs. 2-3).";
    let controllers = c
        .expected_runs
        .iter()
        .filter(|(s, _)| *s == c.nominal)
        .map(|(_, k)| *k);
    let worst: Option<Vec<(ControllerId, f64)>> = controllers
        .map(|k| {
            find(runs, &c.nominal, k)
                .map(|m| (k, m.axes.iter().map(|a| a.ss_max_abs).fold(0.0, f64::max)))
        })
        .collect();
    match worst {
        Some(w) if !w.is_empty() => Claim {
            number: 1,
            statement: s1.into(),
            measured: w
                .iter()
                .map(|(k, v)| format!("{k}: {v:.2e}"))
                .collect::<Vec<_>>()
                .join(", ")
                + &format!(" (max |e| for t >= {} s, nominal)", c.steady_state_from),
            holds: w.iter().all(|(_, v)| *v < c.tracking_tolerance),
            criterion: format!(
                "steady-state max |e| < {} m/rad on every axis",
                c.tracking_tolerance
            ),
        },
        _ => missing(1, s1),
    }
}

/// Claim 2: FXAFC-G stays inside its funnel in both scenarios.
fn funnel_kept(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s2 = "FXAFC-G keeps every tracking error inside its bound eta_i at all times.";
    let margins: Option<Vec<(String, f64, f64)>> = [c.nominal.as_str(), c.disturbed.as_str()]
        .iter()
        .map(|s| {
            find(runs, s, FXAFC_G).map(|m| {
                (
                    s.to_string(),
                    m.axes
                        .iter()
                        .map(|a| a.bound_margin)
                        .fold(f64::INFINITY, f64::min),
                    m.axes.iter().map(|a| a.max_abs_z).fold(0.0, f64::max),
                )
            })
        })
        .collect();
    match margins {
        Some(m) => Claim {
            number: 2,
            statement: s2.into(),
            measured: m
                .iter()
                .map(|(s, b, z)| format!("{s}: min(eta - |e|) = {b:.3e}, max |e|/eta = {z:.3}"))
                .collect::<Vec<_>>()
                .join("; "),
            holds: m.iter().all(|(_, b, z)| *b > 0.0 && *z < 1.0),
            criterion: "min over t and axes of eta(t) - |e(t)| > 0 at every integration step"
                .into(),
        },
        None => missing(2, s2),
    }
}

/// Claim 3: FXAFC-G and FXAFC settle before the paper's time.
fn convergence(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s3 = format!(
        "FXAFC-G and FXAFC errors reach a neighbourhood of 0 before {} s.",
        c.convergence_time
    );
    let settles: Option<Vec<(String, Option<f64>)>> = [c.nominal.as_str(), c.disturbed.as_str()]
        .iter()
        .flat_map(|s| [FXAFC_G, FXAFC].map(move |k| (s, k)))
        .map(|(s, k)| find(runs, s, k).map(|m| (format!("{k} {s}"), m.overall.settle_time)))
        .collect();
    match settles {
        Some(v) => Claim {
            number: 3,
            statement: s3,
            measured: v
                .iter()
                .map(|(n, t)| format!("{n}: {}", fmt_opt(*t)))
                .collect::<Vec<_>>()
                .join(", "),
            holds: v
                .iter()
                .all(|(_, t)| t.is_some_and(|t| t < c.convergence_time)),
            criterion: format!(
                "settle time (all axes within {} m/rad for the rest of the run) < {} s",
                c.settle_threshold, c.convergence_time
            ),
        },
        None => missing(3, &s3),
    }
}

/// Claim 4: FXAFC-G has the smallest steady-state error, FXAFC the largest.
fn steady_state_ranking(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s4 = "FXAFC-G has the smallest steady-state error; FXAFC has a large one.";
    let Some([g, f, s]) = comparison(runs, &c.nominal) else {
        return missing(4, s4);
    };
    let (g, f, s) = (g.overall.ss_rmse, f.overall.ss_rmse, s.overall.ss_rmse);
    Claim {
        number: 4,
        statement: s4.into(),
        measured: format!(
            "ss_rmse nominal: {FXAFC_G} {g:.3e}, {FXAFC} {f:.3e} ({:.3}x {FXAFC_G}), {STSMC} {s:.3e} ({:.3}x {FXAFC_G})",
            f / g,
            s / g
        ),
        holds: g < f && g < s && f > s,
        criterion: format!("{FXAFC_G} smallest ss_rmse, and {FXAFC} the largest of the three"),
    }
}

/// Claim 5: STSMC chatters, the adaptive fuzzy controllers do not.
fn chattering(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s5 = "STSMC's torques chatter; the adaptive fuzzy controllers' do not (Fig. 4b).";
    let Some([g, f, s]) = comparison(runs, &c.nominal) else {
        return missing(5, s5);
    };
    let (g, f, s) = (
        g.torque.chattering_tv_rate,
        f.torque.chattering_tv_rate,
        s.torque.chattering_tv_rate,
    );
    Claim {
        number: 5,
        statement: s5.into(),
        measured: format!(
            "torque variation rate for t >= {} s (N m/s): {STSMC} {s:.3}, {FXAFC_G} {g:.3}, {FXAFC} {f:.3}; ratio {STSMC}/{FXAFC_G} = {:.2}",
            c.steady_state_from,
            s / g
        ),
        holds: s >= c.chattering_ratio * g && s >= c.chattering_ratio * f,
        criterion: format!(
            "{STSMC}'s chattering_tv_rate >= {}x each adaptive controller's (nominal)",
            c.chattering_ratio
        ),
    }
}

/// Claim 6: under disturbance, FXAFC-G and FXAFC reject it far better than STSMC.
fn disturbance_rejection(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s6 = "Under disturbance (scenario B), FXAFC-G and FXAFC reject it far better than STSMC.";
    let Some([g, f, s]) = comparison(runs, &c.disturbed) else {
        return missing(6, s6);
    };
    let (g, f, s) = (g.overall.ss_rmse, f.overall.ss_rmse, s.overall.ss_rmse);
    Claim {
        number: 6,
        statement: s6.into(),
        measured: format!(
            "ss_rmse disturbed: {STSMC} {s:.3e}, {FXAFC_G} {g:.3e} ({STSMC}/{FXAFC_G} = {:.0}), {FXAFC} {f:.3e} ({STSMC}/{FXAFC} = {:.0})",
            s / g,
            s / f
        ),
        holds: s >= c.rejection_ratio * g && s >= c.rejection_ratio * f,
        criterion: format!(
            "{STSMC}'s ss_rmse >= {}x each adaptive controller's",
            c.rejection_ratio
        ),
    }
}

/// Claim 7: the applied torques stay within the limit in every run.
fn torque_limits(runs: &[RunRecord], c: &ClaimCriteria) -> Claim {
    let s7 = format!("The wheel torques stay within (-{0}, {0}).", c.torque_limit);
    let torques: Vec<(String, f64, f64, f64)> = runs
        .iter()
        .map(|r| {
            (
                format!("{} {}", r.controller, r.scenario),
                r.metrics.torque.max_abs_tau,
                r.metrics.torque.max_abs_tau_cmd,
                r.metrics.torque.sat_fraction,
            )
        })
        .collect();
    let max_applied = torques.iter().map(|t| t.1).fold(0.0, f64::max);
    let max_cmd = torques.iter().map(|t| t.2).fold(0.0, f64::max);
    let all_ran = c
        .expected_runs
        .iter()
        .all(|(s, k)| find(runs, s, *k).is_some());
    Claim {
        number: 7,
        statement: s7,
        measured: format!(
            "max applied |tau| = {max_applied:.3} N m over all runs; commands reach {max_cmd:.1} N m before saturation; saturated share of steps: {}",
            torques
                .iter()
                .map(|t| format!("{} {:.2}%", t.0, 100.0 * t.3))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        holds: all_ran && !runs.is_empty() && max_applied <= c.torque_limit,
        criterion: format!(
            "applied |tau_i| <= {} N m (true by saturation; the commands are reported to show how hard the limit binds)",
            c.torque_limit
        ),
    }
}

/// The claims as a Markdown table.
pub fn claims_markdown(claims: &[Claim]) -> String {
    let mut out =
        String::from("| # | claim | measured | criterion | holds |\n|---|---|---|---|---|\n");
    for c in claims {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            c.number,
            escape(&c.statement),
            escape(&c.measured),
            escape(&c.criterion),
            if c.holds { "yes" } else { "**no**" }
        ));
    }
    out
}

/// Escapes `|` for Markdown table cells.
fn escape(s: &str) -> String {
    s.replace('|', "\\|")
}
