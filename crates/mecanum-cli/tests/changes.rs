//! One way to change a run (issue 22, item 1): `--set`, `--t-end` and
//! `--dt` on every command that runs a scenario, with one rule for the
//! windows that depend on the horizon.

mod common;

use common::{assert_refused, mecanum, nominal, stderr};

/// Scenario A at dt = 1e-3 (its horizon, windows and controllers unchanged).
fn coarse() -> String {
    nominal().replace("dt = 1e-4", "dt = 1e-3")
}

#[test]
fn every_command_shortens_a_run_with_one_flag() {
    let dir = common::temp_dir("t-end");
    std::fs::write(dir.join("a.toml"), coarse()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"a.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n",
    )
    .unwrap();
    // A's windows (steady state from 20 s, detail [60, 62] s) lie past 2 s:
    // they follow the horizon in every command.
    for args in [
        vec![
            "run",
            "a.toml",
            "--t-end",
            "2",
            "--controller",
            "stsmc",
            "--out",
            "run",
        ],
        vec![
            "compare",
            "a.toml",
            "--t-end",
            "2",
            "--controllers",
            "stsmc",
            "--out",
            "compare",
        ],
        vec!["ablate", "a.toml", "--t-end", "2", "--out", "ablate"],
        vec!["check", "a.toml", "--t-end", "2"],
        vec!["sweep", "sweep.toml", "--t-end", "2", "--out", "sweep"],
        vec![
            "reproduce",
            "--nominal",
            "a.toml",
            "--t-end",
            "2",
            "--dt",
            "1e-3",
            "--out",
            "reproduce",
        ],
    ] {
        let o = mecanum(&args, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        if args[0] == "sweep" {
            // The terminal summary is short and says what success means.
            let out = String::from_utf8_lossy(&o.stdout);
            let header = out.lines().find(|l| l.starts_with("| controller")).unwrap();
            assert!(header.contains("inside the paper's funnel"), "{out}");
            assert_eq!(header.matches('|').count(), 10, "{header}");
            assert!(out.contains("summary.md"), "{out}");
        }
    }
    // The run is 2 s long; its windows kept their fractions of the horizon.
    let trace = std::fs::read_to_string(dir.join("run/nominal-stsmc.csv")).unwrap();
    let last = trace.lines().last().unwrap();
    assert!(last.starts_with("2,"), "{last}");
    let o = mecanum(&["check", "a.toml", "--t-end", "2"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("t_end = 2 s, steady state from 0.4 s, every step recorded in [1.2, 1.24] s"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn windows_the_user_sets_are_kept_and_conflicts_name_every_key() {
    let dir = common::temp_dir("windows");
    std::fs::write(dir.join("a.toml"), coarse()).unwrap();
    let o = mecanum(
        &[
            "run",
            "a.toml",
            "--t-end",
            "20",
            "--set",
            "simulation.steady_state_from=25",
            "--set",
            "simulation.detail_window=[30, 31]",
            "--out",
            "r",
        ],
        &dir,
    );
    assert_refused(
        &o,
        &[
            "steady_state_from = 25 and detail_window = [30, 31] do not fit the horizon t_end = 20 s",
            "steady_state_from = 4, detail_window = [12, 12.4]",
        ],
    );
    assert!(!dir.join("r").exists());
    // The same in a file: one error for both keys.
    let file = coarse().replace("t_end = 100.0", "t_end = 10.0");
    std::fs::write(dir.join("short.toml"), file).unwrap();
    let o = mecanum(&["check", "short.toml"], &dir);
    assert_refused(&o, &["steady_state_from = 20 and detail_window = [60, 62]"]);
    // A key set twice is refused.
    let o = mecanum(
        &[
            "check",
            "a.toml",
            "--t-end",
            "5",
            "--set",
            "simulation.t_end=6",
        ],
        &dir,
    );
    assert_refused(&o, &["`simulation.t_end` is set twice"]);
    // A window set by the user that fits is kept, whatever the horizon.
    let o = mecanum(
        &[
            "run",
            "a.toml",
            "--t-end",
            "3",
            "--set",
            "simulation.steady_state_from=1",
            "--controller",
            "stsmc",
            "--out",
            "kept",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = mecanum(
        &[
            "check",
            "a.toml",
            "--t-end",
            "3",
            "--set",
            "simulation.steady_state_from=1",
        ],
        &dir,
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("t_end = 3 s, steady state from 1 s"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
