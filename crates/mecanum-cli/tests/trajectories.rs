//! Your own trajectory: `[reference.table]` (a CSV of poses) and
//! `[reference.waypoints]`, run, checked and swept like the lemniscate.

mod common;

use common::{mecanum, stderr};

/// The shipped custom-path scenario at dt = 1e-3.
fn coarse() -> String {
    common::shipped_standalone("custom-path.toml")
        .replace("[simulation]\n", "[simulation]\ndt = 1e-3\n")
}

#[test]
fn the_shipped_path_runs_and_tracks() {
    let dir = common::temp_dir("run");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(
        dir.join("sub/custom-path.csv"),
        common::shipped("custom-path.csv"),
    )
    .unwrap();
    std::fs::write(dir.join("sub/s.toml"), coarse()).unwrap();
    // Run from another directory: the table is found relative to the scenario.
    let o = mecanum(
        &[
            "run",
            "sub/s.toml",
            "--controller",
            "fxafc-g",
            "--out",
            "out",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/metrics.json")).unwrap())
            .unwrap();
    let ss = m["runs"][0]["overall"]["ss_rmse"].as_f64().unwrap();
    assert!(ss < 1e-4, "ss_rmse {ss}");
    // The trace's reference passes through the table's poses.
    let trace = std::fs::read_to_string(dir.join("out/custom-path-fxafc-g.csv")).unwrap();
    let row20 = trace.lines().find(|l| l.starts_with("20,")).unwrap();
    let cols: Vec<f64> = row20.split(',').map(|v| v.parse().unwrap()).collect();
    assert!(
        (cols[7] - 4.0).abs() < 1e-12 && (cols[8] - 2.0).abs() < 1e-12,
        "{row20}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_table_is_reported_at_its_file_and_row() {
    let dir = common::temp_dir("bad");
    std::fs::write(dir.join("s.toml"), coarse()).unwrap();
    let cases = [
        (
            common::shipped("custom-path.csv").replace("15,4,1,1.0", "15,4,x,1.0"),
            vec!["custom-path.csv:", "\"x\" is not a number"],
        ),
        (
            common::shipped("custom-path.csv").replace("15,4,1,1.0", "9,4,1,1.0"),
            vec!["custom-path.csv:", "row 4", "does not increase"],
        ),
        (
            "t,x,y,theta\n0,0,0,0\n1,1,0,0\n2,2,0,0\n".to_string(),
            vec!["at least 4 poses"],
        ),
        (
            common::shipped("custom-path.csv").replace("40,0,0,3.14", ""),
            vec!["reference.table.file", "covers [0, 35] s", "t_end = 40"],
        ),
        ("t,x,theta\n0,0,0\n".to_string(), vec!["no `y` column"]),
    ];
    for (csv, words) in cases {
        std::fs::write(dir.join("custom-path.csv"), csv).unwrap();
        for args in [&["run", "s.toml", "--out", "out"][..], &["check", "s.toml"]] {
            let cmd = args[0];
            let o = mecanum(args, &dir);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{cmd}: {e}");
            for w in &words {
                assert!(e.contains(w), "{cmd}: `{w}` missing from {e}");
            }
        }
    }
    std::fs::remove_file(dir.join("custom-path.csv")).unwrap();
    let o = mecanum(&["run", "s.toml", "--out", "out"], &dir);
    assert!(
        stderr(&o).contains("custom-path.csv: cannot read"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn waypoints_in_the_scenario_file_are_checked_at_their_keys() {
    let dir = common::temp_dir("waypoints");
    let table = "[reference.table]          # a path of one's own: poses from a CSV file (replaces the lemniscate)\nfile = \"custom-path.csv\"   # relative to this file; columns t,x,y,theta\nboundary = \"rest\"          # rest (zero velocity at both ends) | natural\n";
    assert!(common::shipped_standalone("custom-path.toml").contains(table));
    let with = |waypoints: &str| {
        common::shipped_standalone("custom-path.toml")
            .replace("[simulation]\n", "[simulation]\ndt = 1e-3\n")
            .replace(table, waypoints)
    };
    let good = "[reference.waypoints]\nt = [0.0, 10.0, 20.0, 30.0, 40.0]\nx = [0.0, 1.0, 2.0, 1.0, 0.0]\ny = [0.0, 0.5, 1.0, 0.5, 0.0]\ntheta = [0.0, 0.2, 0.4, 0.2, 0.0]\n";
    std::fs::write(dir.join("s.toml"), with(good)).unwrap();
    let o = mecanum(
        &["run", "s.toml", "--controller", "stsmc", "--out", "out"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Shape-preserving interpolation: through y = 0, 0, 1, 1, 0 the cubic
    // spline leaves [0, 1] (the waypoints' range), pchip never does.
    let steps = good.replace(
        "y = [0.0, 0.5, 1.0, 0.5, 0.0]",
        "y = [0.0, 0.0, 1.0, 1.0, 0.0]",
    );
    let y_range = |interpolation: &str| {
        let text = steps.replace(
            "theta =",
            &format!("interpolation = \"{interpolation}\"\ntheta ="),
        );
        std::fs::write(dir.join("s.toml"), with(&text)).unwrap();
        let o = mecanum(
            &[
                "run",
                "s.toml",
                "--controller",
                "stsmc",
                "--out",
                interpolation,
            ],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            dir.join(interpolation)
                .join("custom-path-stsmc-path.png")
                .exists()
        );
        let csv =
            std::fs::read_to_string(dir.join(interpolation).join("custom-path-stsmc.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let y_ref = header.iter().position(|c| *c == "y_ref").unwrap();
        csv.lines()
            .skip(1)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), row| {
                let y: f64 = row.split(',').nth(y_ref).unwrap().parse().unwrap();
                (lo.min(y), hi.max(y))
            })
    };
    let (lo, hi) = y_range("cubic");
    assert!(
        lo < -1e-3 || hi > 1.0 + 1e-3,
        "the cubic spline stays in [{lo}, {hi}]"
    );
    let (lo, hi) = y_range("pchip");
    assert!(lo >= 0.0 && hi <= 1.0, "pchip leaves [0, 1]: [{lo}, {hi}]");
    for (bad, key, word) in [
        (
            good.replace("x = [0.0, 1.0, 2.0, 1.0, 0.0]", "x = [0.0, 1.0]"),
            "reference.waypoints.x",
            "one pose per time",
        ),
        (
            good.replace(
                "t = [0.0, 10.0, 20.0, 30.0, 40.0]",
                "t = [0.0, 10.0, 10.0, 30.0, 40.0]",
            ),
            "reference.waypoints.t[2]",
            "does not increase",
        ),
        (
            "[reference.waypoint]\nt = []\n".to_string(),
            "reference",
            "did you mean `waypoints`?",
        ),
    ] {
        std::fs::write(dir.join("s.toml"), with(&bad)).unwrap();
        let o = mecanum(&["run", "s.toml", "--out", "out2"], &dir);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains(key) && e.contains(word),
            "`{key}`/`{word}` missing from {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_reads_the_table_next_to_its_base_scenario() {
    let dir = common::temp_dir("sweep");
    std::fs::create_dir_all(dir.join("scen")).unwrap();
    std::fs::write(
        dir.join("scen/custom-path.csv"),
        common::shipped("custom-path.csv"),
    )
    .unwrap();
    std::fs::write(dir.join("scen/base.toml"), coarse()).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "scenario = \"scen/base.toml\"\ncontrollers = [\"stsmc\"]\nsamples = 2\nseed = 1\n[[parameter]]\nkey = \"mismatch.mass\"\ndistribution = \"uniform\"\nlow = 0.9\nhigh = 1.1\n",
    )
    .unwrap();
    let o = mecanum(&["sweep", "sweep.toml", "--out", "sw"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = std::fs::read_to_string(dir.join("sw/runs.jsonl")).unwrap();
    assert_eq!(rows.matches("\"status\":\"ok\"").count(), 2, "{rows}");
    let _ = std::fs::remove_dir_all(&dir);
}
