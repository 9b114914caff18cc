//! Cooperative cancellation (its own test binary: the request is
//! process-wide and would stop the runs of other tests).

use mecanum_sim::simulation::runner::cancel;
use mecanum_sim::studies::bench::paper_nominal;
use mecanum_sim::{ControllerId, RunError, RunSettings, run_scenario_with};

#[test]
fn a_cancelled_run_stops_at_its_next_trace_row_and_later_runs_go_on() {
    let s = paper_nominal();
    let settings = RunSettings {
        dt: 1e-3,
        t_end: 5.0,
        steady_state_from: 4.0,
        detail_window: None,
        ..RunSettings::from_scenario(&s)
    };
    cancel::request();
    let f = run_scenario_with(&s, ControllerId::Stsmc, &settings).unwrap_err();
    assert!(
        matches!(f.error, RunError::Cancelled { t, .. } if t == 0.0),
        "{}",
        f.error
    );
    assert!(f.error.to_string().contains("cancelled"));
    cancel::clear();
    let r = run_scenario_with(&s, ControllerId::Stsmc, &settings).unwrap();
    assert_eq!(r.trace.len(), 501);
}
