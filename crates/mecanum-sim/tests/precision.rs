//! `[controllers.<name>] precision = "f32"`: the controller computes in
//! `f32`, sampled as on a microcontroller, with the plant in `f64`
//! (docs/model.md §16). The paper's scenarios A and B, noise-free, keep the
//! funnel, settle and reach the steady-state error the issue asked for; an
//! `f32` run is close to the `f64` one without being the same; a bad value
//! is refused at its key.

use mecanum_control::real::Precision;
use mecanum_sim::simulation::runner::run_scenario;
use mecanum_sim::studies::bench::{shipped, shipped_path};
use mecanum_sim::{ControllerId, Scenario};

/// The shipped scenario `name` with `controller` computing in `precision`.
fn with_precision(name: &str, controller: ControllerId, precision: &str) -> Scenario {
    let key = format!("controllers.{controller}.precision");
    Scenario::load_with_overrides(
        &shipped_path(name),
        &[(key, toml::Value::String(precision.into()))],
        "the test",
    )
    .unwrap()
}

#[test]
fn fxafc_g_in_f32_keeps_the_funnel_and_settles_on_scenarios_a_and_b() {
    for name in ["paper-nominal.toml", "paper-disturbed.toml"] {
        let scenario = with_precision(name, ControllerId::FxafcG, "f32");
        let spec = scenario.controller_spec(ControllerId::FxafcG).unwrap();
        assert_eq!(spec.precision(), Precision::F32);
        let single = run_scenario(&scenario, ControllerId::FxafcG).unwrap();
        let o = single.metrics.overall;
        assert!(o.prescribed_funnel_kept, "{name}");
        let settle = o.settle_time.expect("settles");
        assert!(settle < 7.8, "{name}: settles at {settle} s");
        assert!(o.ss_rmse <= 1e-5, "{name}: ss_rmse {}", o.ss_rmse);
        // Close to the f64 run, and not the same run.
        let double = run_scenario(&shipped(name), ControllerId::FxafcG).unwrap();
        let d = double.metrics.overall;
        assert!(
            (o.rmse - d.rmse).abs() <= 1e-3 * d.rmse,
            "{name}: {} vs {}",
            o.rmse,
            d.rmse
        );
        assert!((settle - d.settle_time.unwrap()).abs() <= 0.05, "{name}");
        assert_ne!(o.ss_rmse, d.ss_rmse, "{name}: the f32 run is another run");
    }
}

#[test]
fn stsmc_in_f32_tracks_as_in_f64_at_1_khz() {
    let name = "paper-disturbed-1khz.toml";
    let single = run_scenario(
        &with_precision(name, ControllerId::Stsmc, "f32"),
        ControllerId::Stsmc,
    )
    .unwrap();
    let double = run_scenario(&shipped(name), ControllerId::Stsmc).unwrap();
    let (s, d) = (single.metrics.overall, double.metrics.overall);
    // The sensor's noise (1 mm) dwarfs f32's rounding (0.1 um at 1 m).
    assert!(
        (s.ss_rmse - d.ss_rmse).abs() <= 0.01 * d.ss_rmse,
        "{} vs {}",
        s.ss_rmse,
        d.ss_rmse
    );
    let (ts, td) = (
        single.metrics.torque.chattering_tv_rate,
        double.metrics.torque.chattering_tv_rate,
    );
    assert!((ts - td).abs() <= 0.01 * td, "TV rate {ts} vs {td}");
}

#[test]
fn an_unknown_precision_is_refused_at_its_key() {
    let error = Scenario::load_with_overrides(
        &shipped_path("paper-nominal.toml"),
        &[(
            "controllers.fxafc-g.precision".into(),
            toml::Value::String("f16".into()),
        )],
        "the test",
    )
    .unwrap_err()
    .to_string();
    assert!(error.contains("precision"), "{error}");
    assert!(error.contains("f32") && error.contains("f64"), "{error}");
}

#[test]
fn the_scenario_as_run_keeps_its_precision() {
    let scenario = with_precision("paper-nominal.toml", ControllerId::Stsmc, "f32");
    let text = toml::to_string(&scenario).unwrap();
    assert!(text.contains("precision = \"f32\""), "{text}");
    // The default is left out, so the shipped files' tables are unchanged.
    let default = toml::to_string(&shipped("paper-nominal.toml")).unwrap();
    assert!(!default.contains("precision"));
}
