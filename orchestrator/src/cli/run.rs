//! `swarm run CONFIG`.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use orchestrator::run::{default_out, run, RunOptions};

/// Run a scenario: one agent process per robot, a progress bar, the record
/// in `--out`, and a table of how each agent did at the end.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    pub config: PathBuf,
    /// Where to write the record [default: runs/<scenario>-<time>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the scenario's number of steps.
    #[arg(long)]
    pub steps: Option<u32>,
    /// Pace the clock to at most this many steps per second.
    #[arg(long)]
    pub rate: Option<f64>,
}

pub fn main(args: &Args) -> Result<()> {
    let scenario = orchestrator::config::load_with(&args.config, args.seed, args.steps)?;
    if let Some(rate) = args.rate {
        if !(rate > 0.0 && rate.is_finite()) {
            bail!("--rate must be a positive number of steps per second, got {rate}");
        }
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(&scenario));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let n = scenario.n_robots();
    eprintln!("swarm: running {} with {n} agents into {}", scenario.name, out.display());
    let outcome = runtime.block_on(run(
        scenario,
        RunOptions { out, rate: args.rate, progress: std::io::stderr().is_terminal() },
    ))?;
    println!("{}", outcome.table);
    println!(
        "{} steps, {} agent(s) lost{}; record in {}",
        outcome.steps_completed,
        outcome.agents_lost,
        if outcome.stopped_early { ", stopped early" } else { "" },
        outcome.dir.display()
    );
    Ok(())
}
