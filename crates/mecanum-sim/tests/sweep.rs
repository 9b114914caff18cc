//! Sweeps: determinism across threads, shards that merge into the full
//! sweep byte for byte, and a killed sweep that resumes to the same files.

use std::path::{Path, PathBuf};

use mecanum_sim::studies::sweep::{
    RunOptions, Shard, Sweep, SweepOutcome, merge_shards, run_sweep,
};

fn workdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mecanum-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small sweep: 9 samples x 3 controllers of 2 s at 1 kHz, noisy sensor.
fn small_sweep(dir: &Path) -> Sweep {
    let scenario = mecanum_sim::studies::bench::shipped_path("paper-disturbed-1khz.toml");
    let text = format!(
        r#"
scenario = "{}"
controllers = ["fxafc-g", "fxafc", "stsmc"]
samples = 9
seed = 7

[overrides]
"simulation.t_end" = 2.0
"simulation.dt" = 1e-3
"simulation.steady_state_from" = 1.0
"simulation.detail_window" = [0.0, 0.1]

[[parameter]]
key = "mismatch.friction"
distribution = "log-uniform"
low = 0.5
high = 2.0

[[parameter]]
key = "sensor.pose_noise[0]"
distribution = "uniform"
low = 0.0
high = 2e-3

[[parameter]]
key = "initial.pose[1]"
distribution = "normal"
mean = 0.0
std = 0.3
"#,
        scenario.display()
    );
    let path = dir.join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    Sweep::load(&path).unwrap()
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    ["runs.jsonl", "runs.csv", "summary.json", "summary.md"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(dir.join(f)).unwrap()))
        .collect()
}

fn complete(sweep: &Sweep, shard: Shard, dir: &Path, options: &RunOptions<'_>) {
    match run_sweep(sweep, shard, dir, options).unwrap() {
        SweepOutcome::Complete { .. } => {}
        SweepOutcome::Stopped { done, total } => panic!("stopped at {done}/{total}"),
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

#[test]
fn shards_resume_and_threads_give_the_same_files() {
    let root = workdir("all");
    let sweep = small_sweep(&root);
    let full = root.join("full");
    pool(2).install(|| complete(&sweep, Shard::WHOLE, &full, &RunOptions::default()));
    let reference = files(&full);
    let rows = std::fs::read_to_string(full.join("runs.jsonl")).unwrap();
    assert_eq!(rows.lines().count(), 27);

    // One thread instead of two.
    let single = root.join("single");
    pool(1).install(|| complete(&sweep, Shard::WHOLE, &single, &RunOptions::default()));
    assert_eq!(files(&single), reference);

    // Three shards, merged.
    let shard_dirs: Vec<PathBuf> = (1..=3).map(|k| root.join(format!("shard{k}"))).collect();
    for (k, dir) in shard_dirs.iter().enumerate() {
        let shard = Shard {
            index: k as u64 + 1,
            count: 3,
        };
        pool(2).install(|| complete(&sweep, shard, dir, &RunOptions::default()));
    }
    let merged = root.join("merged");
    // Any order of the shard directories.
    let reversed: Vec<PathBuf> = shard_dirs.iter().rev().cloned().collect();
    merge_shards(&reversed, &merged, false).unwrap();
    assert_eq!(files(&merged), reference);
    // A missing shard is refused.
    let err = merge_shards(&shard_dirs[..2], &root.join("partial-merge"), false).unwrap_err();
    assert!(err.to_string().contains("3/3 missing"), "{err}");

    // Killed after 5 runs (then a torn line, as from a kill mid-write), resumed.
    let resumed = root.join("resumed");
    let stopped = pool(2).install(|| {
        run_sweep(
            &sweep,
            Shard::WHOLE,
            &resumed,
            &RunOptions {
                stop_after: Some(5),
                ..RunOptions::default()
            },
        )
        .unwrap()
    });
    assert!(
        matches!(stopped, SweepOutcome::Stopped { done: 5, total: 27 }),
        "{stopped:?}"
    );
    assert!(
        !resumed.join("runs.jsonl").exists(),
        "no final file before the end"
    );
    use std::io::Write;
    let mut journal = std::fs::OpenOptions::new()
        .append(true)
        .open(resumed.join("journal.jsonl"))
        .unwrap();
    journal.write_all(b"{\"sample\": 3, \"contr").unwrap();
    drop(journal);
    let outcome = pool(2)
        .install(|| run_sweep(&sweep, Shard::WHOLE, &resumed, &RunOptions::default()).unwrap());
    match outcome {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 22),
        other => panic!("{other:?}"),
    }
    assert_eq!(files(&resumed), reference);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_directory_of_another_sweep_is_refused() {
    let root = workdir("refuse");
    let sweep = small_sweep(&root);
    let dir = root.join("out");
    complete(
        &sweep,
        Shard { index: 1, count: 9 },
        &dir,
        &RunOptions::default(),
    );
    let err = run_sweep(
        &sweep,
        Shard { index: 2, count: 9 },
        &dir,
        &RunOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("holds another sweep"), "{err}");
    // --force starts over.
    complete(
        &sweep,
        Shard { index: 2, count: 9 },
        &dir,
        &RunOptions {
            force: true,
            ..RunOptions::default()
        },
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn shard_specs() {
    assert_eq!(Shard::parse("3/8").unwrap(), Shard { index: 3, count: 8 });
    for bad in ["3/2", "0/0", "0/3", "1", "a/b", "1/0", "-1/2"] {
        let e = Shard::parse(bad).unwrap_err();
        assert!(e.contains("1 <= K <= N"), "{bad}: {e}");
    }
    // The slices partition the samples.
    let mut all = Vec::new();
    for k in 1..=7 {
        all.extend(Shard { index: k, count: 7 }.range(200));
    }
    assert_eq!(all, (0..200).collect::<Vec<_>>());
}

/// Reliability round 3, case 13: resuming by another spelling of the sweep
/// file's path (another directory, an absolute path) was refused as
/// "another sweep" with the same fingerprint and shard.
#[test]
fn a_sweep_resumes_whatever_the_spelling_of_its_file() {
    let root = workdir("spelling");
    let sweep = small_sweep(&root);
    let out = root.join("out");
    let stopped = pool(1).install(|| {
        run_sweep(
            &sweep,
            Shard::WHOLE,
            &out,
            &RunOptions {
                stop_after: Some(3),
                ..RunOptions::default()
            },
        )
        .unwrap()
    });
    assert!(
        matches!(stopped, SweepOutcome::Stopped { done: 3, .. }),
        "{stopped:?}"
    );
    // The same file by a path spelled otherwise.
    let elsewhere = root.join("sub");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let spelled = elsewhere.join("..").join("sweep.toml");
    let again = Sweep::load(&spelled).unwrap();
    assert_ne!(again.file, sweep.file);
    assert_eq!(again.fingerprint, sweep.fingerprint);
    match pool(2).install(|| run_sweep(&again, Shard::WHOLE, &out, &RunOptions::default()).unwrap())
    {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 24, "only the runs not yet done"),
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// Reliability round 3, case 17: a key both overridden and swept ran with
/// the override silently ignored.
#[test]
fn a_key_both_overridden_and_swept_is_refused() {
    let root = workdir("overridden-and-swept");
    let base = mecanum_sim::studies::bench::shipped_path("paper-disturbed-1khz.toml");
    for (overridden, swept) in [
        ("mismatch.friction", "mismatch.friction"),
        ("sensor.pose_noise[0]", "sensor.pose_noise[0]"),
    ] {
        let value = "1e-3";
        let text = format!(
            "scenario = \"{}\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n[overrides]\n\"{overridden}\" = {value}\n[[parameter]]\nkey = \"{swept}\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 1e-3\n",
            base.display()
        );
        let path = root.join("sweep.toml");
        std::fs::write(&path, text).unwrap();
        let e = Sweep::load(&path).unwrap_err().to_string();
        assert!(
            e.contains("is swept, and [overrides] sets"),
            "{overridden}/{swept}: {e}"
        );
    }
    // Neighbouring keys are fine, and so is an array overridden whole with
    // one element swept (the others keep the override).
    for (overridden, value, swept) in [
        ("mismatch.mass", "1.1", "mismatch.friction"),
        (
            "sensor.pose_noise",
            "[1e-3, 1e-3, 2e-3]",
            "sensor.pose_noise[0]",
        ),
    ] {
        let text = format!(
            "scenario = \"{}\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n[overrides]\n\"{overridden}\" = {value}\n[[parameter]]\nkey = \"{swept}\"\ndistribution = \"uniform\"\nlow = 0.9e-3\nhigh = 1.1e-3\n",
            base.display()
        );
        std::fs::write(root.join("ok.toml"), text).unwrap();
        Sweep::load(&root.join("ok.toml")).unwrap_or_else(|e| panic!("{overridden}/{swept}: {e}"));
    }
    // The shipped sweep files load.
    for shipped in [
        "sweep-disturbed-1khz.toml",
        "beyond/sweep-disturbed-1khz.toml",
    ] {
        Sweep::load(&mecanum_sim::studies::bench::shipped_path(shipped))
            .unwrap_or_else(|e| panic!("{shipped}: {e}"));
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// Reliability round 3, cases 11 and 12: the fingerprint did not cover the
/// pose table's bytes, and a relative table path in `[overrides]` was read
/// from the working directory instead of the sweep file's.
#[test]
fn the_pose_table_is_fingerprinted_and_found_beside_the_sweep_file() {
    let root = workdir("table-fingerprint");
    let scenario = mecanum_sim::studies::bench::shipped_path("custom-path.toml");
    let csv = std::fs::read_to_string(mecanum_sim::studies::bench::shipped_path("custom-path.csv"))
        .unwrap();
    std::fs::write(root.join("mine.csv"), &csv).unwrap();
    let text = format!(
        "scenario = \"{}\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n[overrides]\n\"reference.table.file\" = \"mine.csv\"\n\"simulation.dt\" = 1e-3\n",
        scenario.display()
    );
    // The test's working directory is the crate's, which has no mine.csv.
    assert!(!Path::new("mine.csv").exists());
    let path = root.join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    let loaded = Sweep::load(&path).unwrap();
    // The file read is recorded for the manifest, found beside the sweep file.
    assert_eq!(loaded.inputs.len(), 1);
    assert!(
        Path::new(&loaded.inputs[0].path).starts_with(&root),
        "{:?}",
        loaded.inputs
    );
    let before = loaded.fingerprint;
    assert_eq!(
        Sweep::load(&path).unwrap().fingerprint,
        before,
        "deterministic"
    );
    std::fs::write(root.join("mine.csv"), csv.replacen("\n10,", "\n10.5,", 1)).unwrap();
    let after = Sweep::load(&path).unwrap().fingerprint;
    assert_ne!(after, before, "an edited table is another sweep");
    let _ = std::fs::remove_dir_all(&root);
}

/// Reliability round 3, case 26: an edited journal row of a killed sweep
/// was taken into runs.csv on resume.
#[test]
fn an_edited_journal_row_is_refused_on_resume() {
    let root = workdir("edited-journal");
    let sweep = small_sweep(&root);
    let out = root.join("out");
    let options = RunOptions {
        stop_after: Some(4),
        ..RunOptions::default()
    };
    pool(1).install(|| run_sweep(&sweep, Shard::WHOLE, &out, &options).unwrap());
    let journal = out.join("journal.jsonl");
    let text = std::fs::read_to_string(&journal).unwrap();
    assert_eq!(text.lines().count(), 4);
    assert!(text.lines().all(|l| l.contains("\"check\":\"")), "{text}");
    // A figure edited by hand.
    let edited = text.replacen("\"steps\":", "\"steps\":1", 1);
    assert_ne!(edited, text);
    std::fs::write(&journal, &edited).unwrap();
    let e = pool(1)
        .install(|| run_sweep(&sweep, Shard::WHOLE, &out, &RunOptions::default()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("journal.jsonl line 1 does not match its check"),
        "{e}"
    );
    // A row without a check (an older journal, or one written by hand).
    let unchecked: String = text
        .lines()
        .map(|l| format!("{}}}\n", &l[..l.rfind(",\"check\"").unwrap()]))
        .collect();
    std::fs::write(&journal, unchecked).unwrap();
    let e = pool(1)
        .install(|| run_sweep(&sweep, Shard::WHOLE, &out, &RunOptions::default()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("has no check"), "{e}");
    // The journal as written resumes.
    std::fs::write(&journal, &text).unwrap();
    match pool(2).install(|| run_sweep(&sweep, Shard::WHOLE, &out, &RunOptions::default()).unwrap())
    {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 23),
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn rows_recorded_from_elsewhere_make_the_same_files_and_each_is_written_once() {
    use mecanum_sim::studies::sweep::run::SweepJournal;
    use mecanum_sim::studies::sweep::sample::{draw, run_sample};
    let dir = workdir("journal");
    let sweep = small_sweep(&dir);

    // Shard 1/2's journal, its rows recorded in reverse order, some twice,
    // with rows of the other shard offered too.
    let shard = Shard::parse("1/2").unwrap();
    let out = dir.join("elsewhere");
    let mut journal = SweepJournal::open(&sweep, shard, &out, false).unwrap();
    let pending = journal.pending(&sweep);
    assert_eq!(pending.len() as u64, journal.total());
    assert_eq!(pending.len(), 4 * 3, "samples 0..4 of 9, three controllers");
    let row = |(i, c): (u64, usize)| run_sample(&sweep, &draw(&sweep, i), sweep.controllers[c]);
    for &job in pending.iter().rev() {
        assert!(journal.record(row(job)).unwrap());
    }
    assert!(
        !journal.record(row(pending[0])).unwrap(),
        "a row that arrives twice"
    );
    assert!(
        !journal.record(row((8, 0))).unwrap(),
        "a row of another shard"
    );
    assert_eq!(journal.done(), 12);
    assert!(journal.pending(&sweep).is_empty());
    drop(journal);
    // The CLI's run on the directory finds every run journaled and writes
    // the files one run of the shard writes.
    let SweepOutcome::Complete { ran, .. } =
        run_sweep(&sweep, shard, &out, &RunOptions::default()).unwrap()
    else {
        panic!("not complete");
    };
    assert_eq!(ran, 0);
    complete(&sweep, shard, &dir.join("shard"), &RunOptions::default());
    assert_eq!(files(&out), files(&dir.join("shard")));
    let lines = std::fs::read_to_string(out.join("journal.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 12);
}
