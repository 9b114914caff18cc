//! `mecanum identify` end to end: a log of the project's own plant, the
//! truth set by `[mismatch]`, fitted back; and the bad inputs, each refused
//! by name with nothing written.

mod common;

use std::path::Path;

use common::{assert_refused, mecanum, shipped_standalone, temp_dir};

/// A 10 s closed-loop log of STSMC at 1 kHz, the plant's mass, inertias and
/// friction scaled against the base scenario's.
fn truth(dir: &Path) {
    let text = shipped_standalone("deploy/nominal.toml")
        + "\n[mismatch]\nmass = 1.25\nyaw_inertia = 0.8\nwheel_inertia = 1.1\nfriction = 1.3\n";
    // The scenario written whole then changed: constant friction, 1 kHz rows.
    std::fs::write(dir.join("truth.toml"), text).unwrap();
    let o = mecanum(
        &[
            "run",
            "truth.toml",
            "--controller",
            "stsmc",
            "--out",
            "run",
            "--mcap",
            "--t-end",
            "10",
            "--set",
            "sampling.rate=1000",
            "--set",
            "simulation.record_interval=0.001",
            "--set",
            "friction.amplitude=[0.0, 0.0, 0.0, 0.0]",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The identified value of parameter `name` in an `identify.json`.
fn estimate(fit: &serde_json::Value, name: &str) -> f64 {
    fit["estimates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["parameter"] == name)
        .unwrap()["value"]
        .as_f64()
        .unwrap()
}

fn base() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/deploy/nominal.toml")
        .display()
        .to_string()
}

#[test]
fn a_log_of_the_projects_plant_gives_back_its_parameters() {
    let dir = temp_dir("recover");
    truth(&dir);
    let base = base();
    for log in [
        "run/deploy-nominal-stsmc.csv",
        "run/deploy-nominal-stsmc.mcap",
    ] {
        let o = mecanum(
            &[
                "identify",
                log,
                "--scenario",
                &base,
                "--out",
                "id",
                "--force",
            ],
            &dir,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let fit: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("id/identify.json")).unwrap())
                .unwrap();
        let value = |name: &str| estimate(&fit, name);
        for (name, truth) in [
            ("mass", 10.0),
            ("wheel_inertia", 0.22),
            ("friction1", 0.39),
            ("friction2", 0.52),
            ("friction3", 0.455),
            ("friction4", 0.585),
        ] {
            assert!(
                (value(name) - truth).abs() < 0.02 * truth,
                "{log}: {name} {}",
                value(name)
            );
        }
        for file in [
            "identified.toml",
            "identify.md",
            "identify-motion.png",
            "identify-motion.svg",
        ] {
            assert!(dir.join("id").join(file).is_file(), "{file}");
        }
    }
    // The identified scenario is one `mecanum` reads, with the fitted robot.
    let o = mecanum(&["show", "id/identified.toml"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let shown = String::from_utf8_lossy(&o.stdout);
    assert!(
        shown.contains("mass = 10") || shown.contains("mass = 9.99"),
        "{shown}"
    );
}

fn write_log(dir: &Path, name: &str, rows: usize, row: impl Fn(usize) -> String) -> String {
    let mut text = String::from("t,x,y,theta,tau1,tau2,tau3,tau4\n");
    for i in 0..rows {
        text.push_str(&row(i));
        text.push('\n');
    }
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

fn varied(i: usize) -> String {
    let t = i as f64 * 0.001;
    format!(
        "{t},{},{},{},{},{},{},{}",
        0.01 * t,
        0.0,
        0.0,
        t.sin(),
        t.cos(),
        -t.sin(),
        2.0 * t.cos()
    )
}

#[test]
fn bad_logs_and_options_are_refused_by_name_and_write_nothing() {
    let dir = temp_dir("bad");
    let base = base();
    let refused = |args: &[&str], words: &[&str]| {
        let mut all = vec!["identify"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--scenario", &base, "--out", "out"]);
        let o = mecanum(&all, &dir);
        assert_refused(&o, words);
        assert!(
            !dir.join("out").exists(),
            "{args:?} wrote its output directory"
        );
    };
    let short = write_log(&dir, "short.csv", 20, varied);
    refused(&[&short], &["short.csv", "20 samples are too few"]);
    let constant = write_log(&dir, "constant.csv", 2000, |i| {
        format!("{},0,0,0,1,2,3,4", i as f64 * 0.001)
    });
    refused(
        &[&constant],
        &["constant.csv", "constant", "excites no inertia"],
    );
    let nan = write_log(&dir, "nan.csv", 2000, |i| {
        if i == 700 {
            format!("{},NaN,0,0,1,2,3,4", i as f64 * 0.001)
        } else {
            varied(i)
        }
    });
    refused(&[&nan], &["nan.csv", "line 702", "column x is NaN"]);
    let backwards = write_log(&dir, "backwards.csv", 2000, |i| {
        varied(if i == 900 { 100 } else { i })
    });
    refused(
        &[&backwards],
        &["backwards.csv", "line 902", "does not come after"],
    );
    let uneven = write_log(&dir, "uneven.csv", 2000, |i| {
        varied(if i < 1500 { i } else { 2 * i })
    });
    refused(
        &[&uneven],
        &["uneven.csv", "not evenly spaced", "data row 1501"],
    );
    // A fit that a bound excludes, and options that are not understood.
    let dir2 = temp_dir("bound");
    truth(&dir2);
    let o = mecanum(
        &[
            "identify",
            "run/deploy-nominal-stsmc.csv",
            "--scenario",
            &base,
            "--out",
            "out",
            "--bound",
            "mass=6..9",
        ],
        &dir2,
    );
    assert_refused(&o, &["mass", "least-squares fit", "outside --bound [6, 9]"]);
    assert!(!dir2.join("out").exists());
    let long = write_log(&dir, "long.csv", 4000, varied);
    refused(
        &[&long, "--fix", "masss=3"],
        &["--fix", "unknown parameter \"masss\"", "yaw_inertia"],
    );
    refused(
        &[&long, "--fix", "mass=-1"],
        &["--fix mass=-1", "physical range"],
    );
    refused(
        &[&long, "--prior", "mass=8"],
        &["--prior", "name=mean+-half_width"],
    );
    refused(
        &[&long, "--prior", "mass=8+-1", "--fix", "mass"],
        &["--prior mass=8 +- 1", "is held", "--fix"],
    );
    refused(&[&long, "--friction", "cubic"], &["--friction \"cubic\""]);
    refused(&[&long, "--window", "0"], &["--window 0"]);
    // Without wheel speeds, --balance wheels cannot be fitted.
    refused(
        &[&long, "--balance", "wheels"],
        &["long.csv", "--balance wheels needs wheel speeds"],
    );
}

#[test]
fn excite_replayed_on_the_plant_then_identify_gives_mass_and_wheel_inertia_apart() {
    let dir = temp_dir("excite");
    let base = base();
    let o = mecanum(
        &[
            "excite",
            "--scenario",
            &base,
            "--out",
            "ex",
            "--duration",
            "40",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in ["excite.csv", "excite.json", "excite.md"] {
        assert!(dir.join("ex").join(file).is_file(), "{file}");
    }
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ex/excite.json")).unwrap())
            .unwrap();
    assert!(e["peak_torque"].as_f64().unwrap() <= 0.8 * 12.0 + 1e-9);
    assert!(e["extent"][0].as_f64().unwrap() <= 1.5 && e["extent"][2].as_f64().unwrap() <= 1.0);
    // The robot: the base with its mass and wheel inertia changed.
    std::fs::write(
        dir.join("robot.toml"),
        format!("extends = {base:?}\n[robot]\nmass = 9.0\nwheel_inertia = 0.25\n[friction]\nbase = [0.3, 0.4, 0.35, 0.45]\namplitude = [0.0, 0.0, 0.0, 0.0]\n"),
    )
    .unwrap();
    let o = mecanum(
        &[
            "replay",
            "--torques",
            "ex/excite.csv",
            "--scenario",
            "robot.toml",
            "--every",
            "10",
            "--out",
            "log.csv",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = mecanum(
        &["identify", "log.csv", "--scenario", &base, "--out", "id"],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("id/identify.json")).unwrap())
            .unwrap();
    let value = |name: &str| estimate(&fit, name);
    assert!(
        (value("mass") - 9.0).abs() < 0.01 * 9.0,
        "{}",
        value("mass")
    );
    assert!(
        (value("wheel_inertia") - 0.25).abs() < 0.001 * 0.25,
        "{}",
        value("wheel_inertia")
    );
    assert!(
        (value("friction4") - 0.45).abs() < 0.001 * 0.45,
        "{}",
        value("friction4")
    );
    // An excitation shorter than its period, or an area nothing fits in.
    let o = mecanum(
        &[
            "excite",
            "--scenario",
            &base,
            "--out",
            "bad",
            "--duration",
            "5",
        ],
        &dir,
    );
    assert_refused(&o, &["--duration 5 s is shorter than one period"]);
    let o = mecanum(
        &["excite", "--scenario", &base, "--out", "bad", "--area=-1"],
        &dir,
    );
    assert_refused(&o, &["--area -1"]);
    assert!(!dir.join("bad").exists());
}
