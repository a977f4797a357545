//! `swarm check CONFIG`.

use std::path::PathBuf;

use anyhow::Result;
use orchestrator::config::memory;

/// Validate a scenario config and say precisely what is wrong.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    pub config: PathBuf,
}

pub fn main(args: &Args) -> Result<()> {
    // `load` refuses a scenario this machine cannot hold; an accepted one
    // shows its estimate, so the margin is visible before a run.
    let scenario = orchestrator::config::load(&args.config)?;
    println!(
        "{}: ok ({} robots, {} targets, {} steps, network {}, estimators {}; needs {}, {} available)",
        args.config.display(),
        scenario.n_robots(),
        scenario.n_targets(),
        scenario.steps,
        scenario.network.name(),
        scenario.estimators.iter().map(|e| e.name()).collect::<Vec<_>>().join(", "),
        memory::estimate(&scenario),
        memory::available(),
    );
    Ok(())
}
