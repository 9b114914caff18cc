//! The fourth reliability round (issue 34): `tune`, `animate`, `replay`
//! and the MCAP logs, `check`, `--set` and `--shard` under hostile input.
//! Each test reproduces numbered cases of the round's report, then
//! variants of their class. (`web` is in `web.rs`, the C ABI in
//! `mecanum-ffi`'s tests, Python in `python/tests`.)

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use common::{assert_refused, command, longest_digit_run, mecanum, short, stderr, temp_dir};

fn no_panic(o: &Output) -> String {
    let e = stderr(o);
    assert_ne!(o.status.code(), Some(101), "panicked: {e}");
    assert!(
        !e.contains("panicked") && !e.contains("memory allocation"),
        "{e}"
    );
    e
}

/// Runs `mecanum` in `cwd`, killed after `limit`: a hang fails the test
/// instead of holding it.
fn within(limit: Duration, args: &[&str], cwd: &Path) -> Output {
    let mut child = command()
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let began = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if began.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`mecanum {}` still ran after {limit:?}", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The shipped tuning sweep, absolute.
fn tuning_sweep() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/deploy/sweep-tuning.toml")
        .display()
        .to_string()
}

/// A tuning of FXAFC-G on 2 samples: `head` after the sweep and
/// controller lines, one `[[parameter]]` of `parameter`, and `objective`
/// (the default: chattering's median, unit 1000).
fn tuning(head: &str, parameter: &str, objective: &str) -> String {
    let objective = if objective.is_empty() {
        "failure_penalty = 100.0\n[[objective.minimize]]\nmetric = \"chattering_tv_rate\"\nstatistic = \"p50\"\nunit = 1000.0\n"
    } else {
        objective
    };
    format!(
        "sweep = {:?}\ncontroller = \"fxafc-g\"\nsamples = 2\nseed = 11\n{head}\n[[parameter]]\n{parameter}\n\n[objective]\n{objective}",
        tuning_sweep()
    )
}

const A_VELOCITY: &str =
    "key = \"controllers.fxafc-g.gains.a_velocity\"\nlow = 1.0\nhigh = 300.0\nscale = \"log\"";

fn tune_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("tune.json")).unwrap()).unwrap()
}

/// Cases 1 and 2: a population too large for memory or for the budget is
/// refused naming `population`; the budgets are checked per candidate, the
/// start included.
#[test]
fn a_tuning_population_is_bounded_and_budgets_are_checked_per_candidate() {
    let dir = temp_dir("tune-budget");
    for (k, head) in [
        "population = 1000000000\nmax_evaluations = 20",
        "population = 9223372036854775807\nmax_evaluations = 20",
        "population = 200\nmax_evaluations = 2",
    ]
    .iter()
    .enumerate()
    {
        let file = format!("p{k}.toml");
        std::fs::write(dir.join(&file), tuning(head, A_VELOCITY, "")).unwrap();
        let o = mecanum(
            &["tune", &file, "--out", &format!("o{k}"), "--t-end", "2"],
            &dir,
        );
        assert_refused(&o, &["population"]);
        assert!(
            !dir.join(format!("o{k}")).exists(),
            "case {k} wrote its directory"
        );
    }
    // --max-evaluations below the file's population is refused the same way.
    std::fs::write(
        dir.join("pop.toml"),
        tuning("population = 6\nmax_evaluations = 40", A_VELOCITY, ""),
    )
    .unwrap();
    let o = mecanum(
        &[
            "tune",
            "pop.toml",
            "--max-evaluations",
            "3",
            "--out",
            "m",
            "--t-end",
            "2",
        ],
        &dir,
    );
    assert_refused(&o, &["population = 6", "max_evaluations = 3"]);

    // A budget of 5 with generations of 4: the start, one generation, and
    // one candidate of the next, in the optimiser's order.
    std::fs::write(
        dir.join("five.toml"),
        tuning("population = 4\nmax_evaluations = 6", A_VELOCITY, ""),
    )
    .unwrap();
    let o = mecanum(
        &["tune", "five.toml", "--out", "five", "--t-end", "2"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let evaluations = tune_json(&dir.join("five"))["evaluations"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(evaluations, 6, "the evaluation budget is exact");
    // A wall-time budget shorter than one candidate: the start is timed,
    // so nothing runs after it.
    std::fs::write(
        dir.join("wall.toml"),
        tuning(
            "population = 4\nmax_evaluations = 200\nmax_wall_seconds = 0.000001",
            A_VELOCITY,
            "",
        ),
    )
    .unwrap();
    let o = mecanum(
        &["tune", "wall.toml", "--out", "wall", "--t-end", "2"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let record = tune_json(&dir.join("wall"));
    assert_eq!(record["evaluations"].as_array().unwrap().len(), 1);
    assert_eq!(record["stopped_by"], "the wall-time budget");
}

/// Cases 3 and 4: scores are finite whatever the terms (so the journal
/// reads back), a failed sample costs more than any finished one, the best
/// scenario is checked before it is written, and `--t-end` past the step
/// limit is refused as `sweep` refuses it.
#[test]
fn tuning_scores_stay_finite_and_a_failed_candidate_never_wins() {
    let dir = temp_dir("tune-scores");
    let huge = "failure_penalty = 1e308\n[[objective.minimize]]\nmetric = \"chattering_tv_rate\"\nstatistic = \"p50\"\n";
    std::fs::write(
        dir.join("huge.toml"),
        tuning("max_evaluations = 3", A_VELOCITY, huge),
    )
    .unwrap();
    let o = mecanum(&["tune", "huge.toml", "--out", "h", "--t-end", "2"], &dir);
    assert_refused(&o, &["objective.failure_penalty", "1e100"]);

    let extreme = "failure_penalty = 100.0\n[[objective.minimize]]\nmetric = \"chattering_tv_rate\"\nstatistic = \"p50\"\nunit = 1e-300\nweight = 1e300\n";
    std::fs::write(
        dir.join("extreme.toml"),
        tuning("population = 4\nmax_evaluations = 5", A_VELOCITY, extreme),
    )
    .unwrap();
    let o = mecanum(
        &["tune", "extreme.toml", "--out", "x", "--t-end", "2"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let journal = std::fs::read_to_string(dir.join("x/tune-journal.jsonl")).unwrap();
    assert!(!journal.contains("\"objective\":null"), "{journal}");
    // The tool reads its own journal back: every candidate is answered from it.
    let o = mecanum(
        &["tune", "extreme.toml", "--out", "x", "--t-end", "2"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("0 candidates simulated"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );

    // Most sample rates in [100, 10000] Hz are no multiple of dt: those
    // candidates fail, and none of them may beat the valid start.
    let rate = "key = \"sampling.rate\"\nlow = 100.0\nhigh = 10000.0";
    std::fs::write(
        dir.join("rate.toml"),
        tuning("population = 4\nmax_evaluations = 13", rate, ""),
    )
    .unwrap();
    let o = mecanum(&["tune", "rate.toml", "--out", "r", "--t-end", "2"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let record = tune_json(&dir.join("r"));
    let failed = record["evaluations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["score"]["ok_share"].as_f64() != Some(1.0))
        .count();
    assert!(failed > 0, "the test needs failing candidates");
    assert_eq!(record["best"]["score"]["ok_share"].as_f64(), Some(1.0));
    let o = mecanum(&["check", "r/best.toml"], &dir);
    assert!(o.status.success(), "best.toml fails check: {}", stderr(&o));

    // No candidate finishes a sample: no best.toml, and the report says so.
    let starved = "key = \"actuator.torque_limit\"\nlow = 0.001\nhigh = 0.002\nstart = 0.001";
    std::fs::write(
        dir.join("starved.toml"),
        tuning("population = 4\nmax_evaluations = 5", starved, ""),
    )
    .unwrap();
    let o = mecanum(
        &["tune", "starved.toml", "--out", "s", "--t-end", "8"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no candidate finished"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("s/best.toml").exists());
    let md = std::fs::read_to_string(dir.join("s/tune.md")).unwrap();
    assert!(md.contains("No tuned scenario"), "{md}");

    let o = mecanum(
        &["tune", "rate.toml", "--out", "long", "--t-end", "1e12"],
        &dir,
    );
    assert_refused(&o, &["steps"]);
    assert!(!dir.join("long").exists());
}

/// Cases 5, 20 and 21: what a tuned key may be.
#[test]
fn tuned_keys_are_checked_against_the_scenario_and_each_other() {
    let dir = temp_dir("tune-keys");
    let cases: [(&str, &[&str]); 8] = [
        (
            "key = \"sensor.velocity_noise\"\nlow = 0.001\nhigh = 0.1",
            &["sensor.velocity_noise", "entries differ", "[0]"],
        ),
        (
            "key = \"friction.base[9]\"\nlow = 0.0\nhigh = 1.0",
            &["friction.base[9]", "out of range", "entries"],
        ),
        (
            "key = \"controllers.fxafc-g.pose_filter.bandwidth[0]\"\nlow = 0.5\nhigh = 20.0",
            &["controllers.fxafc-g.pose_filter.bandwidth", "not an array"],
        ),
        (
            "key = \"sensor.delay_samples\"\nlow = 0.0\nhigh = 3.0",
            &["sensor.delay_samples", "integer parameter"],
        ),
        (
            "key = \"sensor.delay_samples\"\nlow = 0.0\nhigh = 3.0\nstart = 1.0",
            &["sensor.delay_samples", "integer parameter"],
        ),
        (
            "key = \"controllers.stsmc.gains.k1\"\nlow = 0.5\nhigh = 20.0",
            &[
                "controllers.stsmc.gains.k1",
                "a parameter of stsmc",
                "change nothing",
            ],
        ),
        (
            "key = \"controllers.fxafc-g.pose_filter.bandwidth\"\nlow = 0.5\nhigh = 20.0\n\n[[parameter]]\nkey = \"controllers.fxafc-g.pose_filter.bandwidth\"\nlow = 0.5\nhigh = 20.0",
            &["tuned twice"],
        ),
        (
            "key = \"controllers.fxafc-g.gains.a_velocity\"\nlow = 1.0\nhigh = 300.0\n\n[[parameter]]\nkey = \"controllers.fxafc-g.gains.a_velocity[0]\"\nlow = 1.0\nhigh = 300.0",
            &["overlaps", "a_velocity[0]"],
        ),
    ];
    for (k, (parameter, words)) in cases.iter().enumerate() {
        let file = format!("k{k}.toml");
        std::fs::write(
            dir.join(&file),
            tuning("max_evaluations = 3", parameter, ""),
        )
        .unwrap();
        let o = mecanum(
            &["tune", &file, "--out", &format!("o{k}"), "--t-end", "2"],
            &dir,
        );
        assert_refused(&o, words);
    }
    // With `start`, an array whose entries differ is set alike, and the
    // report's start is exactly that.
    std::fs::write(
        dir.join("start.toml"),
        tuning(
            "population = 2\nmax_evaluations = 2",
            "key = \"sensor.velocity_noise\"\nlow = 0.001\nhigh = 0.1\nstart = 0.02",
            "",
        ),
    )
    .unwrap();
    let o = mecanum(&["tune", "start.toml", "--out", "st", "--t-end", "2"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(tune_json(&dir.join("st"))["parameters"][0]["start"], 0.02);
}

/// A trace CSV of `rows` `(t, x, y)`, the rest of the drawn columns zero.
fn trace(path: &Path, rows: &[(f64, f64, f64)]) {
    let mut text = String::from("t,x,y,theta,x_ref,y_ref,theta_ref,tau1,tau2,tau3,tau4\n");
    for (t, x, y) in rows {
        text.push_str(&format!("{t},{x},{y},0,{x},{y},0,0,0,0,0\n"));
    }
    std::fs::write(path, text).unwrap();
}

fn ramp(n: usize) -> Vec<(f64, f64, f64)> {
    (0..n)
        .map(|k| (k as f64 * 0.1, k as f64 * 0.01, 0.0))
        .collect()
}

/// Cases 9 to 12, 22 and 26: `animate`'s work is bounded whatever the
/// data, its frame count cannot wrap, its traces are read bounded and in
/// time order, and its output is checked against its inputs first.
#[test]
fn animate_is_bounded_whatever_the_trace_and_writes_over_no_input() {
    let dir = temp_dir("animate");
    let limit = Duration::from_secs(60);
    // Case 9: one coordinate of 1e6, a reference of -5e8.
    let mut far = ramp(11);
    far[5].1 = 1e6;
    trace(&dir.join("far.csv"), &far);
    let mut far_ref = ramp(11);
    far_ref[7].2 = -5e8;
    trace(&dir.join("far-ref.csv"), &far_ref);
    for input in ["far.csv", "far-ref.csv"] {
        let o = within(
            limit,
            &["animate", input, "--out", "far.gif", "--force"],
            &dir,
        );
        assert!(o.status.success(), "{input}: {}", stderr(&o));
    }
    // A robot of half length 1e5 m.
    let big = short().replacen("half_length = ", "half_length = 1e5 #", 1);
    std::fs::write(dir.join("big.toml"), big).unwrap();
    trace(&dir.join("t.csv"), &ramp(11));
    let o = within(
        limit,
        &[
            "animate",
            "t.csv",
            "--scenario",
            "big.toml",
            "--out",
            "big.gif",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));

    // Case 10: an endless input is refused before it is read.
    let o = within(limit, &["animate", "/dev/zero", "--out", "z.gif"], &dir);
    assert_refused(&o, &["/dev/zero", "not a regular file"]);

    // Case 11: a tiny speed or a far end is a count to refuse, briefly.
    let o = mecanum(
        &["animate", "t.csv", "--speed", "1e-300", "--out", "s.gif"],
        &dir,
    );
    assert_refused(&o, &["frames", "--speed"]);
    assert!(longest_digit_run(&stderr(&o)) < 20, "{}", stderr(&o));
    let mut late = ramp(3);
    late[2].0 = 1e30;
    trace(&dir.join("late.csv"), &late);
    let o = mecanum(&["animate", "late.csv", "--out", "late.gif"], &dir);
    assert_refused(&o, &["frames"]);
    assert!(longest_digit_run(&stderr(&o)) < 20, "{}", stderr(&o));

    // Case 12: the scenario is an input, --force or not.
    std::fs::write(dir.join("s.gif"), short()).unwrap();
    let o = mecanum(
        &[
            "animate",
            "t.csv",
            "--scenario",
            "s.gif",
            "--out",
            "s.gif",
            "--force",
        ],
        &dir,
    );
    assert_refused(&o, &["s.gif", "is an input of this command"]);
    assert_eq!(std::fs::read_to_string(dir.join("s.gif")).unwrap(), short());

    // Case 22: rows out of time order, or a time that is not finite, named
    // by file and line.
    let mut shuffled = ramp(6);
    shuffled.swap(2, 4);
    let mut reversed = ramp(6);
    reversed.reverse();
    let mut nan = ramp(6);
    nan[5].0 = f64::NAN;
    for (name, rows, line) in [
        ("shuffled.csv", shuffled, "shuffled.csv:5"),
        ("reversed.csv", reversed, "reversed.csv:3"),
        ("nan.csv", nan, "nan.csv:7"),
    ] {
        trace(&dir.join(name), &rows);
        let o = mecanum(&["animate", name, "--out", "o.gif", "--force"], &dir);
        assert_refused(&o, &[line, "column t"]);
    }
    let shifted: Vec<_> = ramp(6)
        .into_iter()
        .map(|(t, x, y)| (t - 100.0, x, y))
        .collect();
    trace(&dir.join("shifted.csv"), &shifted);
    let o = mecanum(&["animate", "shifted.csv", "--out", "o.gif"], &dir);
    assert_refused(&o, &["--from 0", "the traces end at t = -99.5 s"]);

    // Case 26: an output that is a directory is refused before drawing.
    std::fs::create_dir_all(dir.join("out/x.gif")).unwrap();
    let o = mecanum(&["animate", "t.csv", "--out", "out/x.gif", "--force"], &dir);
    assert_refused(&o, &["out/x.gif", "is a directory"]);
    assert!(
        !dir.join("o.gif").exists(),
        "a refused animation wrote a GIF"
    );
}

/// Case 26: refusals come before the work, and print numbers briefly.
#[test]
fn refusals_come_first_and_print_numbers_briefly() {
    let dir = temp_dir("first");
    std::fs::write(dir.join("a.toml"), short()).unwrap();
    // `check --out` a directory that holds other files: refused before the
    // feasibility and noise analyses run.
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    std::fs::write(dir.join("scenarios/mine.toml"), short()).unwrap();
    let o = mecanum(&["check", "a.toml", "--out", "scenarios"], &dir);
    assert_refused(&o, &["scenarios", "not empty"]);
    assert!(
        o.stdout.is_empty(),
        "check printed its report before refusing"
    );

    let o = mecanum(
        &[
            "run",
            "a.toml",
            "--controller",
            "stsmc",
            "--set",
            "sampling.rate=1e300",
            "--out",
            "r",
        ],
        &dir,
    );
    assert_refused(&o, &["sampling.rate", "1e300"]);
    assert!(longest_digit_run(&stderr(&o)) < 20, "{}", stderr(&o));

    let sweep = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/sweep-disturbed-1khz.toml")
        .display()
        .to_string();
    let o = mecanum(
        &[
            "sweep",
            &sweep,
            "--shard",
            "1/18446744073709551615",
            "--out",
            "sw",
        ],
        &dir,
    );
    assert_refused(&o, &["--shard", "shards", "samples"]);
    assert!(!dir.join("sw").exists());
}

/// One message of a log: its topic, stamp and JSON body.
struct Message {
    topic: String,
    log_time: u64,
    data: Vec<u8>,
}

/// The messages of an MCAP file, in its order.
fn read_log(path: &Path) -> Vec<Message> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            Message {
                topic: m.channel.topic.clone(),
                log_time: m.log_time,
                data: m.data.to_vec(),
            }
        })
        .collect()
}

/// Writes `messages` as an MCAP file of JSON channels.
fn write_log(path: &Path, messages: &[Message]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .create(file)
        .unwrap();
    let mut channels = BTreeMap::new();
    for (k, m) in messages.iter().enumerate() {
        let id = *channels.entry(m.topic.clone()).or_insert_with(|| {
            w.add_channel(0, &m.topic, "json", &BTreeMap::new())
                .unwrap()
        });
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: id,
                sequence: k as u32,
                log_time: m.log_time,
                publish_time: m.log_time,
            },
            &m.data,
        )
        .unwrap();
    }
    w.finish().unwrap();
}

const TORQUE: &str = "/mecanum/wheel_torque/applied";
const POSE: &str = "/mecanum/pose";

/// A sampled run's MCAP log in `dir` (`r/nominal-stsmc.mcap`), of the
/// scenario `a.toml` written there.
///
/// On the rigid-body plant, whose state is the pose and velocity a log
/// holds: a replay started from a logged pose mid-run is then exact (the
/// wheel-space plant has a wheel mode no pose or velocity shows).
fn simulated_log(dir: &Path) -> PathBuf {
    let scenario = short()
        .replace("record_interval = 0.01", "record_interval = 0.001")
        .replace("model = \"wheel-space\"", "model = \"rigid-body\"")
        + "\n[sampling]\nrate = 1000.0\n";
    std::fs::write(dir.join("a.toml"), scenario).unwrap();
    let o = mecanum(
        &[
            "run",
            "a.toml",
            "--controller",
            "stsmc",
            "--mcap",
            "--out",
            "r",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    dir.join("r/nominal-stsmc.mcap")
}

fn replay_log(dir: &Path, log: &str, out: &str) -> Output {
    mecanum(
        &[
            "replay",
            "--torques",
            log,
            "--scenario",
            "a.toml",
            "--plant",
            "rigid-body",
            "--dt",
            "1e-3",
            "--out",
            out,
            "--force",
        ],
        dir,
    )
}

/// The RMS errors of a replay's table, x and y.
fn rms(o: &Output) -> [f64; 2] {
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let value = |axis: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("| {axis} |")))
            .unwrap_or_else(|| panic!("no {axis} row in {out}"));
        line.split('|')
            .nth(2)
            .unwrap()
            .trim()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    [value("x"), value("y")]
}

/// Cases 14 and 25: the streams are aligned by their stamps, and times run
/// from the log's first stamp, in epoch nanoseconds or near 2^64 alike.
#[test]
fn a_robot_log_replays_on_its_own_time_with_its_streams_aligned() {
    let dir = temp_dir("align");
    let log = simulated_log(&dir);
    let messages = read_log(&log);
    let o = replay_log(&dir, log.to_str().unwrap(), "whole.csv");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rms(&o), [0.0, 0.0], "the simulated log replays exactly");

    let cut = |topic: &str, before_ns: u64| -> Vec<Message> {
        messages
            .iter()
            .filter(|m| m.topic != topic || m.log_time >= before_ns)
            .map(|m| Message {
                topic: m.topic.clone(),
                log_time: m.log_time,
                data: m.data.clone(),
            })
            .collect()
    };
    // Poses from 0.3 s, torques from 0; then torques from 0.3 s, poses from 0.
    for (name, topic, said) in [
        (
            "late-pose.mcap",
            POSE,
            "the replay starts at the first pose",
        ),
        (
            "late-torque.mcap",
            TORQUE,
            "before the first torque message",
        ),
    ] {
        write_log(&dir.join(name), &cut(topic, 300_000_000));
        let o = replay_log(&dir, name, "cut.csv");
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let [x, y] = rms(&o);
        assert!(x < 1e-9 && y < 1e-9, "{name}: RMS {x}, {y}");
        assert!(stderr(&o).contains(said), "{name}: {}", stderr(&o));
    }
    // The same log stamped in epoch time, and near 2^64.
    for (name, offset) in [
        ("epoch.mcap", 1_700_000_000_000_000_000u64),
        ("high.mcap", u64::MAX - 10_000_000_000),
    ] {
        let shifted: Vec<Message> = messages
            .iter()
            .map(|m| Message {
                topic: m.topic.clone(),
                log_time: m.log_time + offset,
                data: m.data.clone(),
            })
            .collect();
        write_log(&dir.join(name), &shifted);
        let o = replay_log(&dir, name, "shifted.csv");
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(rms(&o), [0.0, 0.0], "{name}");
        assert!(
            stderr(&o).contains("from its first stamp"),
            "{name}: {}",
            stderr(&o)
        );
    }
}

/// Cases 13, 15 and 24: a log's figure never lands on an input, an
/// endless log is refused before it is read, and a chunk that would
/// decompress past the bound is refused from its header.
#[test]
fn replay_writes_over_no_input_and_reads_no_endless_log() {
    let dir = temp_dir("replay-inputs");
    let log = simulated_log(&dir);
    // Case 15: the log named like the figure the replay would draw.
    for figure in ["x-model-error.png", "x-model-error.svg"] {
        std::fs::copy(&log, dir.join(figure)).unwrap();
        let before = std::fs::read(dir.join(figure)).unwrap();
        let o = replay_log(&dir, figure, "x.csv");
        assert_refused(&o, &[figure, "is an input of this command"]);
        assert_eq!(std::fs::read(dir.join(figure)).unwrap(), before);
        assert!(!dir.join("x.csv").exists());
    }
    // Case 24: a link to /dev/zero named .mcap; a missing output directory
    // is made before the work.
    std::os::unix::fs::symlink("/dev/zero", dir.join("z.mcap")).unwrap();
    let o = within(
        Duration::from_secs(30),
        &["replay", "--torques", "z.mcap", "--out", "z.csv"],
        &dir,
    );
    assert_refused(&o, &["z.mcap", "not a regular file"]);
    let o = replay_log(&dir, log.to_str().unwrap(), "missing-dir/x.csv");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("missing-dir/x.csv").exists());

    // Case 13: a chunk whose header says it decompresses to 1 TB.
    let mut bytes = std::fs::read(&log).unwrap();
    let mut at = 8; // after the magic
    let mut patched = false;
    while at + 9 <= bytes.len() {
        let op = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if op == 0x06 {
            // Chunk: message_start_time, message_end_time, then uncompressed_size.
            let field = at + 9 + 16;
            bytes[field..field + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
            patched = true;
            break;
        }
        at += 9 + len;
    }
    assert!(patched, "the log has a chunk");
    std::fs::write(dir.join("bomb.mcap"), &bytes).unwrap();
    let o = within(
        Duration::from_secs(30),
        &["replay", "--torques", "bomb.mcap", "--out", "b.csv"],
        &dir,
    );
    assert_refused(&o, &["bomb.mcap", "decompress to 10995", "1073741824"]);
    no_panic(&o);
}
