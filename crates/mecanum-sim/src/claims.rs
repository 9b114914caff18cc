//! The paper's claims (NOTES.md section 8), each decided by a measured figure.

use serde::Serialize;

use crate::metrics::Metrics;

/// The metrics of one run, labelled.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunRecord {
    /// `fxafc-g`, `fxafc` or `stsmc`.
    pub controller: String,
    /// `nominal` or `disturbed`.
    pub scenario: String,
    /// Step, s.
    pub dt: f64,
    /// Horizon, s.
    pub t_end: f64,
    /// The metrics.
    pub metrics: Metrics,
}

/// One claim, its deciding figure and verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// Number in NOTES.md section 8.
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
    /// Scenario name of scenario A (`nominal`).
    pub nominal: String,
    /// Scenario name of scenario B (`disturbed`).
    pub disturbed: String,
}

impl Default for ClaimCriteria {
    fn default() -> Self {
        ClaimCriteria {
            tracking_tolerance: 0.05,
            convergence_time: 7.8,
            chattering_ratio: 2.0,
            rejection_ratio: 10.0,
            torque_limit: 12.0,
            nominal: "nominal".into(),
            disturbed: "disturbed".into(),
        }
    }
}

fn find<'a>(runs: &'a [RunRecord], scenario: &str, controller: &str) -> Option<&'a Metrics> {
    runs.iter()
        .find(|r| r.scenario == scenario && r.controller == controller)
        .map(|r| &r.metrics)
}

fn fmt_opt(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.3} s"))
        .unwrap_or_else(|| "never".to_string())
}

/// Decides each claim from the six runs (three controllers x two scenarios).
/// Runs that are missing (failed) make the claims that need them fail.
pub fn evaluate_claims(runs: &[RunRecord], c: &ClaimCriteria) -> Vec<Claim> {
    let controllers = ["fxafc-g", "fxafc", "stsmc"];
    let mut claims = Vec::new();
    let missing = |number: u32, statement: &str| Claim {
        number,
        statement: statement.to_string(),
        measured: "a run it needs failed or is missing".to_string(),
        holds: false,
        criterion: String::new(),
    };

    // 1. Tracking.
    let s1 = "All three controllers track the reference (Figs. 2-3).";
    let worst: Option<Vec<(String, f64)>> = controllers
        .iter()
        .map(|k| {
            find(runs, &c.nominal, k).map(|m| {
                (
                    k.to_string(),
                    m.axes.iter().map(|a| a.ss_max_abs).fold(0.0, f64::max),
                )
            })
        })
        .collect();
    claims.push(match worst {
        Some(w) => Claim {
            number: 1,
            statement: s1.into(),
            measured: w
                .iter()
                .map(|(k, v)| format!("{k}: {v:.2e}"))
                .collect::<Vec<_>>()
                .join(", ")
                + " (max |e| for t >= 20 s, nominal)",
            holds: w.iter().all(|(_, v)| *v < c.tracking_tolerance),
            criterion: format!(
                "steady-state max |e| < {} m/rad on every axis",
                c.tracking_tolerance
            ),
        },
        None => missing(1, s1),
    });

    // 2. Funnel.
    let s2 = "FXAFC-G keeps every tracking error inside its bound eta_i at all times.";
    let margins: Option<Vec<(String, f64, f64)>> = [c.nominal.as_str(), c.disturbed.as_str()]
        .iter()
        .map(|s| {
            find(runs, s, "fxafc-g").map(|m| {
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
    claims.push(match margins {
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
    });

    // 3. Convergence before 7.8 s.
    let s3 = "FXAFC-G and FXAFC errors reach a neighbourhood of 0 before 7.8 s.";
    let settles: Option<Vec<(String, Option<f64>)>> = [c.nominal.as_str(), c.disturbed.as_str()]
        .iter()
        .flat_map(|s| ["fxafc-g", "fxafc"].map(move |k| (s, k)))
        .map(|(s, k)| find(runs, s, k).map(|m| (format!("{k} {s}"), m.overall.settle_time)))
        .collect();
    claims.push(match settles {
        Some(v) => Claim {
            number: 3,
            statement: s3.into(),
            measured: v
                .iter()
                .map(|(n, t)| format!("{n}: {}", fmt_opt(*t)))
                .collect::<Vec<_>>()
                .join(", "),
            holds: v
                .iter()
                .all(|(_, t)| t.is_some_and(|t| t < c.convergence_time)),
            criterion: "settle time (all axes within 0.05 m/rad for the rest of the run) < 7.8 s"
                .into(),
        },
        None => missing(3, s3),
    });

    // 4. Steady-state error ranking.
    let s4 = "FXAFC-G has the smallest steady-state error; FXAFC has a large one.";
    claims.push(match (find(runs, &c.nominal, "fxafc-g"), find(runs, &c.nominal, "fxafc"), find(runs, &c.nominal, "stsmc")) {
        (Some(g), Some(f), Some(s)) => {
            let (g, f, s) = (g.overall.ss_rmse, f.overall.ss_rmse, s.overall.ss_rmse);
            Claim {
                number: 4,
                statement: s4.into(),
                measured: format!("ss_rmse nominal: fxafc-g {g:.3e}, fxafc {f:.3e} ({:.3}x fxafc-g), stsmc {s:.3e} ({:.3}x fxafc-g)", f / g, s / g),
                holds: g < f && g < s && f > s,
                criterion: "fxafc-g smallest ss_rmse, and fxafc the largest of the three".into(),
            }
        }
        _ => missing(4, s4),
    });

    // 5. Chattering.
    let s5 = "STSMC's torques chatter; the adaptive fuzzy controllers' do not (Fig. 4b).";
    claims.push(match (find(runs, &c.nominal, "fxafc-g"), find(runs, &c.nominal, "fxafc"), find(runs, &c.nominal, "stsmc")) {
        (Some(g), Some(f), Some(s)) => {
            let (g, f, s) = (g.torque.chattering_tv_rate, f.torque.chattering_tv_rate, s.torque.chattering_tv_rate);
            Claim {
                number: 5,
                statement: s5.into(),
                measured: format!("torque variation rate for t >= 20 s (N m/s): stsmc {s:.3}, fxafc-g {g:.3}, fxafc {f:.3}; ratio stsmc/fxafc-g = {:.2}", s / g),
                holds: s >= c.chattering_ratio * g && s >= c.chattering_ratio * f,
                criterion: format!("stsmc's chattering_tv_rate >= {}x each adaptive controller's (nominal)", c.chattering_ratio),
            }
        }
        _ => missing(5, s5),
    });

    // 6. Disturbance rejection.
    let s6 = "Under disturbance (scenario B), FXAFC-G and FXAFC reject it far better than STSMC.";
    claims.push(match (find(runs, &c.disturbed, "fxafc-g"), find(runs, &c.disturbed, "fxafc"), find(runs, &c.disturbed, "stsmc")) {
        (Some(g), Some(f), Some(s)) => {
            let (g, f, s) = (g.overall.ss_rmse, f.overall.ss_rmse, s.overall.ss_rmse);
            Claim {
                number: 6,
                statement: s6.into(),
                measured: format!("ss_rmse disturbed: stsmc {s:.3e}, fxafc-g {g:.3e} (stsmc/fxafc-g = {:.0}), fxafc {f:.3e} (stsmc/fxafc = {:.0})", s / g, s / f),
                holds: s >= c.rejection_ratio * g && s >= c.rejection_ratio * f,
                criterion: format!("stsmc's ss_rmse >= {}x each adaptive controller's", c.rejection_ratio),
            }
        }
        _ => missing(6, s6),
    });

    // 7. Torque limits.
    let s7 = "The wheel torques stay within (-12, 12).";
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
    claims.push(Claim {
        number: 7,
        statement: s7.into(),
        measured: format!(
            "max applied |tau| = {max_applied:.3} N m over all runs; commands reach {max_cmd:.1} N m before saturation; saturated share of steps: {}",
            torques.iter().map(|t| format!("{} {:.2}%", t.0, 100.0 * t.3)).collect::<Vec<_>>().join(", ")
        ),
        holds: runs.len() == 6 && max_applied <= c.torque_limit,
        criterion: "applied |tau_i| <= 12 N m (true by saturation; the commands are reported to show how hard the limit binds)".into(),
    });
    claims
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
