//! FXAFC-GS against FXAFC-G under the torque limit (docs/model.md §11) and
//! the feasibility check (§12): the hard funnel on every plant, the widening
//! reported honestly, nothing changed where the limit never binds, and the
//! check flagging and passing the cases it must.

use mecanum_control::ControlError;
use mecanum_sim::simulation::scenario::parse_value;
use mecanum_sim::studies::feasibility::feasibility;
use mecanum_sim::{
    ControllerId, PlantKind, RunError, RunSettings, Scenario, SimulationResponse, run_scenario_with,
};

fn beyond(name: &str) -> Scenario {
    mecanum_sim::studies::bench::shipped(&format!("beyond/{name}"))
}

fn with(s: &Scenario, overrides: &[(&str, &str)]) -> Scenario {
    s.with_overrides(overrides.iter().map(|(k, v)| (*k, parse_value(v).unwrap())))
        .unwrap()
}

/// `t_end` s at dt = 1e-3, one trace row per step.
fn run(
    s: &Scenario,
    kind: ControllerId,
    t_end: f64,
) -> Result<SimulationResponse, Box<mecanum_sim::RunFailure>> {
    let settings = RunSettings {
        dt: 1e-3,
        t_end,
        record_interval: 1e-3,
        steady_state_from: t_end.min(20.0),
        detail_window: None,
        ..RunSettings::from_scenario(s)
    };
    run_scenario_with(s, kind, &settings)
}

fn left_funnel(f: &mecanum_sim::RunFailure) -> bool {
    matches!(
        f.error,
        RunError::Control {
            source: ControlError::FunnelViolated { .. },
            ..
        }
    )
}

#[test]
fn on_the_rigid_body_plant_fxafc_g_leaves_its_funnel_and_fxafc_gs_meets_its_targets() {
    for name in ["rigid-body-nominal.toml", "rigid-body-disturbed.toml"] {
        let s = beyond(name);
        let g = run(&s, ControllerId::FxafcG, 30.0).unwrap_err();
        assert!(left_funnel(&g), "{name}: {}", g.error);
        assert!(!g.partial.metrics.overall.prescribed_funnel_kept);
        let gs = run(&s, ControllerId::FxafcGs, 30.0).unwrap_or_else(|f| panic!("{}", f.error));
        let m = &gs.metrics;
        assert!(m.overall.ss_rmse <= 1e-5, "{name}: {}", m.overall.ss_rmse);
        let settle = m.overall.settle_time.unwrap();
        assert!(settle < 7.8, "{name}: settles at {settle}");
        // It finished by widening, and says so.
        assert!(!m.overall.prescribed_funnel_kept);
        let y = &m.axes[1].widening;
        assert!(y.max_ratio > 1.2 && y.time_widened > 0.5, "{y:?}");
        assert!(!y.widened_at_end && y.returned_at.unwrap() < 10.0, "{y:?}");
        // The trace carries both funnels, and the enforced one held.
        for row in &gs.trace {
            for i in 0..3 {
                assert!(row.funnel[i] >= row.bound[i]);
                assert!(row.error[i].abs() < row.funnel[i], "t = {}", row.t);
            }
        }
    }
}

#[test]
fn the_hard_funnel_holds_on_all_three_plants() {
    let base = beyond("rigid-body-disturbed.toml");
    for plant in PlantKind::ANALYTIC {
        let s = with(&base, &[("plant.model", plant.name())]);
        let r = run(&s, ControllerId::FxafcGs, 12.0)
            .unwrap_or_else(|f| panic!("{}: {}", plant.name(), f.error));
        let widest = r.trace.iter().fold(0.0f64, |m, row| {
            (0..3).fold(m, |m, i| m.max(row.error[i].abs() / row.funnel[i]))
        });
        assert!(widest < 1.0, "{}: max |e|/rho = {widest}", plant.name());
    }
}

#[test]
fn where_the_limit_never_binds_fxafc_gs_is_fxafc_g_bit_for_bit() {
    let s = with(
        &beyond("rigid-body-disturbed.toml"),
        &[("actuator.torque_limit", "1e9")],
    );
    let g = run(&s, ControllerId::FxafcG, 10.0).unwrap();
    let gs = run(&s, ControllerId::FxafcGs, 10.0).unwrap();
    assert_eq!(g.metrics.torque.sat_fraction, 0.0);
    assert_eq!(g.trace.len(), gs.trace.len());
    for (a, b) in g.trace.iter().zip(&gs.trace) {
        let (a, b) = (a.values(), b.values());
        for k in 0..a.len() {
            assert_eq!(a[k].to_bits(), b[k].to_bits(), "column {k} at t = {}", a[0]);
        }
    }
    for axis in &gs.metrics.axes {
        assert_eq!(axis.widening, Default::default());
    }
    assert!(gs.metrics.overall.prescribed_funnel_kept);
}

#[test]
fn where_fxafc_g_keeps_its_funnel_fxafc_gs_loses_nothing() {
    for name in ["wheel-space-nominal.toml", "wheel-space-disturbed.toml"] {
        let s = beyond(name);
        let g = run(&s, ControllerId::FxafcG, 30.0).unwrap().metrics;
        let gs = run(&s, ControllerId::FxafcGs, 30.0).unwrap().metrics;
        assert!(gs.overall.ss_rmse <= 3.0 * g.overall.ss_rmse, "{name}");
        let (tg, tgs) = (
            g.overall.settle_time.unwrap(),
            gs.overall.settle_time.unwrap(),
        );
        assert!((tg - tgs).abs() <= 0.5, "{name}: {tg} vs {tgs}");
        assert!(gs.overall.prescribed_funnel_kept, "{name}");
    }
}

#[test]
fn the_feasibility_check_flags_the_paper_funnel_and_passes_where_fxafc_g_survives() {
    let paper = beyond("rigid-body-nominal.toml");
    let f = feasibility(&paper, &paper.scoring_funnel()).unwrap();
    assert!(!f.holds(), "{f:?}");
    assert!(
        f.axes[0].torque_margin < 0.0,
        "x's catch-up needs more than the limit"
    );
    assert!(
        f.reference_margin > 0.0,
        "the reference alone can be followed"
    );
    for overrides in [
        [("actuator.torque_limit", "20.0")],
        [("controllers.fxafc-g.funnel.decay_rate", "0.5")],
    ] {
        let s = with(&paper, &overrides);
        let f = feasibility(&s, &s.scoring_funnel()).unwrap();
        assert!(f.holds(), "{overrides:?}: {f:?}");
        let r = run(&s, ControllerId::FxafcG, 15.0)
            .unwrap_or_else(|e| panic!("{overrides:?}: FXAFC-G stopped: {}", e.error));
        assert!(r.metrics.overall.prescribed_funnel_kept, "{overrides:?}");
    }
}

#[test]
fn under_the_noisy_1khz_sensor_fxafc_gs_finishes_inside_eta_inf() {
    let s = with(
        &beyond("wheel-space-disturbed.toml"),
        &[
            ("simulation.detail_window", "[20.0, 20.5]"),
            ("sampling.rate", "1000.0"),
            ("sensor.pose_noise", "[1e-3, 1e-3, 2e-3]"),
            ("sensor.velocity_noise", "[1e-2, 1e-2, 2e-2]"),
            ("sensor.seed", "1"),
            ("mismatch.friction", "1.5"),
        ],
    );
    // With 1.5 x the friction FXAFC-G leaves its funnel at about 4 s.
    assert!(left_funnel(
        &run(&s, ControllerId::FxafcG, 30.0).unwrap_err()
    ));
    let m = run(&s, ControllerId::FxafcGs, 30.0)
        .unwrap_or_else(|f| panic!("{}", f.error))
        .metrics;
    let eta_inf = s.scoring_funnel().eta_inf;
    for axis in &m.axes {
        assert!(axis.ss_max_abs <= eta_inf, "{}", axis.ss_max_abs);
    }
    assert!(!m.overall.prescribed_funnel_kept);
}
