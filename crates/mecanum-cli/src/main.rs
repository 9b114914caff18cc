//! The `mecanum` command-line tool: reproduce the paper, run and compare
//! scenarios, replay a torque log, ablate FXAFC-G, sweep and merge sweeps.

use std::process::ExitCode;

use clap::Parser;
use mecanum_cli::{Cli, execute, interrupt};

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => e.report(),
    }
}
