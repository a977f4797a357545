//! `swarm run CONFIG`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use orchestrator::run::{default_out, run, Ending, RunOptions, EXIT_STOPPED};
use orchestrator::scenario::Scenario;
use orchestrator::trials::{self, TrialsOptions};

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
    /// Run this many independent trials one after another, each with the
    /// robots and targets placed at random from (seed, trial), into
    /// OUT/trial-000/ ...; then write OUT/aggregate.csv and aggregate.json.
    #[arg(long, value_name = "N")]
    pub trials: Option<u32>,
    /// Delete the record OUT holds (a previous run's or trials') before
    /// writing this one; without it, an OUT that is not empty is refused.
    /// A folder that holds no record is never deleted.
    #[arg(long)]
    pub replace: bool,
}

/// The exit status is the run's [`Ending`] (README, "Exit status").
pub fn main(args: &Args) -> Result<ExitCode> {
    // `--rate` is checked with the config's own bounds, and recorded.
    let overrides = orchestrator::config::Overrides { seed: args.seed, steps: args.steps, rate: args.rate };
    let scenario = orchestrator::config::load_overridden(&args.config, &overrides)?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&scenario));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    if let Some(trials) = args.trials {
        return main_trials(scenario, out, trials, args.rate, args.replace, &runtime);
    }
    let n = scenario.n_robots();
    eprintln!("swarm: running {} with {n} agents into {}", scenario.name, out.display());
    let outcome = runtime.block_on(run(
        scenario,
        RunOptions { out, rate: args.rate, progress: std::io::stderr().is_terminal(), replace: args.replace },
    ))?;
    println!("{}", outcome.table);
    println!(
        "{} steps, {} agent(s) lost{}; record in {}",
        outcome.steps_completed,
        outcome.agents_lost,
        if outcome.stopped_early { ", stopped early" } else { "" },
        outcome.dir.display()
    );
    let ending = outcome.ending();
    if ending != Ending::Complete {
        eprintln!("swarm: {ending} (exit status {})", ending.exit_code());
    }
    Ok(ExitCode::from(ending.exit_code()))
}

/// `--trials N`: every trial's scenario is drawn first (so a scenario that
/// cannot be randomised fails before anything starts), then they run.
fn main_trials(
    scenario: Scenario,
    out: PathBuf,
    trials: u32,
    rate: Option<f64>,
    replace: bool,
    runtime: &tokio::runtime::Runtime,
) -> Result<ExitCode> {
    let plan = trials::plan(&scenario, &out, trials).context("cannot set up the trials")?;
    let opts = TrialsOptions { rate, progress: std::io::stderr().is_terminal(), replace };
    let n = scenario.n_robots();
    eprintln!("swarm: {trials} trials of {} with {n} agents into {}", scenario.name, out.display());
    let outcome = runtime.block_on(trials::run_trials(&scenario, &out, plan, &opts, |t, total| {
        eprintln!("swarm: trial {}/{total} (seed {}) into {}", t.index + 1, t.scenario.seed, t.dir.display());
    }))?;
    println!("{}", outcome.table);
    println!(
        "{} trial(s){}; records in {}/trial-*, aggregate in {}",
        outcome.ran.len(),
        if outcome.stopped_early { ", stopped early" } else { "" },
        out.display(),
        out.join("aggregate.csv").display()
    );
    // Only the stop is known here: the trials do not hand back their
    // agents' losses (each trial's summary.json lists them).
    if outcome.stopped_early {
        eprintln!("swarm: trials stopped early (exit status {EXIT_STOPPED})");
        return Ok(ExitCode::from(EXIT_STOPPED));
    }
    Ok(ExitCode::SUCCESS)
}
