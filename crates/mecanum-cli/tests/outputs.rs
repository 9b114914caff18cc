//! Outputs: the same scenario gives byte-identical files on every run and for
//! any number of threads; an interrupted `reproduce` leaves complete files or
//! none (no temporary file, no truncated CSV).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn reproduce(out: &Path, threads: &str, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mecanum"));
    c.args(["reproduce", "--out"])
        .arg(out)
        .args(extra)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c
}

/// Every file of a results directory; timing fields removed from the metrics.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let mut bytes = std::fs::read(&p).unwrap();
            if name == "metrics.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                for run in v["runs"].as_array_mut().unwrap() {
                    let run = run.as_object_mut().unwrap();
                    assert!(run.remove("wall_time_s").is_some());
                    assert!(run.remove("steps_per_s").is_some());
                }
                bytes = serde_json::to_vec(&v).unwrap();
            }
            if name == "metrics.md" {
                // The last column is the wall time.
                let text = String::from_utf8(bytes).unwrap();
                let stripped: Vec<String> = text
                    .lines()
                    .map(|l| l.rsplitn(3, '|').nth(2).unwrap_or(l).to_string())
                    .collect();
                bytes = stripped.join("\n").into_bytes();
            }
            (name, bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn reproduce_is_byte_identical_across_runs_and_thread_counts() {
    let args = ["--dt", "1e-3", "--t-end", "10"];
    let dirs: Vec<PathBuf> = ["one-a", "one-b", "two"]
        .iter()
        .map(|n| common::temp_dir(n))
        .collect();
    for (dir, threads) in dirs.iter().zip(["1", "1", "2"]) {
        let status = reproduce(dir, threads, &args).output().unwrap();
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
    }
    let reference = contents(&dirs[0]);
    // Traces, metrics, claims and figures (PNG and SVG) are all compared.
    assert!(
        reference.len() >= 6 + 3 + 12,
        "{:?}",
        reference.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert_eq!(contents(&dirs[1]), reference, "two runs differ");
    assert_eq!(contents(&dirs[2]), reference, "1 and 2 threads differ");
    for d in dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// True if a CSV file is complete: parses, every row has the header's width, ends with a newline.
fn complete_csv(path: &Path) -> bool {
    let bytes = std::fs::read(path).unwrap();
    if !bytes.ends_with(b"\n") {
        return false;
    }
    let mut reader = csv::Reader::from_reader(&bytes[..]);
    let width = reader.headers().map(|h| h.len()).unwrap_or(0);
    width > 0
        && reader
            .records()
            .all(|r| r.map(|r| r.len() == width).unwrap_or(false))
}

/// When the test sends SIGINT to `reproduce`.
#[derive(Clone, Copy, Debug)]
enum Moment {
    /// This long after the start (while the runs are computed).
    AfterStart(u64),
    /// This long after the first figure file (or its temporary) appears,
    /// that is while figures are being encoded and written.
    AfterFirstFigure(u64),
}

/// Waits until `moment`, or until the child has exited.
fn wait_for(moment: Moment, dir: &Path, child: &mut std::process::Child) {
    match moment {
        Moment::AfterStart(ms) => std::thread::sleep(Duration::from_millis(ms)),
        Moment::AfterFirstFigure(ms) => {
            let figure_started = || {
                std::fs::read_dir(dir)
                    .map(|entries| {
                        entries
                            .filter_map(|e| e.ok())
                            .any(|e| e.file_name().to_string_lossy().starts_with("fig"))
                    })
                    .unwrap_or(false)
            };
            while !figure_started() {
                if child.try_wait().unwrap().is_some() {
                    return;
                }
                std::thread::sleep(Duration::from_micros(500));
            }
            std::thread::sleep(Duration::from_millis(ms));
        }
    }
}

#[test]
fn interrupted_reproduce_leaves_complete_files_or_none() {
    // Interrupt a 50 s run at dt = 5e-4 (about 2 s of work) while it
    // computes, and at several moments while it writes its figures, where a
    // temporary file is most likely to be caught.
    use Moment::*;
    let moments = [
        AfterStart(300),
        AfterStart(900),
        AfterFirstFigure(0),
        AfterFirstFigure(2),
        AfterFirstFigure(10),
        AfterFirstFigure(30),
        AfterFirstFigure(80),
    ];
    let mut interrupted = 0;
    for (i, moment) in moments.into_iter().enumerate() {
        let dir = common::temp_dir(&format!("sigint-{i}"));
        let mut child = reproduce(&dir, "2", &["--dt", "5e-4", "--t-end", "50"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        wait_for(moment, &dir, &mut child);
        // SAFETY: sending a signal to our own child process.
        unsafe {
            libc::kill(child.id() as i32, libc::SIGINT);
        }
        let started = Instant::now();
        let status = child.wait().unwrap();
        assert!(started.elapsed() < Duration::from_secs(20));
        match status.code() {
            Some(130) => interrupted += 1,
            Some(0) => {}
            other => panic!("unexpected exit {other:?} at {moment:?}"),
        }
        if dir.exists() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                let name = path.file_name().unwrap().to_string_lossy().to_string();
                assert!(!name.contains(".tmp"), "{name} left at {moment:?}");
                if name.ends_with(".csv") {
                    assert!(complete_csv(&path), "{name} truncated at {moment:?}");
                }
                if name.ends_with(".json") {
                    let text = std::fs::read_to_string(&path).unwrap();
                    assert!(
                        serde_json::from_str::<serde_json::Value>(&text).is_ok(),
                        "{name}"
                    );
                }
                if name.ends_with(".png") {
                    let bytes = std::fs::read(&path).unwrap();
                    assert!(
                        bytes.ends_with(&[0xAE, 0x42, 0x60, 0x82]),
                        "{name}: no PNG end chunk"
                    );
                }
                if name.ends_with(".svg") {
                    let text = std::fs::read_to_string(&path).unwrap();
                    assert!(text.trim_end().ends_with("</svg>"), "{name}: no </svg>");
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        interrupted >= 2,
        "only {interrupted} runs were interrupted: the moments are too late"
    );
}

#[test]
fn a_run_that_leaves_the_funnel_writes_a_partial_trace_and_its_reason() {
    let dir = common::temp_dir("partial");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.toml"), common::failing_scenario()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mecanum"))
        .args(["run", "s.toml", "--controller", "fxafc-g", "--out", "out"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    for w in [
        "fxafc-g stopped at t = 3.9",
        "axis y",
        "left its prescribed bound",
        "nominal-fxafc-g.partial.csv",
    ] {
        assert!(stderr.contains(w), "`{w}` missing from {stderr}");
    }
    let partial = dir.join("out/nominal-fxafc-g.partial.csv");
    assert!(complete_csv(&partial));
    assert!(
        !dir.join("out/nominal-fxafc-g.csv").exists(),
        "a partial run must not look whole"
    );
    let reason =
        std::fs::read_to_string(dir.join("out/nominal-fxafc-g.partial.reason.txt")).unwrap();
    assert!(reason.contains("axis y"), "{reason}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stopped_sweep_resumes_from_the_command_line() {
    let dir = common::temp_dir("sweep-resume");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("base.toml"), common::nominal()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"base.toml\"\ncontrollers = [\"stsmc\", \"fxafc-g\"]\nsamples = 6\nseed = 3\n[overrides]\n\"simulation.t_end\" = 1.0\n\"simulation.dt\" = 1e-3\n\"simulation.steady_state_from\" = 0.5\n\"simulation.detail_window\" = [0.0, 0.5]\n[[parameter]]\nkey = \"mismatch.friction\"\ndistribution = \"log-uniform\"\nlow = 0.5\nhigh = 2.0\n",
    )
    .unwrap();
    let sweep = |out: &str, extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_mecanum"))
            .args(["sweep", "sweep.toml", "--out", out])
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let stopped = sweep("resumed", &["--stop-after", "5"]);
    assert_eq!(stopped.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&stopped.stderr).contains("stopped after 5 of 12 runs"));
    assert!(!dir.join("resumed/runs.csv").exists());
    assert!(sweep("resumed", &[]).status.success());
    assert!(sweep("whole", &["--threads", "1"]).status.success());
    for f in ["runs.csv", "runs.jsonl", "summary.md", "summary.json"] {
        assert_eq!(
            std::fs::read(dir.join("resumed").join(f)).unwrap(),
            std::fs::read(dir.join("whole").join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(
        dir.join("whole/sweep-ecdf.png").exists()
            && dir.join("whole/sweep-parameters.svg").exists()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_empty_output_directory_is_kept_unless_forced() {
    let dir = common::temp_dir("force");
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::write(dir.join("out/keep.txt"), "mine").unwrap();
    let scenario = common::nominal()
        .replace("t_end = 100.0", "t_end = 1.0")
        .replace("dt = 1e-4", "dt = 1e-3")
        .replace("detail_window = [60.0, 62.0]", "detail_window = [0.0, 0.5]")
        .replace("steady_state_from = 20.0", "steady_state_from = 0.5");
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_mecanum"))
            .args(["run", "s.toml", "--controller", "stsmc", "--out", "out"])
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let refused = run(&[]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("is not empty; pass --force"));
    assert!(!dir.join("out/nominal-stsmc.csv").exists());
    assert!(run(&["--force"]).status.success());
    assert!(complete_csv(&dir.join("out/nominal-stsmc.csv")));
    // --force overwrites result files, never other files.
    assert_eq!(
        std::fs::read_to_string(dir.join("out/keep.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
