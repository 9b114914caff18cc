//! The C and C++ examples, built with the system's gcc and g++ against the
//! static library and run:
//!
//! * `examples/c/closed_loop.c` closes the loop of paper scenario A at
//!   dt = 1e-3 (controller at 1 kHz) through the ABI; every recorded row of
//!   `mecanum run`'s trace of the same scenario (pose, wheel torques,
//!   command, disturbance estimate) equals the C program's bit for bit,
//!   with the controllers in double (`scenario-a-1khz.toml`) and in float
//!   (`scenario-a-1khz-f32.toml`, stepped by `mecanum_controller_step_f32`);
//! * `examples/cpp/test_tracking_controller.cpp` tests the
//!   ros2_control-shaped class and exits with its number of failures.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use mecanum_control::real::Precision;
use mecanum_sim::{ControllerId, Scenario, run_scenario};

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `target/<profile>`, where cargo put `libmecanum_ffi.a` for this test.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps")
        .to_path_buf()
}

/// The static library of this source tree: the one `MECANUM_FFI_STATICLIB`
/// names (the test command builds the workspace first, with this
/// library, and names it), or else one built once per test run with the
/// test's profile into its own target directory (`cargo test` builds the
/// crate as an rlib only, and the workspace's target directory is cargo's
/// while the tests run).
fn static_library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        if let Some(given) = std::env::var_os("MECANUM_FFI_STATICLIB") {
            let given = PathBuf::from(given);
            assert!(
                given.is_file(),
                "MECANUM_FFI_STATICLIB={} is not a file",
                given.display()
            );
            return given;
        }
        let profile = profile_dir();
        let release = profile.file_name().is_some_and(|n| n == "release");
        let target = profile.parent().expect("target/").join("ffi-examples");
        let mut cargo = Command::new(env!("CARGO"));
        cargo
            .args(["build", "-q", "-p", "mecanum-ffi", "--lib"])
            .env("CARGO_TARGET_DIR", &target)
            .current_dir(crate_dir());
        if release {
            cargo.arg("--release");
        }
        let status = cargo.status().expect("run cargo");
        assert!(status.success(), "cargo build -p mecanum-ffi failed");
        let library = target
            .join(if release { "release" } else { "debug" })
            .join("libmecanum_ffi.a");
        assert!(library.exists(), "{} was not built", library.display());
        library
    })
}

/// Compiles `source` with `compiler` against the header and the static library.
fn build(compiler: &str, standard: &str, source: &Path, output: &Path) {
    let library = static_library();
    let status = Command::new(compiler)
        .arg(standard)
        .args(["-O2", "-Wall", "-Wextra", "-Werror"])
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg("-I")
        .arg(crate_dir().join("examples/cpp"))
        .arg(source)
        .arg(library)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(output)
        .status()
        .unwrap_or_else(|e| panic!("cannot run {compiler} (install gcc and g++): {e}"));
    assert!(
        status.success(),
        "{compiler} failed on {}",
        source.display()
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = profile_dir().join("ffi-examples");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}

#[test]
fn c_closed_loop_equals_the_simulator_bit_for_bit() {
    let program = scratch("closed_loop");
    build(
        "gcc",
        "-std=c11",
        &crate_dir().join("examples/c/closed_loop.c"),
        &program,
    );
    for (file, precision) in [
        ("scenario-a-1khz.toml", Precision::F64),
        ("scenario-a-1khz-f32.toml", Precision::F32),
    ] {
        closed_loop_equals_the_simulator(&program, file, precision);
    }
}

/// `closed_loop` of the example's scenario `file`, its controllers in
/// `precision`, row for row against `mecanum run`.
fn closed_loop_equals_the_simulator(program: &Path, file: &str, precision: Precision) {
    let scenario_path = crate_dir().join("examples/c").join(file);
    let scenario = Scenario::load(&scenario_path).expect("the example's scenario");
    assert_eq!(
        scenario.controller_ids(),
        [
            ControllerId::FxafcG,
            ControllerId::Fxafc,
            ControllerId::Stsmc
        ]
    );
    for id in scenario.controller_ids() {
        let spec = scenario.controller_spec(id).expect("configured");
        assert_eq!(spec.precision(), precision, "{file}: {id}");
        let csv = scratch(&format!("closed-loop-{id}-{precision:?}.csv"));
        let output = Command::new(program)
            .arg(&scenario_path)
            .arg(id.to_string())
            .arg(&csv)
            .output()
            .expect("run closed_loop");
        assert!(
            output.status.success(),
            "closed_loop {id}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let text = std::fs::read_to_string(&csv).expect("the C trace");
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|line| {
                line.split(',')
                    .map(|v| v.parse().expect("a number"))
                    .collect()
            })
            .collect();
        let response = run_scenario(&scenario, id).expect("the simulator's run");
        assert_eq!(rows.len() as u64, 30_001, "one C row per sample");
        let mut compared = 0;
        for sample in response.trace.iter().chain(&response.detail) {
            let k = (sample.t / response.dt).round() as usize;
            let c = &rows[k];
            let rust: Vec<f64> = [sample.t]
                .iter()
                .chain(&sample.pose)
                .chain(&sample.torque)
                .chain(&sample.command)
                .chain(&sample.disturbance_estimate)
                .copied()
                .collect();
            for (i, (a, b)) in rust.iter().zip(c).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{file}, {id}: column {i} at t = {}: Rust {a:e}, C {b:e}",
                    sample.t
                );
            }
            compared += 1;
        }
        assert!(compared > 3000, "{id}: compared {compared} rows");
    }
}

#[test]
fn cpp_tracking_controller_passes_its_checks() {
    let program = scratch("test_tracking_controller");
    build(
        "g++",
        "-std=c++17",
        &crate_dir().join("examples/cpp/test_tracking_controller.cpp"),
        &program,
    );
    let output = Command::new(&program)
        .arg(crate_dir().join("examples/c/scenario-a-1khz.toml"))
        .output()
        .expect("run test_tracking_controller");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "the C++ checks failed:\n{stdout}");
    assert_eq!(stdout.matches("ok:").count(), 9, "{stdout}");
}
