//! `mecanum bench`: the performance figures on this machine, each next to
//! its target ([`TARGETS`]) with met/missed.
//!
//! Per-call timings are the median over 7 batches of the mean time per call
//! in a batch of at least 20 ms, after 100 ms of warm-up. Whole runs are timed once each (they are
//! long); `reproduce` runs as a child process so its peak memory (maximum
//! resident set size from `getrusage`) is its own.

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use mecanum_sim::studies::bench::{LoopFixture, PlantFixture, beyond_disturbed};
use mecanum_sim::studies::sweep::{RunOptions, Shard, SweepOutcome, run_sweep};
use mecanum_sim::{ControllerId, PlantKind, RunSettings, run_scenario_with};

use crate::error::CliError;

/// Arguments of `mecanum bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Skip the slow parts (100 s runs at dt = 1e-4, reproduce) and use a small sweep.
    #[arg(long)]
    pub quick: bool,
}

/// Median over 7 batches of the mean ns per call of `f`, after 100 ms of
/// warm-up (caches, branch predictors and the CPU clock settle first).
fn ns_per_call(mut f: impl FnMut()) -> f64 {
    let warm = Instant::now();
    while warm.elapsed() < Duration::from_millis(100) {
        f();
    }
    let mut batch = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..batch {
            f();
        }
        if t.elapsed() >= Duration::from_millis(20) {
            break;
        }
        batch *= 2;
    }
    let mut samples: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..batch {
                f();
            }
            t.elapsed().as_nanos() as f64 / batch as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[3]
}

/// A performance target: a figure must stay at or below (or, for
/// throughputs, at or above) `bound`, in the unit the table prints.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// The bound, in the printed unit.
    pub bound: f64,
    /// True for throughputs (more is better).
    pub at_least: bool,
    /// The printed unit.
    pub unit: &'static str,
}

impl Target {
    const fn at_most(bound: f64, unit: &'static str) -> Target {
        Target {
            bound,
            at_least: false,
            unit,
        }
    }

    const fn at_least(bound: f64, unit: &'static str) -> Target {
        Target {
            bound,
            at_least: true,
            unit,
        }
    }

    /// `"<= 150 ms"` and `"met"` / `"missed"` for a measured `value`.
    pub fn judge(&self, value: f64) -> (String, &'static str) {
        let (sign, met) = if self.at_least {
            (">=", value >= self.bound)
        } else {
            ("<=", value <= self.bound)
        };
        // "<= 150 ms", but "<= 1.3x fxafc-g's" for a ratio.
        let gap = if self.unit.starts_with('x') { "" } else { " " };
        (
            format!("{sign} {}{gap}{}", self.bound, self.unit),
            if met { "met" } else { "missed" },
        )
    }
}

/// The targets the table judges (the performance issue's table, measured
/// on a 2-core machine; the figures vary by up to 30 % between runs there).
pub struct Targets {
    /// FXAFC-G `evaluate` + `state_derivative`, ns.
    pub fxafc_g_step: Target,
    /// FXAFC-GS's step over FXAFC-G's.
    pub fxafc_gs_step_ratio: Target,
    /// A 100 s FXAFC-G run at dt = 1e-3, one thread, ms.
    pub fxafc_g_run: Target,
    /// A 100 s STSMC run at dt = 1e-3, one thread, ms.
    pub stsmc_run: Target,
    /// The continuous-mode sweep, runs per minute.
    pub sweep: Target,
    /// `reproduce` at its defaults, wall, s.
    pub reproduce: Target,
    /// Peak memory of `reproduce`, MB.
    pub reproduce_memory: Target,
}

/// The targets of this build.
pub const TARGETS: Targets = Targets {
    fxafc_g_step: Target::at_most(300.0, "ns"),
    fxafc_gs_step_ratio: Target::at_most(1.3, "x fxafc-g's"),
    fxafc_g_run: Target::at_most(150.0, "ms"),
    stsmc_run: Target::at_most(20.0, "ms"),
    sweep: Target::at_least(4000.0, "runs/min"),
    reproduce: Target::at_most(4.0, "s"),
    reproduce_memory: Target::at_most(100.0, "MB"),
};

/// Runs the command: one table row per figure.
pub fn execute(args: Args) -> Result<(), CliError> {
    println!(
        "# mecanum bench ({} threads available)\n",
        rayon::current_num_threads()
    );
    println!("| figure | value | target | |\n|---|---|---|---|");
    // Every controller the fixture scenario configures (a test checks that
    // it configures every controller of the registry).
    let scenario = beyond_disturbed();
    let controllers = scenario.controller_ids();
    controller_steps(&controllers);
    plant_derivatives();
    closed_loop_steps(&controllers);
    let steps: &[f64] = if args.quick { &[1e-3] } else { &[1e-3, 1e-4] };
    for &dt in steps {
        whole_runs(&scenario, &controllers, dt)?;
    }
    let sweep = sweep_throughput(if args.quick { 8 } else { 40 })?;
    let (target, mark) = TARGETS.sweep.judge(sweep);
    println!(
        "| sweep throughput, 30 s runs at dt = 1e-3, 3 controllers, all cores | {sweep:.0} runs/min | {target} | {mark} |"
    );
    if !args.quick {
        reproduce_row()?;
    }
    Ok(())
}

/// The target a controller's step is judged by, given the steps timed so far.
fn step_target(
    kind: ControllerId,
    ns: f64,
    timed: &[(ControllerId, f64)],
) -> (String, &'static str) {
    match kind {
        ControllerId::FxafcG => TARGETS.fxafc_g_step.judge(ns),
        ControllerId::FxafcGs => {
            let of_g = timed
                .iter()
                .find(|(k, _)| *k == ControllerId::FxafcG)
                .map_or(f64::NAN, |(_, g)| ns / g);
            let (target, mark) = TARGETS.fxafc_gs_step_ratio.judge(of_g);
            (format!("{target} (now {of_g:.2}x)"), mark)
        }
        _ => (String::new(), ""),
    }
}

/// One row per controller: `evaluate` + `state_derivative`.
fn controller_steps(controllers: &[ControllerId]) {
    let mut timed = Vec::new();
    for &kind in controllers {
        let mut fixture = LoopFixture::new(kind);
        let ns = ns_per_call(|| {
            black_box(fixture.controller_step());
        });
        timed.push((kind, ns));
        let (target, mark) = step_target(kind, ns, &timed);
        println!(
            "| controller step, {} (evaluate + state derivative) | {ns:.0} ns | {target} | {mark} |",
            kind.name()
        );
    }
}

/// One row per plant model: its derivative.
fn plant_derivatives() {
    for plant in PlantKind::ANALYTIC {
        let mut fixture = PlantFixture::new(plant);
        let ns = ns_per_call(|| {
            black_box(fixture.derivative(black_box(2.0)));
        });
        println!("| plant derivative, {} | {ns:.0} ns | | |", plant.name());
    }
}

/// One row per controller: a closed-loop RK4 step.
fn closed_loop_steps(controllers: &[ControllerId]) {
    for &kind in controllers {
        let mut fixture = LoopFixture::new(kind);
        let mut rk4 = fixture.rk4();
        let start = fixture.state.clone();
        let ns = ns_per_call(|| {
            black_box(fixture.closed_loop_rk4_step(&mut rk4, &start, 1e-3));
        });
        println!("| closed-loop RK4 step, {} | {ns:.0} ns | | |", kind.name());
    }
}

/// One row per controller: a whole 100 s run at `dt`, one thread.
fn whole_runs(
    scenario: &mecanum_sim::Scenario,
    controllers: &[ControllerId],
    dt: f64,
) -> Result<(), CliError> {
    for &kind in controllers {
        let settings = RunSettings {
            dt,
            detail_window: None,
            ..RunSettings::from_scenario(scenario)
        };
        let t = Instant::now();
        run_scenario_with(scenario, kind, &settings)
            .map_err(|f| CliError::Failed(f.error.to_string()))?;
        let wall = t.elapsed().as_secs_f64();
        let (target, mark) = match (kind, dt == 1e-3) {
            (ControllerId::FxafcG, true) => TARGETS.fxafc_g_run.judge(wall * 1e3),
            (ControllerId::Stsmc, true) => TARGETS.stsmc_run.judge(wall * 1e3),
            _ => (String::new(), ""),
        };
        println!(
            "| 100 s run, {}, dt = {dt:e} (one thread) | {:.1} ms, real-time factor {:.0} | {target} | {mark} |",
            kind.name(),
            wall * 1e3,
            100.0 / wall
        );
    }
    Ok(())
}

/// The rows of `reproduce`'s wall time and peak memory.
fn reproduce_row() -> Result<(), CliError> {
    let (wall, peak_mb) = reproduce_wall_and_memory()?;
    let (target, mark) = TARGETS.reproduce.judge(wall);
    println!(
        "| `reproduce` at its defaults (6 runs x 100 s at dt = 1e-4) | {wall:.1} s | {target} | {mark} |"
    );
    let (target, mark) = TARGETS.reproduce_memory.judge(peak_mb.unwrap_or(f64::NAN));
    match peak_mb {
        Some(mb) => {
            println!("| peak memory of `reproduce` (max RSS) | {mb:.0} MB | {target} | {mark} |")
        }
        None => {
            println!("| peak memory of `reproduce` | not measured on this platform | {target} | |")
        }
    }
    Ok(())
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mecanum-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs/minute of a sweep of `samples` x 3 controllers of 30 s at dt = 1e-3.
fn sweep_throughput(samples: u64) -> Result<f64, CliError> {
    let dir = temp_dir("sweep");
    let sweep = mecanum_sim::studies::bench::throughput_sweep(&dir, samples)
        .map_err(|e| CliError::Failed(format!("cannot set up the benchmark sweep: {e}")))?;
    let t = Instant::now();
    let outcome = run_sweep(
        &sweep,
        Shard::WHOLE,
        &dir.join("out"),
        &RunOptions::default(),
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    let wall = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    match outcome {
        SweepOutcome::Complete { ran, .. } => Ok(ran as f64 / wall * 60.0),
        SweepOutcome::Stopped { .. } => Err(CliError::Failed("the benchmark sweep stopped".into())),
    }
}

/// Wall time and peak memory (MB) of `mecanum reproduce` at its defaults, as a child process.
fn reproduce_wall_and_memory() -> Result<(f64, Option<f64>), CliError> {
    let exe = std::env::current_exe().map_err(|e| CliError::Failed(e.to_string()))?;
    let out = temp_dir("reproduce");
    let t = Instant::now();
    let status = Command::new(exe)
        .args(["reproduce", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(|e| CliError::Failed(format!("cannot start reproduce: {e}")))?;
    let wall = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    if !status.success() {
        return Err(CliError::Failed(format!("reproduce failed: {status}")));
    }
    Ok((wall, peak_child_memory_mb()))
}

#[cfg(unix)]
fn peak_child_memory_mb() -> Option<f64> {
    // SAFETY: getrusage writes into the struct we pass; RUSAGE_CHILDREN covers waited-for children.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    // ru_maxrss is in kilobytes on Linux.
    (rc == 0).then(|| usage.ru_maxrss as f64 / 1024.0)
}

#[cfg(not(unix))]
fn peak_child_memory_mb() -> Option<f64> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_judge_both_directions_and_the_boundary() {
        let time = Target::at_most(150.0, "ms");
        assert_eq!(time.judge(150.0), ("<= 150 ms".to_string(), "met"));
        assert_eq!(time.judge(150.1).1, "missed");
        assert_eq!(time.judge(f64::NAN).1, "missed");
        assert_eq!(
            TARGETS.sweep.judge(4000.0),
            (">= 4000 runs/min".to_string(), "met")
        );
        assert_eq!(TARGETS.sweep.judge(3999.0).1, "missed");
        assert_eq!(
            TARGETS.fxafc_gs_step_ratio.judge(1.1).0,
            "<= 1.3x fxafc-g's"
        );
    }
}
