//! `mecanum sweep-merge`: joins the shard directories of one sweep.

use std::path::PathBuf;

use mecanum_sim::sweep::merge_shards;

use crate::error::CliError;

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

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let _lock = super::lock_output(&args.out)?;
    let results = merge_shards(&args.shards, &args.out, args.force).map_err(|e| match e {
        // Shards that do not make one complete sweep, or a used --out: refused.
        mecanum_sim::sweep::SweepError::Directory { .. } => CliError::Input(e.to_string()),
        other => CliError::Failed(other.to_string()),
    })?;
    let title = format!(
        "{} (merged, {} samples)",
        results.manifest.sweep_file, results.manifest.samples
    );
    super::sweep::print_results(&args.out, &title, &results)
}
