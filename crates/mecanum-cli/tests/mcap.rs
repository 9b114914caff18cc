//! `--mcap` and `replay` of MCAP logs: the MCAP trace holds every CSV row
//! on each topic with the same numbers; a sampled-data run's log replays
//! to the same poses exactly, and the model's error is reported per axis
//! with a figure; bad logs are refused with the problem named (exit 2).

use std::path::Path;

mod common;
use common::{assert_refused, mecanum, short, stderr, temp_dir};

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
use mecanum_sim::files::mcap_trace::{TOPICS, read_messages};

/// The CSV's rows as numbers, and its header.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn compare_writes_every_row_on_every_topic_with_the_csvs_numbers() {
    let dir = temp_dir("compare");
    std::fs::write(dir.join("a.toml"), short()).unwrap();
    let o = mecanum(
        &[
            "compare",
            "a.toml",
            "--controllers",
            "fxafc-g,stsmc",
            "--mcap",
            "--out",
            "c",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for controller in ["fxafc-g", "stsmc"] {
        let (header, rows) = csv(&dir.join(format!("c/nominal-{controller}.csv")));
        let bytes = std::fs::read(dir.join(format!("c/nominal-{controller}.mcap"))).unwrap();
        let messages = read_messages(&bytes, "x.mcap", &TOPICS).unwrap();
        assert_eq!(messages.len(), rows.len() * TOPICS.len());
        let column = |name: &str| header.iter().position(|h| h == name).unwrap();
        for (i, row) in rows.iter().enumerate() {
            let of = |topic: usize| &messages[i * TOPICS.len() + topic];
            assert_eq!(of(0).topic, "/mecanum/pose");
            assert_eq!(of(0).t, (row[0] * 1e9).round() * 1e-9);
            assert_eq!(of(0).fields["theta"].as_f64(), Some(row[column("theta")]));
            assert_eq!(of(2).fields["y"].as_f64(), Some(row[column("e2")]));
            assert_eq!(
                of(3).fields["prescribed"]["x"].as_f64(),
                Some(row[column("eta1")])
            );
            assert_eq!(
                of(4).fields["wheel3"].as_f64(),
                Some(row[column("tau_cmd3")])
            );
            assert_eq!(of(5).fields["wheel4"].as_f64(), Some(row[column("tau4")]));
            assert_eq!(
                of(7).fields["disturbance"]["theta"].as_f64(),
                Some(row[column("dhat3")])
            );
            assert_eq!(of(8).fields["wheel1"].as_f64(), Some(row[column("w1")]));
        }
    }
}

#[test]
fn a_sampled_runs_log_replays_to_its_poses_and_the_error_is_drawn() {
    let dir = temp_dir("replay");
    let scenario = short().replace("record_interval = 0.01", "record_interval = 0.001")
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
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "r/nominal-stsmc.mcap",
            "--scenario",
            "a.toml",
            "--dt",
            "1e-3",
            "--out",
            "replay.csv",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let table = stdout(&o);
    assert!(
        table.contains("the model against 1001 logged poses"),
        "{table}"
    );
    for axis in ["x", "y", "theta"] {
        let unit = if axis == "theta" { "rad" } else { "m" };
        let zero = format!("| {axis} | 0.000e0 {unit} | 0.000e0 {unit} | 0.000e0 {unit} |");
        assert!(table.contains(&zero), "{axis}: {table}");
    }
    assert!(dir.join("replay-model-error.png").exists());
    assert!(dir.join("replay-model-error.svg").exists());
    // The replay CSV's poses are the run's.
    let (_, run) = csv(&dir.join("r/nominal-stsmc.csv"));
    let (_, replay) = csv(&dir.join("replay.csv"));
    assert_eq!(replay.len(), 1001, "at the scenario's record interval");
    for row in &replay {
        let k = (row[0] * 1000.0).round() as usize;
        assert_eq!(&row[1..4], &run[k][1..4], "t = {}", row[0]);
    }
    // Again without --force: the figure is not overwritten.
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "r/nominal-stsmc.mcap",
            "--scenario",
            "a.toml",
            "--dt",
            "1e-3",
            "--out",
            "replay2.csv",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_file(dir.join("replay2.csv")).unwrap();
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "r/nominal-stsmc.mcap",
            "--scenario",
            "a.toml",
            "--dt",
            "1e-3",
            "--out",
            "replay2.csv",
        ],
        &dir,
    );
    assert_refused(&o, &["replay2-model-error.png", "--force"]);
}

#[test]
fn bad_logs_are_refused_with_the_problem_named() {
    let dir = temp_dir("bad");
    std::fs::write(dir.join("a.toml"), short()).unwrap();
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
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let replay = |extra: &[&str]| {
        let mut args = vec!["replay", "--out", "o.csv"];
        args.extend_from_slice(extra);
        mecanum(&args, &dir)
    };
    let o = replay(&[
        "--torques",
        "r/nominal-stsmc.mcap",
        "--torque-topic",
        "/joint_states",
    ]);
    assert_refused(
        &o,
        &[
            "/joint_states",
            "/mecanum/wheel_torque/applied",
            "--torque-topic",
        ],
    );
    let o = replay(&["--torques", "r/nominal-stsmc.mcap", "--pose-topic", "/odom"]);
    assert_refused(&o, &["/odom", "/mecanum/pose"]);
    std::fs::write(dir.join("fake.mcap"), "t,tau1,tau2,tau3,tau4\n0,0,0,0,0\n").unwrap();
    let o = replay(&["--torques", "fake.mcap"]);
    assert_refused(&o, &["fake.mcap", "not a readable MCAP file"]);
    let o = replay(&["--torques", "r/nominal-stsmc.csv", "--pose-topic", "/odom"]);
    assert_refused(&o, &["--pose-topic", "CSV"]);
    assert!(!dir.join("o.csv").exists());
}
