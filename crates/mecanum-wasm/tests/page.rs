//! The page's simulator against the CLI's: the same scenario, read from text
//! with the files it extends given in memory, gives the same trace CSV and
//! the same metrics (but for the wall time) as the simulator reading files.

use mecanum_sim::files::trace_csv::trace_csv;
use mecanum_sim::simulation::scenario::parse_value;
use mecanum_sim::{ControllerId, RunSettings, Scenario, run_scenario_with};
use mecanum_wasm::page::{self, ErrorKind};

fn shipped(name: &str) -> (String, String) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let text = std::fs::read_to_string(format!("{root}/{name}")).unwrap();
    (name.to_string(), text)
}

/// `metrics.json` without the lines that time the run.
fn without_wall_time(json: &str) -> String {
    json.lines()
        .filter(|l| !l.contains("\"wall_time_s\"") && !l.contains("\"steps_per_s\""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_run_in_the_page_equals_the_simulators_run_of_the_file() {
    // A scenario that extends another, sampled at 1 kHz with a noisy sensor.
    let files = [
        shipped("scenarios/paper-nominal.toml"),
        shipped("scenarios/paper-nominal-1khz.toml"),
    ];
    let (file, text) = &files[1];
    let changes = [
        ("simulation.t_end".to_string(), "3".to_string()),
        ("controllers.stsmc.gains.k1".to_string(), "2.5".to_string()),
    ];
    let scenario = page::load(&files, file, text, &changes).unwrap();
    let mut shares = Vec::new();
    let out = page::run(&scenario, "stsmc", &mut |s| shares.push(s)).unwrap();
    assert!(out.stopped.is_none());
    assert!(shares.len() > 50 && shares.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(shares.last(), Some(&1.0));

    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
    let from_disk = Scenario::load(format!("{root}{file}").as_ref())
        .unwrap()
        .with_overrides([
            ("simulation.t_end", parse_value("3").unwrap()),
            ("controllers.stsmc.gains.k1", parse_value("2.5").unwrap()),
        ])
        .unwrap();
    let mut settings = RunSettings::from_scenario(&from_disk);
    settings.memory_rows = usize::MAX;
    let response = run_scenario_with(&from_disk, ControllerId::Stsmc, &settings).unwrap();
    assert_eq!(out.trace_csv, trace_csv(&response.trace, response.columns));
    let record = mecanum_sim::studies::claims::RunRecord::of(&response);
    let json = serde_json::to_string_pretty(&mecanum_sim::studies::claims::metrics_json(&[record]))
        .unwrap();
    assert_eq!(
        without_wall_time(&out.metrics_json),
        without_wall_time(&json)
    );
    assert!(out.metrics_json.contains("\"wall_time_s\""));

    // The complete scenario as run reads back to the same scenario.
    let again = Scenario::from_toml(&out.scenario_toml, "as-run.toml").unwrap();
    assert_eq!(
        toml::to_string(&again).unwrap(),
        toml::to_string(&from_disk).unwrap()
    );
}

#[test]
fn a_bad_scenario_text_is_located_at_its_line_and_column() {
    let (file, text) = shipped("scenarios/paper-nominal.toml");
    let bad = text.replace("mass = 8.0", "mass = -8.0");
    let e = page::load(&[], &file, &bad, &[]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Scenario);
    assert_eq!(e.key, "robot.mass");
    let line = bad
        .lines()
        .position(|l| l.starts_with("mass = -8.0"))
        .unwrap()
        + 1;
    // Located at the key, as the CLI locates it.
    assert_eq!((e.line, e.column), (line, 1), "{}", e.message);
    assert!(
        e.message
            .starts_with(&format!("{file}:{line}:1: `robot.mass`")),
        "{}",
        e.message
    );

    let broken = text.replace("[robot]", "[robot");
    let e = page::load(&[], &file, &broken, &[]).unwrap_err();
    assert!(e.line > 0 && e.column > 0, "{e:?}");
}

#[test]
fn a_scenario_that_extends_a_file_not_given_says_which() {
    let (file, text) = shipped("scenarios/paper-nominal-1khz.toml");
    let e = page::load(&[], &file, &text, &[]).unwrap_err();
    assert_eq!(e.key, "extends");
    assert!(e.message.contains("paper-nominal.toml"), "{}", e.message);
}

#[test]
fn a_bad_change_names_its_key() {
    let (file, text) = shipped("scenarios/paper-nominal.toml");
    let change = |k: &str, v: &str| [(k.to_string(), v.to_string())];
    let e = page::load(&[], &file, &text, &change("robot.mas", "9")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Change);
    assert!(e.message.contains("robot.mas"), "{}", e.message);
    let e = page::load(&[], &file, &text, &change("simulation.dt", "0.3")).unwrap_err();
    assert!(e.message.contains("simulation"), "{}", e.message);
    let scenario = page::load(&[], &file, &text, &[]).unwrap();
    let e = page::run(&scenario, "pid", &mut |_| {}).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Controller);
    assert!(e.message.contains("fxafc-g"), "{}", e.message);
}
