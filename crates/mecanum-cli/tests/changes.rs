//! One way to change a run (issue 22, item 1): `--set`, `--t-end` and
//! `--dt` on every command that runs a scenario, with one rule for the
//! windows that depend on the horizon.

mod common;

use common::{assert_refused, mecanum, nominal, stderr};
use std::path::Path;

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
            assert!(header.contains("inside, feasible draws"), "{out}");
            assert_eq!(header.matches('|').count(), 11, "{header}");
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

/// A path of one's own, shorter than the parent's horizon (issue 35, item 1):
/// the changes apply before the file is checked, and a child file's own
/// `t_end` moves the windows it inherits.
#[test]
fn a_short_path_of_ones_own_runs_with_the_horizon_given_by_flag_or_by_file() {
    let dir = common::temp_dir("own-path");
    let parent = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-nominal.toml");
    let waypoints = "[reference.waypoints]\nt = [0.0, 10.0, 20.0, 30.0, 40.0]\nx = [0.0, 1.0, 2.0, 1.0, 0.0]\ny = [0.0, 0.5, 1.0, 0.5, 0.0]\ntheta = [0.0, 0.2, 0.4, 0.2, 0.0]\n";
    let extends = format!("extends = {:?}\n", parent.display().to_string());
    std::fs::write(dir.join("wp.toml"), format!("{extends}{waypoints}")).unwrap();
    // Alone, the file's 100 s outrun its 40 s path: the refusal names both fixes.
    let o = mecanum(&["show", "wp.toml"], &dir);
    assert_refused(
        &o,
        &["the path covers [0, 40] s", "`t_end = 40`", "--t-end 40"],
    );
    // Every way of giving the horizon reads it, and the windows follow.
    for args in [
        vec!["show", "wp.toml", "--t-end", "40"],
        vec!["show", "wp.toml", "--set", "simulation.t_end=40"],
    ] {
        let o = mecanum(&args, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let shown = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(shown.contains("t_end = 40.0"), "{shown}");
        assert!(shown.contains("detail_window = [24.0, 24.8]"), "{shown}");
    }
    let o = mecanum(
        &[
            "run",
            "wp.toml",
            "--controller",
            "stsmc",
            "--t-end",
            "40",
            "--dt",
            "1e-3",
            "--out",
            "flag",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // t_end in the child file: the inherited detail window follows it.
    std::fs::write(
        dir.join("wp-40.toml"),
        format!("{extends}[simulation]\nt_end = 40.0\n{waypoints}"),
    )
    .unwrap();
    let o = mecanum(&["show", "wp-40.toml"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("detail_window = [24.0, 24.8]"));
    // A value a change sets that does not fit is the change's error.
    let o = mecanum(&["show", "wp.toml", "--t-end", "50"], &dir);
    assert_refused(&o, &["the path covers [0, 40] s"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A steady-state window that opens before the run settles (issue 35,
/// item 2): a warning, and the table's steady-state figures marked.
#[test]
fn a_steady_state_window_in_the_transient_is_warned_of_and_marked() {
    let dir = common::temp_dir("steady-state");
    std::fs::write(dir.join("a.toml"), coarse()).unwrap();
    let o = mecanum(
        &[
            "run",
            "a.toml",
            "--controller",
            "stsmc",
            "--t-end",
            "20",
            "--out",
            "short",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: nominal with stsmc: the steady-state window opens at 4.00 s, before the run settled"),
        "{err}"
    );
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(out.contains("(*) measured in the transient"), "{out}");
    let row = out.lines().find(|l| l.starts_with("| nominal")).unwrap();
    assert!(row.contains('*'), "{row}");
    // 30 s: the window from 20 s opens after the settle, with no warning.
    let o = mecanum(
        &[
            "run",
            "a.toml",
            "--controller",
            "stsmc",
            "--t-end",
            "30",
            "--out",
            "long",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("steady-state window"),
        "{}",
        stderr(&o)
    );
    assert!(!String::from_utf8_lossy(&o.stdout).contains('*'));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `sweep --samples` runs the first draws in place of the file's count, and
/// refuses a count out of range (issue 35, item 11).
#[test]
fn sweep_samples_override_the_files_count() {
    let dir = common::temp_dir("samples");
    std::fs::write(dir.join("a.toml"), coarse()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"a.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 200\nseed = 1\n",
    )
    .unwrap();
    let o = mecanum(
        &[
            "sweep",
            "sweep.toml",
            "--samples",
            "3",
            "--t-end",
            "1",
            "--out",
            "s",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = std::fs::read_to_string(dir.join("s/runs.jsonl")).unwrap();
    assert_eq!(rows.lines().count(), 3, "{rows}");
    for bad in ["0", "1000001"] {
        let o = mecanum(
            &["sweep", "sweep.toml", "--samples", bad, "--out", "bad"],
            &dir,
        );
        assert_refused(&o, &["--samples", "between 1 and 1000000"]);
        assert!(!dir.join("bad").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
