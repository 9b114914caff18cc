//! Grip and the drives' null-space friction from the command line: the
//! floor's friction and the drives' friction estimate are checked by key,
//! `check` reports what the motion asks of the floor, and a run's metrics
//! and trace carry the wheels' traction.

mod common;

use common::{assert_refused, mecanum, short};

#[test]
fn a_floor_or_a_drive_friction_out_of_range_is_refused_by_key() {
    let dir = common::temp_dir("grip-bad");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    for (set, key) in [
        ("plant.floor_friction=0.0", "plant.floor_friction"),
        ("plant.floor_friction=-0.5", "plant.floor_friction"),
        ("plant.floor_friction=20.0", "plant.floor_friction"),
        (
            "actuator.null_space_friction=[0.3,-0.1,0.3,0.3]",
            "actuator.null_space_friction",
        ),
        (
            "actuator.null_space_friction=[0.3,0.3,1e999,0.3]",
            "actuator.null_space_friction",
        ),
    ] {
        assert_refused(&mecanum(&["check", "s.toml", "--set", set], &dir), &[key]);
    }
    // The MuJoCo table's old key for the floor is gone.
    let o = mecanum(
        &[
            "check",
            "s.toml",
            "--set",
            "plant.model=\"mujoco\"",
            "--set",
            "plant.mujoco.friction=0.8",
        ],
        &dir,
    );
    assert_refused(&o, &["friction"]);
}

#[test]
fn check_says_what_the_motion_asks_of_the_floor_and_a_run_measures_it() {
    let dir = common::temp_dir("grip-check");
    std::fs::write(dir.join("s.toml"), short()).unwrap();
    let o = mecanum(&["check", "s.toml"], &dir);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(out.contains("Grip (docs/model.md §14)"), "{out}");
    assert!(out.contains("mu = 0.8"), "{out}");
    // Half the floor's friction: the same motion asks twice the share.
    let o = mecanum(
        &["check", "s.toml", "--set", "plant.floor_friction=0.4"],
        &dir,
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("mu = 0.4"));
    let o = mecanum(
        &["run", "s.toml", "--controller", "stsmc", "--out", "run"],
        &dir,
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let metrics = std::fs::read_to_string(dir.join("run/metrics.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&metrics).unwrap();
    let peak = json["runs"][0]["grip"]["peak_traction_ratio"]
        .as_f64()
        .unwrap();
    assert!(peak > 0.0 && peak.is_finite(), "{metrics}");
    assert!(
        json["runs"][0]["grip"]["peak_slip_speed"].is_null(),
        "{metrics}"
    );
}
