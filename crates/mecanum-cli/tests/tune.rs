//! `mecanum tune`: deterministic for a seed, resumable after a kill with
//! the same result, and a bad tuning file refused with its key named.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{assert_refused, mecanum, temp_dir};

/// The shipped tuning sweep (absolute, so a tuning file anywhere finds it).
fn tuning_sweep() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/deploy/sweep-tuning.toml")
        .display()
        .to_string()
}

/// A small FXAFC-G tuning: 3 samples, 2 gains, 7 generations of 6.
fn small_tuning(extra: &str) -> String {
    format!(
        r#"sweep = {:?}
controller = "fxafc-g"
samples = 3
seed = 11
population = 6
max_evaluations = 43
{extra}
[[parameter]]
key = "controllers.fxafc-g.gains.a_velocity"
low = 1.0
high = 300.0
scale = "log"

[[parameter]]
key = "controllers.fxafc-g.pose_filter.bandwidth"
low = 0.5
high = 100.0
scale = "log"

[objective]
failure_penalty = 100.0
[[objective.minimize]]
metric = "chattering_tv_rate"
statistic = "p50"
unit = 1000.0
[[objective.constraint]]
metric = "ss_sat_fraction"
statistic = "max"
max = 0.5
"#,
        tuning_sweep()
    )
}

fn tune(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["tune", "tuning.toml", "--t-end", "8"];
    all.extend_from_slice(args);
    mecanum(&all, dir)
}

/// How many candidates a finished tuning answered without running them.
fn answered(o: &std::process::Output) -> u64 {
    let said = String::from_utf8_lossy(&o.stdout);
    let (before, _) = said
        .split_once(" more answered from the journal")
        .unwrap_or_else(|| panic!("{said}"));
    before.rsplit('(').next().unwrap().parse().unwrap()
}

fn read(path: PathBuf) -> String {
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn tuning_is_deterministic_for_a_seed_and_resumes_after_a_kill_with_the_same_result() {
    let dir = temp_dir("deterministic");
    std::fs::write(dir.join("tuning.toml"), small_tuning("")).unwrap();
    let first = tune(&dir, &["--out", "a", "--threads", "2"]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let reference = read(dir.join("a/tune.json"));
    let record: serde_json::Value = serde_json::from_str(&reference).unwrap();
    let evaluations = record["evaluations"].as_array().unwrap();
    assert!(evaluations.len() >= 43, "{}", evaluations.len());
    let start = record["start"]["score"]["objective"].as_f64().unwrap();
    let best = record["best"]["score"]["objective"].as_f64().unwrap();
    assert!(
        best < start,
        "the search found nothing better than the start: {best} vs {start}"
    );

    // Another thread count: the same candidates, scores and best.
    let one_thread = tune(&dir, &["--out", "b", "--threads", "1"]);
    assert!(one_thread.status.success());
    assert_eq!(read(dir.join("b/tune.json")), reference);

    // Killed mid-search, then run again on the same directory.
    let mut child = common::command()
        .args(["tune", "tuning.toml", "--t-end", "8", "--out", "c"])
        .current_dir(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let journal = dir.join("c/tune-journal.jsonl");
    let started = Instant::now();
    let lines = |p: &Path| std::fs::read_to_string(p).map_or(0, |t| t.lines().count());
    while lines(&journal) < 12 && started.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let journaled = lines(&journal);
    assert!(
        !dir.join("c/tune.json").exists(),
        "the search ended before the kill ({journaled} lines): make it longer"
    );
    assert!(journaled >= 12);
    let resumed = tune(&dir, &["--out", "c"]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(read(dir.join("c/tune.json")), reference);
    assert!(answered(&resumed) > 0);

    // The best scenario runs as it is, with the best values in it.
    let best_toml = read(dir.join("a/best.toml"));
    let best_value = record["best"]["values"][0].as_f64().unwrap();
    assert!(best_toml.contains(&format!("{best_value}")), "{best_toml}");
    let run = mecanum(
        &["run", "a/best.toml", "--t-end", "1", "--out", "run"],
        &dir,
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for name in ["tune.md", "tune-convergence.png", "tune-convergence.svg"] {
        assert!(dir.join("a").join(name).exists(), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_tuning_file_is_refused_with_the_key_named() {
    let dir = temp_dir("bad");
    let good = small_tuning("");
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            good.replace("metric = \"chattering_tv_rate\"", "metric = \"tv\""),
            vec![
                "objective.minimize[0].metric",
                "unknown metric \"tv\"",
                "chattering_tv_rate",
            ],
        ),
        (
            good.replace("low = 0.5", "low = 0.0"),
            vec!["parameter[1].low", "log scale needs low > 0"],
        ),
        (
            good.replace("gains.a_velocity", "gains.a_velocty"),
            vec!["parameter[0].key", "a_velocty"],
        ),
        (
            good.replace("controllers.fxafc-g.pose_filter.bandwidth", "mismatch.mass"),
            vec!["parameter[1].key", "drawn by the sweep"],
        ),
        (
            good.replace("samples = 3", "samples = 65"),
            vec!["samples", "64 samples"],
        ),
        (
            good.replace("controller = \"fxafc-g\"", "controller = \"pid\""),
            vec!["controller", "pid"],
        ),
        (
            good.replace("max_evaluations = 43", "max_evaluations = 43\nbudget = 3"),
            vec!["unknown field `budget`"],
        ),
        (
            good.replace("high = 300.0", "high = 50.0"),
            vec!["parameter[0].low", "start 100", "outside [1, 50]"],
        ),
    ];
    for (text, words) in cases {
        std::fs::write(dir.join("tuning.toml"), &text).unwrap();
        let o = tune(&dir, &["--out", "out"]);
        assert_refused(&o, &words);
        assert!(!dir.join("out/tune-journal.jsonl").exists(), "{words:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_tuning_files_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = temp_dir("shipped");
    for name in ["tune-stsmc", "tune-fxafc-g"] {
        let out = dir.join(name);
        let file = format!("scenarios/deploy/{name}.toml");
        let tune_for = |budget: &str| {
            let o = mecanum(
                &[
                    "tune",
                    &file,
                    "--max-evaluations",
                    budget,
                    "--t-end",
                    "2",
                    "--out",
                    out.to_str().unwrap(),
                ],
                &root,
            );
            assert!(
                o.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            o
        };
        // Both files' populations (10, 12) fit a budget of 13.
        tune_for("13");
        let record: serde_json::Value = serde_json::from_str(&read(out.join("tune.json"))).unwrap();
        // The budget counts candidates, the start included, not whole generations.
        assert_eq!(
            record["evaluations"].as_array().unwrap().len(),
            13,
            "{name}"
        );
        // A larger budget on the same directory goes on from the journal.
        assert!(answered(&tune_for("30")) >= 13, "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `tune --scenario`: the tuning file's search on another base scenario
/// (the model `identify` wrote, say): `best.toml` is built on it; a
/// missing file, or one the sweep's draws do not fit (scenario A has no
/// disturbance to draw), is refused by name before anything is written.
#[test]
fn a_tuning_runs_on_the_scenario_given_in_place_of_its_sweeps_base() {
    let dir = temp_dir("on-scenario");
    std::fs::write(dir.join("tuning.toml"), small_tuning("")).unwrap();
    let shipped = |name: &str| {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name)
    };
    let base = shipped("deploy/disturbed.toml");
    let o = tune(
        &dir,
        &[
            "--scenario",
            base.to_str().unwrap(),
            "--max-evaluations",
            "6",
            "--out",
            "t",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let best: toml::Table = toml::from_str(&read(dir.join("t/best.toml"))).unwrap();
    assert_eq!(best["name"].as_str(), Some("deploy-disturbed"), "{best:#?}");
    // The sweep's own base is paper scenario B's: without --scenario the
    // best scenario is built on it.
    let o = tune(&dir, &["--max-evaluations", "6", "--out", "u"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let own: toml::Table = toml::from_str(&read(dir.join("u/best.toml"))).unwrap();
    assert_ne!(own["name"], best["name"]);

    let o = tune(&dir, &["--scenario", "no-such.toml", "--out", "v"]);
    assert_refused(&o, &["--scenario no-such.toml", "cannot read"]);
    let without = shipped("identify/robot.toml");
    let o = tune(
        &dir,
        &["--scenario", without.to_str().unwrap(), "--out", "v"],
    );
    assert_refused(&o, &["disturbance.sinusoids[0]", "is empty"]);
    assert!(!dir.join("v").exists());
}
