//! `mecanum sweep-merge`: joins the shard directories of one sweep.

use std::path::PathBuf;

use mecanum_plot::sweep_figures;
use mecanum_sim::sweep::{Manifest, merge_shards};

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
    let rows = merge_shards(&args.shards, &args.out, args.force)
        .map_err(|e| CliError::Input(e.to_string()))?;
    let manifest = Manifest::read(&args.out).map_err(|e| CliError::Failed(e.to_string()))?;
    let title = format!(
        "{} (merged, {} samples)",
        manifest.sweep_file, manifest.samples
    );
    sweep_figures(
        &args.out,
        &title,
        &rows,
        &manifest.controllers,
        &manifest.keys,
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    print!(
        "{}",
        std::fs::read_to_string(args.out.join("summary.md")).unwrap_or_default()
    );
    Ok(())
}
