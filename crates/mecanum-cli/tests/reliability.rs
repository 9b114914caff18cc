//! Adversarial inputs and faults: bounded work and memory, nothing written
//! outside `--out` or over an input, one command per output directory, honest
//! merges and exit codes. Each test is named after the defect it guards.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{assert_refused, failing_scenario, mecanum, nominal, short, stderr};

#[test]
fn a_huge_horizon_is_refused_up_front_with_its_step_count() {
    let dir = common::temp_dir("horizon");
    let text = nominal().replace("t_end = 100.0", "t_end = 1e7");
    std::fs::write(dir.join("long.toml"), &text).unwrap();
    let started = Instant::now();
    let o = mecanum(&["run", "long.toml", "--out", "out"], &dir);
    assert_refused(&o, &["1.000e11 steps", "days", "--allow-long"]);
    assert!(!dir.join("out").exists(), "nothing may be written");
    // `check` reports what `run` refuses, and accepts it with --allow-long
    // (and --allow-large for its trace).
    assert_refused(&mecanum(&["check", "long.toml"], &dir), &["steps"]);
    let o = mecanum(
        &["check", "long.toml", "--allow-long", "--allow-large"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // reproduce's flags and the step study go through the same check.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let out = dir.join("r");
    let out = out.to_str().unwrap();
    let o = mecanum(
        &["reproduce", "--t-end", "1e9", "--dt", "1e-3", "--out", out],
        Path::new(root),
    );
    assert_refused(&o, &["1.000e12 steps"]);
    let o = mecanum(
        &["reproduce", "--step-study", "1e-6", "--out", out],
        Path::new(root),
    );
    assert_refused(&o, &["steps", "--allow-long"]);
    assert!(!Path::new(out).exists());
    assert!(started.elapsed() < Duration::from_secs(30));
    // A sweep override of the horizon, too.
    std::fs::write(dir.join("base.toml"), short()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n[overrides]\n\"simulation.t_end\" = 1e7\n",
    )
    .unwrap();
    assert_refused(
        &mecanum(&["sweep", "sweep.toml", "--out", "sw"], &dir),
        &["steps"],
    );
    // And a replay of a two-row log that spans 1e9 s.
    std::fs::write(
        dir.join("log.csv"),
        "t,tau1,tau2,tau3,tau4\n0,0,0,0,0\n1e9,0,0,0,0\n",
    )
    .unwrap();
    assert_refused(
        &mecanum(
            &["replay", "--torques", "log.csv", "--out", "trace.csv"],
            &dir,
        ),
        &["steps"],
    );
    assert!(!dir.join("trace.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_endless_input_is_read_through_the_size_limit() {
    let dir = common::temp_dir("endless");
    let started = Instant::now();
    let o = mecanum(&["run", "/dev/zero", "--out", "out"], &dir);
    assert_refused(&o, &["/dev/zero", "more than 16777216 bytes"]);
    assert!(started.elapsed() < Duration::from_secs(20));
    // A read error names the file, with no made-up position.
    let o = mecanum(&["run", "missing.toml", "--out", "out"], &dir);
    let e = stderr(&o);
    assert!(
        e.contains("missing.toml: cannot read") && !e.contains(":0:0"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_wide_detail_window_and_too_many_threads_are_refused() {
    let dir = common::temp_dir("bounds");
    let text = nominal().replace(
        "detail_window = [60.0, 62.0]",
        "detail_window = [0.0, 100.0]",
    );
    std::fs::write(dir.join("s.toml"), text).unwrap();
    assert_refused(
        &mecanum(&["run", "s.toml", "--out", "out"], &dir),
        &[
            "simulation.detail_window",
            "1.000e6 steps",
            "at most 100000",
        ],
    );
    std::fs::write(dir.join("base.toml"), short()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n",
    )
    .unwrap();
    assert_refused(
        &mecanum(
            &["sweep", "sweep.toml", "--threads", "100000", "--out", "sw"],
            &dir,
        ),
        &["--threads 100000", "at most 256"],
    );
    assert!(!dir.join("sw").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scenario_name_cannot_write_outside_the_output_directory() {
    let dir = common::temp_dir("name");
    for name in ["../../x", "/tmp/evil", "a b", ".hidden", ""] {
        let text = short().replace("name = \"nominal\"", &format!("name = {name:?}"));
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let o = mecanum(&["run", "s.toml", "--out", "out"], &dir);
        assert_refused(&o, &["`name`", "letters, digits"]);
    }
    assert!(!dir.join("out").exists());
    assert!(!dir.parent().unwrap().join("x-fxafc-g.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_never_overwrites_its_input_or_an_existing_output() {
    let dir = common::temp_dir("replay-out");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let log = "t,tau1,tau2,tau3,tau4\n0,1,1,1,1\n0.5,0,0,0,0\n1,0,0,0,0\n";
    std::fs::write(dir.join("log.csv"), log).unwrap();
    for out in ["log.csv", "./log.csv", "sub/../log.csv"] {
        let o = mecanum(&["replay", "--torques", "log.csv", "--out", out], &dir);
        assert_refused(&o, &["an input of this command"]);
    }
    assert_eq!(std::fs::read_to_string(dir.join("log.csv")).unwrap(), log);
    std::fs::write(dir.join("old.csv"), "mine").unwrap();
    let o = mecanum(
        &["replay", "--torques", "log.csv", "--out", "old.csv"],
        &dir,
    );
    assert_refused(&o, &["exists", "--force"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("old.csv")).unwrap(),
        "mine"
    );
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "log.csv",
            "--out",
            "old.csv",
            "--force",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Conflicting flags are refused, not ignored.
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "log.csv",
            "--scenario",
            "s.toml",
            "--torque-limit",
            "5",
            "--out",
            "t.csv",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "log.csv",
            "--torque-limit",
            "inf",
            "--out",
            "t.csv",
        ],
        &dir,
    );
    assert_refused(&o, &["finite"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_diverging_replay_exits_1_and_keeps_its_rows_as_partial() {
    let dir = common::temp_dir("replay-nan");
    std::fs::write(
        dir.join("log.csv"),
        "t,tau1,tau2,tau3,tau4\n0,1e308,1e308,1e308,1e308\n10,0,0,0,0\n",
    )
    .unwrap();
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "log.csv",
            "--torque-limit",
            "1e308",
            "--friction",
            "none",
            "--out",
            "t.csv",
        ],
        &dir,
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("diverged at t = ") && e.contains("became non-finite"),
        "{e}"
    );
    assert!(
        !dir.join("t.csv").exists(),
        "a diverged replay must not look whole"
    );
    let partial = std::fs::read_to_string(dir.join("t.partial.csv")).unwrap();
    assert!(!partial.contains("NaN"), "{partial}");
    assert!(!dir.join("t.csv.tmp").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_locked_output_directory_is_refused() {
    let dir = common::temp_dir("lock");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let held = mecanum_sim::files::writers::lock_output_directory(&dir.join("out")).unwrap();
    let o = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    assert_refused(&o, &["in use by another mecanum command"]);
    std::fs::write(dir.join("base.toml"), short()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n",
    )
    .unwrap();
    let o = mecanum(&["sweep", "sweep.toml", "--out", "out"], &dir);
    assert_refused(&o, &["in use"]);
    drop(held);
    let o = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    // A file or a dangling link as --out is named for what it is.
    std::fs::write(dir.join("afile"), "x").unwrap();
    assert_refused(
        &mecanum(&["run", "s.toml", "--out", "afile"], &dir),
        &["is a file"],
    );
    std::os::unix::fs::symlink(dir.join("nowhere"), dir.join("link")).unwrap();
    assert_refused(
        &mecanum(&["run", "s.toml", "--out", "link"], &dir),
        &["symbolic link", "does not exist"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn force_after_a_failed_run_leaves_only_the_partial_trace() {
    let dir = common::temp_dir("force-partial");
    std::fs::write(dir.join("ok.toml"), short()).unwrap();
    std::fs::write(dir.join("fail.toml"), failing_scenario()).unwrap();
    assert!(
        mecanum(&["run", "ok.toml", "--out", "out"], &dir)
            .status
            .success()
    );
    assert!(dir.join("out/nominal-fxafc-g.csv").exists());
    let o = mecanum(&["run", "fail.toml", "--out", "out", "--force"], &dir);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(dir.join("out/nominal-fxafc-g.partial.csv").exists());
    assert!(
        !dir.join("out/nominal-fxafc-g.csv").exists(),
        "the old complete trace must go"
    );
    // And the other way round.
    assert!(
        mecanum(&["run", "ok.toml", "--out", "out", "--force"], &dir)
            .status
            .success()
    );
    assert!(dir.join("out/nominal-fxafc-g.csv").exists());
    assert!(!dir.join("out/nominal-fxafc-g.partial.csv").exists());
    assert!(!dir.join("out/nominal-fxafc-g.partial.reason.txt").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_merge_refuses_shards_whose_rows_do_not_match_their_manifest() {
    let dir = common::temp_dir("merge");
    std::fs::write(dir.join("base.toml"), short()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 4\nseed = 1\n[[parameter]]\nkey = \"mismatch.mass\"\ndistribution = \"uniform\"\nlow = 0.9\nhigh = 1.1\n",
    )
    .unwrap();
    for k in ["1/2", "2/2"] {
        let out = format!("s{}", &k[..1]);
        let o = mecanum(&["sweep", "sweep.toml", "--shard", k, "--out", &out], &dir);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert!(
        mecanum(&["sweep-merge", "s1", "s2", "--out", "m"], &dir)
            .status
            .success()
    );
    let runs = std::fs::read_to_string(dir.join("s1/runs.jsonl")).unwrap();
    let first = runs.lines().next().unwrap().to_string();
    let other = std::fs::read_to_string(dir.join("s2/runs.jsonl")).unwrap();
    for (case, text, word) in [
        ("emptied", String::new(), "has 0 of the 2 runs"),
        ("duplicated", format!("{runs}{first}\n"), "twice"),
        ("foreign", format!("{runs}{other}"), "not in shard 1/2"),
    ] {
        std::fs::write(dir.join("s1/runs.jsonl"), &text).unwrap();
        let o = mecanum(&["sweep-merge", "s1", "s2", "--out", "m2", "--force"], &dir);
        assert_refused(&o, &[word]);
        assert!(
            !dir.join("m2/runs.jsonl").exists(),
            "{case}: nothing merged"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn messages_give_huge_numbers_in_scientific_notation_and_name_the_key() {
    let dir = common::temp_dir("numbers");
    let text = short().replace("mass = 8.0", "mass = 1e20");
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let o = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    assert_refused(&o, &["robot.mass", "1e20", "numerically singular"]);
    let text = short().replace("mass = 8.0", "mass = -1e300");
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let o = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    assert_refused(&o, &["robot.mass", "-1e300"]);
    assert!(!stderr(&o).contains("000000000000"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzzy_sets_out_of_order_or_too_narrow_are_refused() {
    let dir = common::temp_dir("fuzzy");
    let centres =
        "centres = [[-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]";
    let spreads = "spreads = [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]";
    for (bad, key, word) in [
        (
            short().replacen(centres, "centres = [[1.0, 0.0, -1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]", 1),
            "controllers.fxafc-g.fuzzy.centres",
            "strictly increasing",
        ),
        (
            short().replacen(centres, "centres = [[-1.0, 0.0, 0.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]", 1),
            "controllers.fxafc-g.fuzzy.centres",
            "strictly increasing",
        ),
        (
            short().replacen(spreads, "spreads = [[1e-300, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]", 1),
            "controllers.fxafc-g.fuzzy.spreads",
            "below 1e-6",
        ),
    ] {
        std::fs::write(dir.join("s.toml"), bad).unwrap();
        assert_refused(&mecanum(&["run", "s.toml", "--out", "out"], &dir), &[key, word]);
        assert_refused(&mecanum(&["check", "s.toml"], &dir), &[key]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
