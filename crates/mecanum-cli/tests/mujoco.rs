//! The MuJoCo plant from the command line: its model written by `show
//! --mjcf` in every build, its settings checked, a clear refusal in a build
//! without it, and (with the `mujoco` feature) the shipped scenarios run.

mod common;

use common::{assert_refused, mecanum, shipped_standalone, stderr, temp_dir};

/// The shipped MuJoCo scenario A, written standalone into `dir`.
fn mujoco_nominal(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("mujoco.toml");
    std::fs::write(&path, shipped_standalone("mujoco/nominal.toml")).unwrap();
    path
}

/// The shipped files `scenarios/mujoco/<name>` written standalone into
/// `dir` under their names (so that the ones extending each other still
/// find each other); the path of the last.
fn mujoco_files(dir: &std::path::Path, names: &[&str]) -> std::path::PathBuf {
    let mut last = dir.to_path_buf();
    for name in names {
        last = dir.join(name);
        std::fs::write(&last, shipped_standalone(&format!("mujoco/{name}"))).unwrap();
    }
    last
}

#[test]
fn show_writes_the_mujoco_model_of_the_robot() {
    let dir = temp_dir("show-mjcf");
    let scenario = mujoco_nominal(&dir);
    let o = mecanum(
        &[
            "show",
            scenario.to_str().unwrap(),
            "--mjcf",
            "robot.xml",
            "--set",
            "plant.mujoco.rollers=12",
            "--set",
            "mismatch.mass=1.5",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(dir.join("robot.xml")).unwrap();
    assert_eq!(xml.matches("type=\"sphere\"").count(), 48, "{xml}");
    // The true robot: [robot] scaled by [mismatch].
    assert!(xml.contains("m = 12 kg"), "{xml}");
    // Not replaced without --force.
    let again = mecanum(
        &["show", scenario.to_str().unwrap(), "--mjcf", "robot.xml"],
        &dir,
    );
    assert_refused(&again, &["robot.xml", "--force"]);
}

#[test]
fn bad_mujoco_settings_are_refused_by_key() {
    let dir = temp_dir("bad-settings");
    let scenario = mujoco_nominal(&dir);
    let s = scenario.to_str().unwrap();
    for (change, words) in [
        (
            "plant.mujoco.rollers=2",
            &["plant.mujoco.rollers", "4 to 64"][..],
        ),
        (
            "plant.mujoco.roller_radius=0.06",
            &["plant.mujoco.roller_radius", "wheel radius"],
        ),
        (
            "plant.floor_friction=-1.0",
            &["plant.floor_friction", "above 0"],
        ),
        (
            "plant.mujoco.contact_time_constant=0.001",
            &["plant.mujoco.contact_time_constant", "twice"],
        ),
        (
            "plant.model=\"rigid-body\"",
            &["plant.mujoco", "read only by model"],
        ),
        ("robot.mass=0.2", &["too light"]),
    ] {
        let o = mecanum(&["show", s, "--set", change], &dir);
        assert_refused(&o, words);
    }
}

/// A build without the feature says so before any work, and how to get it.
#[cfg(not(feature = "mujoco"))]
#[test]
fn a_build_without_mujoco_refuses_to_run_it_and_says_how() {
    let dir = temp_dir("unavailable");
    let scenario = mujoco_nominal(&dir);
    for command in ["run", "compare"] {
        let o = mecanum(&[command, scenario.to_str().unwrap(), "--out", "out"], &dir);
        assert_refused(
            &o,
            &["no MuJoCo plant", "scripts/mujoco-lib", "--features mujoco"],
        );
        assert!(!dir.join("out").exists(), "{command} wrote before refusing");
    }
    // A sweep over it too, before any run.
    let sweep = mujoco_files(&dir, &["nominal.toml", "disturbed.toml", "sweep.toml"]);
    let o = mecanum(&["sweep", sweep.to_str().unwrap(), "--out", "out"], &dir);
    assert_refused(&o, &["no MuJoCo plant", "scripts/mujoco-lib"]);
    assert!(!dir.join("out").exists(), "sweep wrote before refusing");
    // A replay on it, named by --plant or by the scenario.
    std::fs::write(
        dir.join("log.csv"),
        "t,tau1,tau2,tau3,tau4\n0,1,1,1,1\n1,0,0,0,0\n",
    )
    .unwrap();
    for args in [
        vec!["--plant", "mujoco"],
        vec!["--scenario", scenario.to_str().unwrap()],
    ] {
        let mut all = vec!["replay", "--torques", "log.csv", "--out", "r.csv"];
        all.extend(args);
        let o = mecanum(&all, &dir);
        assert_refused(&o, &["no MuJoCo plant", "--features mujoco"]);
        assert!(!dir.join("r.csv").exists(), "replay wrote before refusing");
    }
}

/// The way from a log to a model on MuJoCo's robot: `excite`'s torques
/// replayed on it (`replay` stepping MuJoCo), then `identify`. The truth
/// is its generated model: `scenarios/identify/mujoco-robot.toml`'s robot
/// (m 8.8 kg, Iz 0.09 kg m^2, I_M 0.21 kg m^2, friction 0.36, 0.48, 0.42,
/// 0.54 N m s/rad). Its rollers' contacts dissipate as well, so the
/// friction the wheels' balance sees is higher; `Iz`, 0.07 % of the
/// turning inertia, is held, and the notes say why.
#[cfg(feature = "mujoco")]
#[test]
fn a_model_is_identified_from_mujocos_robot_under_excite() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = temp_dir("identify");
    let path = |p: &str| dir.join(p).display().to_string();
    let ok = |args: &[&str]| {
        let o = mecanum(args, &root);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    ok(&[
        "excite",
        "--scenario",
        "scenarios/deploy/disturbed.toml",
        "--out",
        &path("excite"),
    ]);
    ok(&[
        "replay",
        "--torques",
        &path("excite/excite.csv"),
        "--scenario",
        "scenarios/identify/mujoco-robot.toml",
        "--every",
        "1",
        "--out",
        &path("log.csv"),
    ]);
    ok(&[
        "identify",
        &path("log.csv"),
        "--scenario",
        "scenarios/deploy/disturbed.toml",
        "--out",
        &path("identified"),
    ]);
    let fit: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("identified/identify.json")).unwrap(),
    )
    .unwrap();
    let estimate = |name: &str| {
        fit["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["parameter"] == name)
            .unwrap()
            .clone()
    };
    let near = |value: f64, truth: f64, share: f64| (value - truth).abs() <= share * truth;
    let (m_t, i_t) = (8.8 + 4.0 * 0.21 / 0.0025, 0.09 + 4.0 * 0.21 * 0.36 / 0.0025);
    let translation = fit["effective"]["translation"]["value"].as_f64().unwrap();
    let rotation = fit["effective"]["rotation"]["value"].as_f64().unwrap();
    assert!(near(translation, m_t, 0.01), "{translation} against {m_t}");
    assert!(near(rotation, i_t, 0.01), "{rotation} against {i_t}");
    let wheel = estimate("wheel_inertia")["value"].as_f64().unwrap();
    assert!(near(wheel, 0.21, 0.01), "I_M {wheel}");
    for (i, truth) in [0.36, 0.48, 0.42, 0.54].into_iter().enumerate() {
        let d = estimate(&format!("friction{}", i + 1))["value"]
            .as_f64()
            .unwrap();
        assert!(
            d > truth && d < 1.15 * truth,
            "D{} {d} against {truth}",
            i + 1
        );
    }
    let yaw = estimate("yaw_inertia");
    assert!(
        yaw["held"].as_str().unwrap().contains("does not separate"),
        "{yaw}"
    );
    let notes = fit["notes"].to_string();
    assert!(notes.contains("yaw_inertia: the fit"), "{notes}");
}

/// `compare --robot` with MuJoCo's robot: the shipped configuration, which
/// assumes the paper's robot, on the heavier MuJoCo robot of
/// `scenarios/identify/mujoco-robot.toml`, for 2 s: the run steps MuJoCo
/// (its grip figures are MuJoCo's, with slip speeds) and keeps the funnel.
#[cfg(feature = "mujoco")]
#[test]
fn a_configuration_runs_on_mujocos_robot() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = temp_dir("on-robot");
    let out = dir.join("out");
    let o = mecanum(
        &[
            "compare",
            "scenarios/deploy/disturbed-1khz.toml",
            "--robot",
            "scenarios/identify/mujoco-robot.toml",
            "--controllers",
            "stsmc",
            "--dt",
            "1e-3",
            "--t-end",
            "2",
            "--set",
            "simulation.detail_window=[1.0,1.5]",
            "--out",
            out.to_str().unwrap(),
        ],
        &root,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let run = &record["runs"][0];
    assert_eq!(run["overall"]["prescribed_funnel_kept"], true, "{run}");
    assert!(!run["grip"]["peak_slip_speed"].is_null(), "{}", run["grip"]);
}

/// Scenario B on MuJoCo for 3 s, sampled at 1 kHz: the run completes and
/// its trace shows the wheels as MuJoCo turned them (not as rolling implies).
#[cfg(feature = "mujoco")]
#[test]
fn the_shipped_scenarios_run_on_mujoco() {
    let dir = temp_dir("run");
    let path = mujoco_files(&dir, &["nominal.toml", "disturbed.toml"]);
    let o = mecanum(
        &[
            "run",
            path.to_str().unwrap(),
            "--controller",
            "stsmc",
            "--t-end",
            "3",
            "--out",
            "out",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let trace = std::fs::read_to_string(dir.join("out/mujoco-disturbed-stsmc.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let column = |name| header.iter().position(|h| *h == name).unwrap();
    let last: Vec<f64> = trace
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(last[column("t")], 3.0);
    // The robot moved towards the reference (it starts 5 m from it).
    assert!(last[column("x")] > 0.5, "{:?}", last);
    let w: Vec<f64> = ["w1", "w2", "w3", "w4"]
        .iter()
        .map(|c| last[column(c)])
        .collect();
    assert!(w.iter().all(|w| w.is_finite() && w.abs() > 0.1), "{w:?}");
}

/// The shipped MuJoCo sweep, two draws of 3 s: every row is a completed
/// run or a funnel violation with its floor friction drawn in [0.5, 1].
#[cfg(feature = "mujoco")]
#[test]
fn the_shipped_sweep_runs_on_mujoco() {
    let dir = temp_dir("sweep");
    let sweep = mujoco_files(&dir, &["nominal.toml", "disturbed.toml", "sweep.toml"]);
    let o = mecanum(
        &[
            "sweep",
            sweep.to_str().unwrap(),
            "--samples",
            "2",
            "--t-end",
            "3",
            "--set",
            "simulation.detail_window=[1.0,1.5]",
            "--out",
            "out",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let runs = std::fs::read_to_string(dir.join("out/runs.csv")).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let mu = header
        .iter()
        .position(|h| *h == "plant.floor_friction")
        .unwrap();
    let status = header.iter().position(|h| *h == "status").unwrap();
    let rows: Vec<Vec<&str>> = runs
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4, "{runs}");
    for row in rows {
        let drawn: f64 = row[mu].parse().unwrap();
        assert!((0.5..=1.0).contains(&drawn), "{drawn}");
        assert!(["ok", "funnel-violated"].contains(&row[status]), "{row:?}");
    }
}

/// `check` works on a MuJoCo scenario in every build, and says that its
/// torque-limit witness is the model's, not the floor's.
#[test]
fn check_says_its_witness_leaves_the_floor_out() {
    let dir = temp_dir("check");
    let scenario = mujoco_nominal(&dir);
    let o = mecanum(&["check", scenario.to_str().unwrap()], &dir);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("plant `mujoco`"), "{out}");
    assert!(out.contains("not the floor's"), "{out}");
}
