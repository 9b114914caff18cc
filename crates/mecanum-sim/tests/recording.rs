//! What a run records: every trace row to its sink, and a copy of at most
//! `memory_rows` rows in the response, thinned evenly over the whole run.

use mecanum_sim::simulation::runner::{TraceSink, run_scenario_into};
use mecanum_sim::simulation::trace::TraceSample;
use mecanum_sim::studies::bench::paper_nominal;
use mecanum_sim::{ControllerId, RunSettings};

/// Counts the rows and keeps their times.
struct Times(Vec<f64>);

impl TraceSink for Times {
    fn push(&mut self, sample: &TraceSample) -> std::io::Result<()> {
        self.0.push(sample.t);
        Ok(())
    }
}

#[test]
fn the_sink_gets_every_row_and_the_response_a_bounded_even_copy() {
    let scenario = paper_nominal();
    let settings = RunSettings {
        dt: 1e-3,
        t_end: 1.0,
        record_interval: 1e-3,
        steady_state_from: 0.5,
        detail_window: None,
        memory_rows: 100,
        ..RunSettings::from_scenario(&scenario)
    };
    let mut sink = Times(Vec::new());
    let r = run_scenario_into(&scenario, ControllerId::Stsmc, &settings, &mut sink).unwrap();
    assert_eq!(sink.0.len(), 1001, "every row goes to the sink");
    let kept: Vec<f64> = r.trace.iter().map(|s| s.t).collect();
    assert!(
        kept.len() <= 100 && kept.len() >= 50,
        "{} rows kept",
        kept.len()
    );
    assert_eq!(kept[0], 0.0);
    assert!(*kept.last().unwrap() > 0.9, "the copy covers the whole run");
    let step = kept[1] - kept[0];
    for w in kept.windows(2) {
        assert!(((w[1] - w[0]) - step).abs() < 1e-9, "evenly thinned: {w:?}");
    }
    // Unbounded by default: the response keeps every row.
    let all = run_scenario_into(
        &scenario,
        ControllerId::Stsmc,
        &RunSettings {
            memory_rows: usize::MAX,
            ..settings
        },
        &mut Times(Vec::new()),
    )
    .unwrap();
    assert_eq!(all.trace.len(), 1001);
    // And the metrics do not depend on what is kept.
    assert_eq!(all.metrics.overall.rmse, r.metrics.overall.rmse);
}
