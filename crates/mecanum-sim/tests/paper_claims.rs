//! Integration tests: the paper's scenarios end to end, the claims that hold,
//! and a golden test of one short run.
//!
//! They run at dt = 1e-3 instead of the default 1e-4: the step-size study of
//! `mecanum reproduce` shows that the deciding figures change little between
//! the two (the claims' verdicts do not change).

use mecanum_sim::studies::bench::shipped as scenario;
use mecanum_sim::studies::claims::{ClaimCriteria, RunRecord, evaluate_claims};
use mecanum_sim::{ControllerId, RunSettings, Scenario, run_scenario_with};

fn scenarios() -> [Scenario; 2] {
    [
        scenario("paper-nominal.toml"),
        scenario("paper-disturbed.toml"),
    ]
}

fn six_runs(dt: f64) -> Vec<RunRecord> {
    let mut out = Vec::new();
    for s in scenarios() {
        let settings = RunSettings {
            dt,
            record_interval: 1.0,
            detail_window: None,
            ..RunSettings::from_scenario(&s)
        };
        for kind in s.controller_ids() {
            let r =
                run_scenario_with(&s, kind, &settings).unwrap_or_else(|f| panic!("{}", f.error));
            out.push(RunRecord::of(&r));
        }
    }
    out
}

#[test]
fn claims_that_hold_in_this_reproduction() {
    let runs = six_runs(1e-3);
    assert_eq!(runs.len(), 6);
    let [nominal, disturbed] = scenarios();
    let criteria = ClaimCriteria::for_scenarios(&nominal, &disturbed, 20.0);
    let claims = evaluate_claims(&runs, &criteria);
    for c in &claims {
        eprintln!("claim {}: {} -> {}", c.number, c.measured, c.holds);
    }
    // Claims 1, 2, 3, 6 and 7 hold; claim 5 (STSMC chatters) does not in
    // continuous time: super-twisting is a continuous control law.
    for n in [1, 2, 3, 6, 7] {
        assert!(
            claims[n - 1].holds,
            "claim {n} should hold: {}",
            claims[n - 1].measured
        );
    }
    assert!(
        !claims[4].holds,
        "claim 5 unexpectedly holds: {}",
        claims[4].measured
    );
    // Claim 7 needs every run: without one, it fails.
    let claims = evaluate_claims(&runs[1..], &criteria);
    assert!(!claims[6].holds, "claim 7 holds with a run missing");
    // The funnel is never left, with margin: max |e|/eta stays below 0.95.
    for r in runs.iter().filter(|r| r.controller == ControllerId::FxafcG) {
        for a in &r.metrics.axes {
            assert!(a.max_abs_z < 0.95, "{}: {}", r.scenario, a.max_abs_z);
        }
    }
}

/// Golden values of a 10 s nominal FXAFC-G run at dt = 1e-3, from this
/// implementation (commit of the controllers issue). A change beyond the
/// tolerance means the numerics changed: check it is intended.
#[test]
fn golden_short_run_metrics() {
    let s = scenario("paper-nominal.toml");
    let settings = RunSettings {
        dt: 1e-3,
        t_end: 10.0,
        steady_state_from: 5.0,
        record_interval: 1.0,
        detail_window: None,
        ..RunSettings::from_scenario(&s)
    };
    let r = run_scenario_with(&s, ControllerId::FxafcG, &settings).unwrap();
    let m = r.metrics;
    let golden = GOLDEN;
    let check = |name: &str, got: f64, want: f64| {
        assert!(
            (got - want).abs() <= 1e-6 * want.abs().max(1e-12),
            "{name}: got {got:e}, golden {want:e}"
        );
    };
    check("overall.rmse", m.overall.rmse, golden[0]);
    check("axes[0].rmse", m.axes[0].rmse, golden[1]);
    check("axes[1].rmse", m.axes[1].rmse, golden[2]);
    check("axes[2].rmse", m.axes[2].rmse, golden[3]);
    check("torque.energy", m.torque.energy, golden[4]);
    check("settle", m.overall.settle_time.unwrap(), golden[5]);
}

/// overall rmse, rmse x, y, theta, torque energy, settle time (tolerance 1e-6 relative).
const GOLDEN: [f64; 6] = [
    2.159794867392553,
    2.005006224526868,
    0.7851319870648453,
    0.16802283092287743,
    2993.6415179007786,
    6.011,
];

/// Claim 4 ("FXAFC-G has the smallest steady-state error") holds at
/// dt = 1e-3 only because STSMC's steady-state error there is an artefact of
/// the step: it falls as dt^2 (the integrated sign term), while FXAFC-G's is
/// converged. At the default dt = 1e-4 STSMC is already below FXAFC-G.
#[test]
fn claim_four_depends_on_the_step_through_stsmc() {
    let s = scenario("paper-nominal.toml");
    let base = RunSettings {
        record_interval: 1.0,
        detail_window: None,
        ..RunSettings::from_scenario(&s)
    };
    let ss = |kind, dt| {
        let r = run_scenario_with(&s, kind, &RunSettings { dt, ..base }).unwrap();
        r.metrics.overall.ss_rmse
    };
    let (st_coarse, st_mid, st_fine) = (
        ss(ControllerId::Stsmc, 1e-3),
        ss(ControllerId::Stsmc, 5e-4),
        ss(ControllerId::Stsmc, 1e-4),
    );
    let g = ss(ControllerId::FxafcG, 1e-3);
    // Second order in dt: halving the step divides STSMC's error by about 4.
    let ratio = st_coarse / st_mid;
    assert!((3.0..5.0).contains(&ratio), "STSMC ss_rmse ratio {ratio}");
    assert!(
        st_coarse > g,
        "at dt = 1e-3 STSMC ({st_coarse:e}) is above FXAFC-G ({g:e})"
    );
    assert!(
        st_fine < g,
        "at dt = 1e-4 STSMC ({st_fine:e}) is below FXAFC-G ({g:e})"
    );
}
