//! `swarm check CONFIG`.

use std::path::PathBuf;

use anyhow::Result;

/// Validate a scenario config and say precisely what is wrong.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    pub config: PathBuf,
}

pub fn main(args: &Args) -> Result<()> {
    let scenario = orchestrator::config::load(&args.config)?;
    println!(
        "{}: ok ({} robots, {} targets, {} steps, network {}, estimators {})",
        args.config.display(),
        scenario.n_robots(),
        scenario.n_targets(),
        scenario.steps,
        scenario.network.name(),
        scenario.estimators.iter().map(|e| e.name()).collect::<Vec<_>>().join(", "),
    );
    Ok(())
}
