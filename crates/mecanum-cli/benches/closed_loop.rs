//! `cargo bench`: controller steps, plant derivatives, closed-loop RK4 steps
//! and a 100 s run at dt = 1e-3, on the paper's scenario B.
//! `mecanum bench` prints the same figures plus whole-run, reproduce and sweep
//! timings without divan; after divan's table, this binary prints
//! `mecanum bench --quick`'s, each figure next to its target with met/missed.

use divan::{Bencher, black_box};
use mecanum_sim::studies::bench::{LoopFixture, PlantFixture};
use mecanum_sim::{ControllerId, PlantKind, RunSettings, run_scenario_with};

fn main() {
    divan::main();
    println!();
    if let Err(e) =
        mecanum_cli::commands::bench::execute(mecanum_cli::commands::bench::Args { quick: true })
    {
        eprintln!("the targets table failed: {e:?}");
        std::process::exit(1);
    }
}

/// The controllers the step fixture's scenario configures (every one of the registry).
fn fixture_controllers() -> Vec<&'static str> {
    let ids = mecanum_sim::studies::bench::beyond_disturbed().controller_ids();
    ids.into_iter().map(ControllerId::name).collect()
}

/// The controllers of the paper's scenario B.
fn paper_controllers() -> Vec<&'static str> {
    let ids = mecanum_sim::studies::bench::paper_disturbed().controller_ids();
    ids.into_iter().map(ControllerId::name).collect()
}

fn plants() -> Vec<&'static str> {
    PlantKind::ANALYTIC.iter().map(PlantKind::name).collect()
}

fn kind(name: &str) -> ControllerId {
    name.parse().expect("known")
}

/// `evaluate` + `state_derivative` (81 rules for the fuzzy controllers).
#[divan::bench(args = fixture_controllers())]
fn controller_step(bencher: Bencher, controller: &str) {
    let mut fixture = LoopFixture::new(kind(controller));
    bencher.bench_local(|| black_box(fixture.controller_step()));
}

/// One plant derivative.
#[divan::bench(args = plants())]
fn plant_derivative(bencher: Bencher, plant: &str) {
    let mut fixture = PlantFixture::new(PlantKind::from_name(plant).expect("known"));
    bencher.bench_local(|| black_box(fixture.derivative(black_box(2.0))));
}

/// One closed-loop RK4 step (four evaluations of plant and controller).
#[divan::bench(args = fixture_controllers())]
fn closed_loop_rk4_step(bencher: Bencher, controller: &str) {
    let mut fixture = LoopFixture::new(kind(controller));
    let mut rk4 = fixture.rk4();
    let start = fixture.state.clone();
    bencher.bench_local(|| black_box(fixture.closed_loop_rk4_step(&mut rk4, &start, 1e-3)));
}

/// A whole 100 s run at dt = 1e-3 (continuous mode, one thread).
#[divan::bench(args = paper_controllers(), sample_count = 5, sample_size = 1)]
fn run_100_s_at_1e_3(bencher: Bencher, controller: &str) {
    let scenario = mecanum_sim::studies::bench::paper_disturbed();
    let settings = RunSettings {
        dt: 1e-3,
        record_interval: 0.01,
        detail_window: None,
        ..RunSettings::from_scenario(&scenario)
    };
    bencher.bench_local(|| {
        black_box(run_scenario_with(&scenario, kind(controller), &settings).expect("runs"))
    });
}

/// A whole 100 s run at dt = 1e-4 (continuous mode, one thread).
#[divan::bench(args = paper_controllers(), sample_count = 1, sample_size = 1)]
fn run_100_s_at_1e_4(bencher: Bencher, controller: &str) {
    let scenario = mecanum_sim::studies::bench::paper_disturbed();
    let settings = RunSettings {
        dt: 1e-4,
        record_interval: 0.01,
        detail_window: None,
        ..RunSettings::from_scenario(&scenario)
    };
    bencher.bench_local(|| {
        black_box(run_scenario_with(&scenario, kind(controller), &settings).expect("runs"))
    });
}

/// Sweep throughput: 10 samples x 3 controllers of 30 s at dt = 1e-3 on all
/// cores (divan prints runs per second; multiply by 60 for runs per minute).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn sweep_30_runs_of_30_s(bencher: Bencher) {
    use mecanum_sim::studies::sweep::{RunOptions, Shard, run_sweep};
    let dir = std::env::temp_dir().join(format!("mecanum-divan-sweep-{}", std::process::id()));
    let sweep = mecanum_sim::studies::bench::throughput_sweep(&dir, 10).unwrap();
    let options = RunOptions {
        force: true,
        ..RunOptions::default()
    };
    bencher
        .counter(divan::counter::ItemsCount::new(30usize))
        .bench_local(|| {
            black_box(run_sweep(&sweep, Shard::WHOLE, &dir.join("out"), &options).unwrap())
        });
    let _ = std::fs::remove_dir_all(&dir);
}

/// `mecanum reproduce` at its defaults as a child process; its peak memory
/// (maximum resident set size) is printed after the table.
#[divan::bench(sample_count = 1, sample_size = 1)]
fn reproduce_defaults(bencher: Bencher) {
    let out = std::env::temp_dir().join(format!("mecanum-divan-reproduce-{}", std::process::id()));
    bencher.bench_local(|| {
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_mecanum"))
            .args(["reproduce", "--force", "--out"])
            .arg(&out)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .stdout(std::process::Stdio::null())
            .status()
            .expect("reproduce starts");
        assert!(status.success());
    });
    let _ = std::fs::remove_dir_all(&out);
    // SAFETY: getrusage fills the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) } == 0 {
        eprintln!(
            "reproduce peak memory (max RSS of children): {:.0} MB",
            usage.ru_maxrss as f64 / 1024.0
        );
    }
}
