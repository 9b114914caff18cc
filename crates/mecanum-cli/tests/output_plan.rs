//! Cases 7 to 10 of the third reliability round: what a command writes is
//! named before it runs (`mecanum_sim::files::output_plan::OutputPlan`), never shares a
//! path with another output or an input, is bounded in size, and `--force`
//! replaces exactly what an earlier command wrote.

mod common;

use std::path::Path;

use common::{assert_refused, mecanum, short, stderr};

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with(".mecanum"))
        .collect();
    names.sort();
    names
}

/// Case 7: a record interval of 1e-4 s over 1000 s wrote a 7.2 GB trace
/// with no warning. The size is estimated up front; `check` reports it.
#[test]
fn a_trace_too_large_to_write_is_refused_before_anything_runs() {
    let dir = common::temp_dir("large-trace");
    let big = short()
        .replace("t_end = 1.0", "t_end = 1000.0")
        .replace("dt = 1e-3", "dt = 1e-4")
        .replace("record_interval = 0.01", "record_interval = 1e-4");
    assert_ne!(big, short());
    std::fs::write(dir.join("big.toml"), &big).unwrap();
    for args in [
        vec!["run", "big.toml", "--controller", "stsmc", "--out", "r"],
        vec![
            "compare",
            "big.toml",
            "--controllers",
            "stsmc",
            "--out",
            "c",
        ],
        vec!["check", "big.toml"],
    ] {
        let o = mecanum(&args, &dir);
        assert_refused(&o, &["1.000e7 rows", "8.0 GB", "--allow-large"]);
    }
    // reproduce counts the traces of all its runs.
    let o = mecanum(&["reproduce", "--nominal", "big.toml", "--out", "p"], &dir);
    assert_refused(&o, &["rows", "GB of trace files", "--allow-large"]);
    for out in ["r", "c", "p"] {
        assert!(!dir.join(out).exists(), "{out} was created");
    }
    // Runs count together: three controllers of 0.8 GB each.
    let four = short()
        .replace("t_end = 1.0", "t_end = 1000.0")
        .replace("record_interval = 0.01", "record_interval = 1e-3");
    std::fs::write(dir.join("four.toml"), &four).unwrap();
    let o = mecanum(&["compare", "four.toml", "--out", "c4"], &dir);
    assert_refused(&o, &["GB", "--allow-large"]);
    // check says how large a trace is when it is fine.
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let o = mecanum(&["check", "s.toml"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("writes a trace of 101 rows, about 80.8 kB"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 8, second half: two outputs of one command must never share a path
/// (checked where the names are made, before anything runs).
#[test]
fn two_outputs_of_one_command_never_share_a_path() {
    let dir = common::temp_dir("shared-path");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let upper = short().replacen("name = \"nominal\"", "name = \"NOMINAL\"", 1);
    assert_ne!(upper, short());
    std::fs::write(dir.join("upper.toml"), upper).unwrap();
    // The same scenario as A and B of reproduce.
    let o = mecanum(
        &[
            "reproduce",
            "--nominal",
            "s.toml",
            "--disturbed",
            "s.toml",
            "--out",
            "p",
        ],
        &dir,
    );
    assert_refused(&o, &["nominal-fxafc-g.csv", "two outputs"]);
    assert!(!dir.join("p").exists());
    // Names that differ only in case collide on macOS and Windows.
    let o = mecanum(
        &[
            "compare",
            "s.toml",
            "upper.toml",
            "--controllers",
            "stsmc",
            "--out",
            "c",
        ],
        &dir,
    );
    assert_refused(&o, &["two outputs", "nominal-"]);
    assert!(!dir.join("c").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 9: no command writes over one of its inputs, `--force` or not.
#[test]
fn no_command_writes_over_its_inputs() {
    let dir = common::temp_dir("inputs");
    let table = "t,x,y,theta\n0,0,0,0\n0.4,0.1,0.1,0\n0.7,0.2,0.1,0\n1,0.4,0.1,0\n";
    let with_table = |file: &str| {
        let text = short();
        let start = text.find("[reference.lemniscate]").unwrap();
        let end = text[start..]
            .find("\n[")
            .map_or(text.len(), |k| start + k + 1);
        format!(
            "{}[reference.table]\nfile = \"{file}\"\n{}",
            &text[..start],
            &text[end..]
        )
    };
    // The table named like run's trace, in the output directory.
    std::fs::write(dir.join("nominal-fxafc-g.csv"), table).unwrap();
    std::fs::write(dir.join("s.toml"), with_table("nominal-fxafc-g.csv")).unwrap();
    for force in [false, true] {
        let mut args = vec!["run", "s.toml", "--out", "."];
        if force {
            args.push("--force");
        }
        let o = mecanum(&args, &dir);
        assert_refused(&o, &["nominal-fxafc-g.csv", "an input of this command"]);
    }
    // ... and through a symbolic link to the directory, by compare.
    std::os::unix::fs::symlink(&dir, dir.join("link")).unwrap();
    let o = mecanum(
        &[
            "compare",
            "s.toml",
            "--controllers",
            "fxafc-g",
            "--out",
            "link",
            "--force",
        ],
        &dir,
    );
    assert_refused(&o, &["an input of this command"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("nominal-fxafc-g.csv")).unwrap(),
        table
    );
    // The scenario itself named like an output of ablate.
    std::fs::write(dir.join("ablation.md"), short()).unwrap();
    let o = mecanum(&["ablate", "ablation.md", "--out", ".", "--force"], &dir);
    assert_refused(&o, &["ablation.md", "an input of this command"]);
    // A replay into its own scenario file or its table.
    std::fs::write(
        dir.join("log.csv"),
        "t,tau1,tau2,tau3,tau4\n0,0,0,0,0\n0.1,0,0,0,0\n",
    )
    .unwrap();
    for out in ["s.toml", "./nominal-fxafc-g.csv"] {
        let o = mecanum(
            &[
                "replay",
                "--torques",
                "log.csv",
                "--scenario",
                "s.toml",
                "--out",
                out,
                "--force",
            ],
            &dir,
        );
        assert_refused(&o, &["an input of this command"]);
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("nominal-fxafc-g.csv")).unwrap(),
        table
    );
    // A merge into one of its shards.
    let sweep_dir = dir.join("sweep");
    std::fs::create_dir_all(&sweep_dir).unwrap();
    std::fs::write(sweep_dir.join("base.toml"), short()).unwrap();
    std::fs::write(
        sweep_dir.join("sweep.toml"),
        "scenario = \"base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n",
    )
    .unwrap();
    for shard in ["1/2", "2/2"] {
        let out = format!("sh{}", &shard[..1]);
        let o = mecanum(
            &["sweep", "sweep.toml", "--shard", shard, "--out", &out],
            &sweep_dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let before = std::fs::read(sweep_dir.join("sh1/runs.jsonl")).unwrap();
    for out in ["sh1", "./sh1/", "sh2/../sh1"] {
        let o = mecanum(
            &["sweep-merge", "sh1", "sh2", "--out", out, "--force"],
            &sweep_dir,
        );
        assert_refused(&o, &["is the input directory"]);
    }
    assert_eq!(
        std::fs::read(sweep_dir.join("sh1/runs.jsonl")).unwrap(),
        before
    );
    // A sweep whose output directory holds its own base scenario under an output's name.
    std::fs::write(sweep_dir.join("runs.csv"), short()).unwrap();
    std::fs::write(
        sweep_dir.join("self.toml"),
        "scenario = \"runs.csv\"\ncontrollers = [\"stsmc\"]\nsamples = 1\nseed = 1\n",
    )
    .unwrap();
    let o = mecanum(&["sweep", "self.toml", "--out", ".", "--force"], &sweep_dir);
    assert_refused(&o, &["runs.csv", "an input of this command"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 10: after `--force` or a kill, files of an earlier run stayed
/// beside the new results. `--force` removes what the earlier command wrote
/// (and its temporary files), says so, and keeps the user's own files.
#[test]
fn force_replaces_exactly_what_an_earlier_command_wrote() {
    let dir = common::temp_dir("force");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let o = mecanum(
        &[
            "compare",
            "s.toml",
            "--controllers",
            "fxafc,stsmc",
            "--out",
            "c",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("c/nominal-fxafc.csv").exists());
    // A kill leaves a temporary file; the user keeps notes beside the results.
    std::fs::write(dir.join("c/nominal-stsmc.csv.tmp"), "half").unwrap();
    std::fs::write(dir.join("c/notes.txt"), "mine").unwrap();
    let o = mecanum(
        &[
            "compare",
            "s.toml",
            "--controllers",
            "stsmc",
            "--out",
            "c",
            "--force",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--force: removed"), "{e}");
    assert!(
        e.contains("nominal-fxafc.csv") && e.contains("nominal-stsmc.csv.tmp"),
        "{e}"
    );
    assert_eq!(
        files(&dir.join("c")),
        [
            "compare.json",
            "compare.md",
            "nominal-errors.png",
            "nominal-errors.svg",
            "nominal-grip.png",
            "nominal-grip.svg",
            "nominal-stsmc.csv",
            "nominal-torques.png",
            "nominal-torques.svg",
            "notes.txt",
        ]
    );
    // Another command into the same directory removes compare's files too.
    let run_again = || {
        let o = mecanum(
            &[
                "run",
                "s.toml",
                "--controller",
                "stsmc",
                "--out",
                "c",
                "--force",
            ],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run_again();
    assert_eq!(
        files(&dir.join("c")),
        [
            "metrics.json",
            "nominal-stsmc-errors.png",
            "nominal-stsmc-errors.svg",
            "nominal-stsmc-path.png",
            "nominal-stsmc-path.svg",
            "nominal-stsmc-torques.png",
            "nominal-stsmc-torques.svg",
            "nominal-stsmc.csv",
            "notes.txt",
        ]
    );
    // An edited record cannot make --force remove anything outside the directory.
    std::fs::write(dir.join("keep.txt"), "outside").unwrap();
    let record = dir.join("c/.mecanum-outputs");
    let mut text = std::fs::read_to_string(&record).unwrap();
    assert!(text.contains("metrics.json\n"), "{text}");
    text.push_str("../keep.txt\n/etc/hostname\n");
    std::fs::write(&record, text).unwrap();
    run_again();
    assert!(dir.join("keep.txt").exists());
    // Every file a command writes is in its record (the plan is complete).
    let recorded = std::fs::read_to_string(&record).unwrap();
    for name in files(&dir.join("c")) {
        assert!(
            name == "notes.txt" || recorded.contains(&format!("{name}\n")),
            "{name} not recorded"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
