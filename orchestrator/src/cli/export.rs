//! `swarm export RUN_DIR --mcap FILE`.

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Write a run's record as an MCAP file for Foxglove: robots' and targets'
/// poses, every recorded posterior as a foxglove.Grid, links, sensing
/// domains and obstacles as scene updates, events as logs, the agents'
/// estimates; one set of channels per agent, step k at time k seconds.
#[derive(clap::Args)]
pub struct Args {
    /// The record (`swarm run --out`).
    pub run_dir: PathBuf,
    /// The MCAP file to write.
    #[arg(long, value_name = "FILE")]
    pub mcap: PathBuf,
}

pub fn main(args: &Args) -> Result<()> {
    let done = orchestrator::export::export(&args.run_dir, &args.mcap)
        .with_context(|| format!("exporting {} to {}", args.run_dir.display(), args.mcap.display()))?;
    println!(
        "{}: {} messages on {} channels, steps 1..{}",
        args.mcap.display(),
        done.messages,
        done.channels,
        done.steps
    );
    Ok(())
}
