//! `mecanum sweep-merge`: joins the shard directories of one sweep.

use std::path::PathBuf;

use mecanum_sim::studies::sweep::{read_shards, write_merged};

use crate::error::CliError;
use mecanum_sim::files::output_plan::{Existing, OutputPlan};

/// Arguments of `mecanum sweep-merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Finished shard directories (all N shards of one sweep).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output directory of the merged sweep.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Overwrite files in a non-empty output directory.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command: checks the shards, then takes `--out` (never one of
/// them) and writes the merged sweep there.
pub fn execute(args: Args) -> Result<(), CliError> {
    let refused = |e: mecanum_sim::studies::sweep::SweepError| match e {
        // Shards that do not make one complete sweep: refused.
        mecanum_sim::studies::sweep::SweepError::Directory { .. } => CliError::Input(e.to_string()),
        other => CliError::Failed(other.to_string()),
    };
    let (manifest, rows) = read_shards(&args.shards).map_err(refused)?;
    let mut plan = OutputPlan::new(&args.out);
    for shard in &args.shards {
        plan.input_directory(shard);
    }
    super::sweep::plan_sweep_results(&mut plan)?;
    let _outputs = plan.take(args.force, Existing::Refuse)?;
    let results = write_merged(&args.out, manifest, rows).map_err(refused)?;
    let title = format!(
        "{} (merged, {} samples)",
        results.manifest.sweep_file, results.manifest.samples
    );
    super::sweep::print_results(&args.out, &title, &results)
}
