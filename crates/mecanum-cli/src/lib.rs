//! The `mecanum` command-line tool as a library: the binary (`main.rs`)
//! parses its arguments into [`Cli`] and calls [`execute`]; the Python
//! package calls the same code (`mecanum.reproduce`), so both give the same
//! files.

pub mod commands;
pub mod error;
pub mod interrupt;
pub mod report;

use clap::{Parser, Subcommand};

pub use error::CliError;

/// Simulate and compare robust trajectory-tracking controllers for
/// four-Mecanum-wheel robots (FXAFC-G, FXAFC, STSMC, FXAFC-GS).
#[derive(Parser, Debug)]
#[command(name = "mecanum", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Reproduce the paper's Section 4: 3 controllers x 2 scenarios, figures, metrics, claims.
    Reproduce(commands::reproduce::Args),
    /// Run one scenario with one controller.
    Run(commands::run::Args),
    /// Run any controllers on any scenarios: one metrics table and overlay figures.
    Compare(commands::compare::Args),
    /// Drive a plant open-loop with a logged torque time series.
    Replay(commands::replay::Args),
    /// Fit the robot's mass, inertias and wheel friction to its logs; write them as a scenario.
    Identify(commands::identify::Args),
    /// Write a torque sequence that excites every parameter identify fits, within the torque limit and a floor area.
    Excite(commands::excite::Args),
    /// Run FXAFC-G with one part changed at a time and tabulate the metrics.
    Ablate(commands::ablate::Args),
    /// Monte Carlo robustness sweep over scenario parameters (resumable, shardable).
    Sweep(commands::sweep::Args),
    /// Merge the shard directories of one sweep.
    SweepMerge(commands::sweep_merge::Args),
    /// Tune a controller's gains over a sweep's samples with CMA-ES (resumable, bounded).
    Tune(commands::tune::Args),
    /// Validate a scenario without running it and print what the theory says about its gains.
    Check(commands::check::Args),
    /// Print a scenario as it runs: the files it extends merged, the changes applied.
    Show(commands::show::Args),
    /// Write a scenario's controller, or its robot, as an FMI 2.0 Co-Simulation unit (.fmu).
    Fmu(commands::fmu::Args),
    /// Print the performance figures on this machine (controller step, runs, reproduce, sweep, memory).
    Bench(commands::bench::Args),
    /// Draw trace CSVs as an animated GIF of the robot seen from above.
    Animate(commands::animate::Args),
    /// Serve the browser page (built by scripts/web) on 127.0.0.1.
    Web(commands::web::Args),
}

/// Runs one subcommand.
pub fn execute(command: Command) -> Result<(), CliError> {
    match command {
        Command::Reproduce(args) => commands::reproduce::execute(args),
        Command::Run(args) => commands::run::execute(args),
        Command::Compare(args) => commands::compare::execute(args),
        Command::Replay(args) => commands::replay::execute(args),
        Command::Identify(args) => commands::identify::execute(args),
        Command::Excite(args) => commands::excite::execute(args),
        Command::Ablate(args) => commands::ablate::execute(args),
        Command::Sweep(args) => commands::sweep::execute(args),
        Command::SweepMerge(args) => commands::sweep_merge::execute(args),
        Command::Tune(args) => commands::tune::execute(args),
        Command::Bench(args) => commands::bench::execute(args),
        Command::Check(args) => commands::check::execute(args),
        Command::Show(args) => commands::show::execute(args),
        Command::Fmu(args) => commands::fmu::execute(args),
        Command::Animate(args) => commands::animate::execute(args),
        Command::Web(args) => commands::web::execute(args),
    }
}
