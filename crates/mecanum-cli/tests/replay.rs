//! `mecanum replay` end to end: round trip against the library, and bad files.

mod common;

use std::path::Path;

use mecanum_control::nalgebra::Vector3;
use mecanum_control::{RobotModel, RobotParameters};
use mecanum_sim::files::replay_trace::replay_csv;
use mecanum_sim::files::torque_log::TorqueLog;
use mecanum_sim::studies::replay::replay;
use mecanum_sim::{Plant, PlantKind, ViscousFriction, WheelDisturbance};

fn torque_csv(path: &Path) {
    let mut s = String::from("t,tau1,tau2,tau3,tau4\n");
    for k in 0..=40 {
        let t = k as f64 * 0.05;
        s.push_str(&format!(
            "{t},{},{},{},{}\n",
            (3.0 * t).sin() * 5.0,
            2.0,
            -(t * 2.0).cos(),
            14.0 - t
        ));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn replay_round_trip_matches_the_library() {
    let dir = common::temp_dir("replay");
    let torques = dir.join("torques.csv");
    let out = dir.join("trace.csv");
    torque_csv(&torques);
    let status = common::command()
        .args(["replay", "--torques"])
        .arg(&torques)
        .args([
            "--plant",
            "wheel-space",
            "--dt",
            "1e-3",
            "--disturbance",
            "paper",
            "--every",
            "1",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let plant = Plant {
        kind: PlantKind::WheelSpace,
        model: RobotModel::new(RobotParameters::default()).unwrap(),
        friction: ViscousFriction::paper(),
        disturbance: WheelDisturbance::paper(),
        floor_friction: mecanum_sim::simulation::floor::DEFAULT_FLOOR_FRICTION,
        mujoco: Default::default(),
    };
    let log = TorqueLog::read(&torques).unwrap();
    let expected = replay_csv(&replay(&plant, &log, 1e-3, 12.0, 1, Vector3::zeros()).unwrap());
    let got = std::fs::read_to_string(&out).unwrap();
    assert_eq!(got, expected);
    assert_eq!(
        got.lines().next().unwrap(),
        "t,x,y,theta,xdot,ydot,thetadot,w1,w2,w3,w4,tau1,tau2,tau3,tau4"
    );
    assert_eq!(got.lines().count(), 2002);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn replay_rejects_bad_files_naming_the_row() {
    let dir = common::temp_dir("replay-bad");
    let torques = dir.join("bad.csv");
    std::fs::write(
        &torques,
        "t,tau1,tau2,tau3,tau4\n0,1,1,1,1\n0.1,1,NaN,1,1\n",
    )
    .unwrap();
    let out = dir.join("trace.csv");
    let o = common::command()
        .args(["replay", "--torques"])
        .arg(&torques)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 3") && err.contains("tau2"), "{err}");
    assert!(!out.exists(), "nothing may be written on bad input");
    std::fs::write(&torques, "time,tau1,tau2,tau3,tau4\n0,1,1,1,1\n").unwrap();
    let o = common::command()
        .args(["replay", "--torques"])
        .arg(&torques)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no `t` column"));
    let o = common::command()
        .args(["replay", "--plant", "tank", "--torques"])
        .arg(&torques)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown plant"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scenario_errors_point_at_file_line_column() {
    let dir = common::temp_dir("scenario");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-nominal.toml"
    ))
    .unwrap();
    let cases = [
        (
            text.replace("mass = 8.0", "mass = 8.0\nmas = 3.0"),
            "unknown field `mas`",
            "robot",
        ),
        (
            text.replace("mass = 8.0", "mass = -8.0"),
            "robot.mass",
            "must be finite and > 0",
        ),
        (
            text.replace("k_d = 150.0", "k_d = -150.0"),
            "controllers.fxafc-g.observer.fxeso.k_d",
            "P1",
        ),
        (
            text.replace("eta0 = 100.0", "eta0 = 4.0"),
            "controllers.fxafc-g.funnel.eta0",
            "infeasible",
        ),
        (
            text.replace("dt = 1e-4", "dt = nan"),
            "simulation.dt",
            "finite",
        ),
    ];
    for (i, (bad, key, words)) in cases.iter().enumerate() {
        let file = dir.join(format!("bad{i}.toml"));
        std::fs::write(&file, bad).unwrap();
        let o = common::command()
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        // The report may wrap long lines: compare with the frame and wrapping removed.
        let err: String = String::from_utf8_lossy(&o.stderr)
            .replace('│', " ")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(key) && err.contains(words), "case {i}: {err}");
        let name = file.display().to_string();
        assert!(
            err.contains(&format!("{name}:")),
            "case {i} must name file:line:col: {err}"
        );
        assert!(
            !dir.join("out").exists(),
            "case {i}: nothing may be written"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
