//! Scenarios that inherit (issue 22, item 2): `extends`, merged table by
//! table, chains, cycles refused, errors in the file that wrote the value,
//! and `mecanum show` for the resolved scenario.

mod common;

use common::{assert_refused, mecanum, nominal, stderr};

fn show(args: &[&str], dir: &std::path::Path) -> String {
    let o = mecanum(&[&["show"], args].concat(), dir);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_scenario_extends_another_table_by_table_and_show_prints_it_whole() {
    let dir = common::temp_dir("extends");
    std::fs::create_dir_all(dir.join("base")).unwrap();
    std::fs::write(dir.join("base/paper.toml"), nominal()).unwrap();
    std::fs::write(
        dir.join("heavy.toml"),
        "extends = \"base/paper.toml\"\nname = \"heavy\"\n\n[robot]\nmass = 9.0\n",
    )
    .unwrap();
    // A chain: light extends heavy, which extends the paper's.
    std::fs::write(
        dir.join("light.toml"),
        "extends = \"heavy.toml\"\nname = \"light\"\n\n[robot]\nmass = 7.0\n\n[reference.circle]\ncentre = [0.0, 0.0]\nradius = 1.0\nangular_rate = 0.5\ninitial_heading = 0.0\nyaw_rate = 0.0\n",
    )
    .unwrap();
    let text = show(&["heavy.toml"], &dir);
    assert!(text.contains("mass = 9.0"), "{text}");
    assert!(
        text.contains("wheel_radius = 0.05"),
        "the rest of [robot] is kept: {text}"
    );
    assert!(text.contains("[reference.lemniscate]"), "{text}");
    let text = show(&["light.toml", "--t-end", "20"], &dir);
    assert!(
        text.contains("mass = 7.0") && text.contains("name = \"light\""),
        "{text}"
    );
    // A table that chooses a kind is replaced whole.
    assert!(
        text.contains("[reference.circle]") && !text.contains("[reference.lemniscate]"),
        "{text}"
    );
    assert!(
        text.contains("t_end = 20.0") && text.contains("steady_state_from = 4.0"),
        "{text}"
    );
    // What show prints is a scenario file that reads back the same.
    std::fs::write(dir.join("resolved.toml"), &text).unwrap();
    let again = show(&["resolved.toml"], &dir);
    assert_eq!(
        text.lines().skip(1).collect::<Vec<_>>(),
        again.lines().skip(1).collect::<Vec<_>>()
    );
    // The extending scenario runs.
    let o = mecanum(
        &[
            "run",
            "light.toml",
            "--t-end",
            "1",
            "--dt",
            "1e-3",
            "--controller",
            "stsmc",
            "--out",
            "r",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_name_the_file_that_wrote_the_value_and_cycles_are_refused() {
    let dir = common::temp_dir("extends-errors");
    std::fs::write(dir.join("paper.toml"), nominal()).unwrap();
    std::fs::write(
        dir.join("child.toml"),
        "extends = \"paper.toml\"\nname = \"child\"\n\n[robot]\nmass = -1.0\n",
    )
    .unwrap();
    let o = mecanum(&["check", "child.toml"], &dir);
    assert_refused(&o, &["child.toml:5", "robot.mass"]);
    // A bad value written by the parent is located in the parent.
    let broken = nominal().replace("wheel_radius = 0.05", "wheel_radius = -0.05");
    assert_ne!(broken, nominal());
    std::fs::write(dir.join("broken.toml"), broken).unwrap();
    std::fs::write(
        dir.join("fine.toml"),
        "extends = \"broken.toml\"\nname = \"fine\"\n",
    )
    .unwrap();
    let o = mecanum(&["check", "fine.toml"], &dir);
    assert_refused(&o, &["broken.toml:", "robot.wheel_radius"]);
    // Cycles, a missing file, a value that is not a path.
    std::fs::write(dir.join("a.toml"), "extends = \"b.toml\"\nname = \"a\"\n").unwrap();
    std::fs::write(dir.join("b.toml"), "extends = \"a.toml\"\nname = \"b\"\n").unwrap();
    assert_refused(&mecanum(&["check", "a.toml"], &dir), &["cycle"]);
    std::fs::write(
        dir.join("self.toml"),
        "extends = \"self.toml\"\nname = \"s\"\n",
    )
    .unwrap();
    assert_refused(
        &mecanum(&["check", "self.toml"], &dir),
        &["self.toml:1", "cycle"],
    );
    std::fs::write(
        dir.join("lost.toml"),
        "extends = \"nowhere.toml\"\nname = \"l\"\n",
    )
    .unwrap();
    assert_refused(
        &mecanum(&["check", "lost.toml"], &dir),
        &["lost.toml:1", "cannot read the file it extends"],
    );
    std::fs::write(dir.join("number.toml"), "extends = 3\nname = \"n\"\n").unwrap();
    assert_refused(
        &mecanum(&["check", "number.toml"], &dir),
        &["must be the path"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pose_table_is_read_beside_the_file_that_names_it() {
    let dir = common::temp_dir("extends-table");
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    std::fs::create_dir_all(dir.join("lib")).unwrap();
    std::fs::copy(
        root.join("scenarios/custom-path.csv"),
        dir.join("lib/path.csv"),
    )
    .unwrap();
    std::fs::write(dir.join("lib/paper.toml"), nominal()).unwrap();
    std::fs::write(
        dir.join("lib/table.toml"),
        "extends = \"paper.toml\"\nname = \"table\"\n\n[simulation]\nt_end = 40.0\ndetail_window = [30.0, 31.0]\n\n[reference.table]\nfile = \"path.csv\"\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("mine.toml"),
        "extends = \"lib/table.toml\"\nname = \"mine\"\n",
    )
    .unwrap();
    let text = show(&["mine.toml"], &dir);
    let expected = std::fs::canonicalize(dir.join("lib/path.csv")).unwrap();
    assert!(
        text.contains(&format!("file = \"{}\"", expected.display())),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_derived_scenarios_are_short_files_that_extend_the_papers() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    for (file, has) in [
        (
            "scenarios/paper-nominal-1khz.toml",
            &["[sampling]", "rate = 1000.0", "[controllers.stsmc]"][..],
        ),
        (
            "scenarios/custom-path.toml",
            &["[reference.table]", "t_end = 40.0"][..],
        ),
        (
            "scenarios/beyond/rigid-body-disturbed.toml",
            &[
                "model = \"rigid-body\"",
                "frequency = 4.0",
                "[controllers.fxafc-gs.saturation]",
            ][..],
        ),
    ] {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        assert!(text.contains("extends = "), "{file}");
        assert!(
            text.lines().count() < 60,
            "{file} is {} lines",
            text.lines().count()
        );
        let resolved = show(&[file], root);
        for h in has {
            assert!(resolved.contains(h), "{file} lacks {h}: {resolved}");
        }
    }
}

#[test]
fn a_controller_without_a_table_runs_with_its_defaults() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let dir = common::temp_dir("defaults");
    let out = dir.join("gs");
    let o = mecanum(
        &[
            "run",
            "scenarios/paper-nominal.toml",
            "--controller",
            "fxafc-gs",
            "--t-end",
            "1",
            "--dt",
            "1e-3",
            "--out",
            out.to_str().unwrap(),
        ],
        root,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("nominal-fxafc-gs.csv").exists());
    // An empty table takes the defaults too, and the scenario then runs it.
    std::fs::write(
        dir.join("with-gs.toml"),
        format!(
            "extends = {:?}\n\n[controllers.fxafc-gs]\n",
            root.join("scenarios/paper-nominal.toml")
                .display()
                .to_string()
        ),
    )
    .unwrap();
    let text = show(&["with-gs.toml"], &dir);
    assert!(text.contains("[controllers.fxafc-gs.saturation]"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
