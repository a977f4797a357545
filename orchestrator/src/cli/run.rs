//! `swarm run CONFIG`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use orchestrator::run::{check_transport, default_out, run, Ending, RunOptions, EXIT_STOPPED};
use orchestrator::scenario::Scenario;
use orchestrator::supervise::TransportKind;
use orchestrator::trials::{self, TrialsOptions, Vary};

/// `--transport`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Transport {
    /// One agent process per robot, iceoryx2 shared memory between all.
    Iox,
    /// One agent process running every robot as a thread, the robots
    /// talking in memory (the same record; kills, restarts and per-robot
    /// programs are refused).
    Memory,
    /// One agent process per robot, Zenoh over TCP on 127.0.0.1 through a
    /// router in swarm (the same record; the network backend).
    Zenoh,
}

impl From<Transport> for TransportKind {
    fn from(t: Transport) -> Self {
        match t {
            Transport::Iox => TransportKind::Iox,
            Transport::Memory => TransportKind::Memory,
            Transport::Zenoh => TransportKind::Zenoh,
        }
    }
}

/// `--vary`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum VaryArg {
    /// Every robot's and target's position, and the noise.
    All,
    /// Only the noise (measurement, particle and the targets' process
    /// noise): the config's geometry in every trial.
    Noise,
}

impl From<VaryArg> for Vary {
    fn from(v: VaryArg) -> Self {
        match v {
            VaryArg::All => Vary::All,
            VaryArg::Noise => Vary::Noise,
        }
    }
}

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
    /// Run this many independent trials, each with the robots and targets
    /// placed at random from (seed, trial), into OUT/trial-000/ ...; then
    /// write OUT/aggregate.csv and aggregate.json.
    #[arg(long, value_name = "N")]
    pub trials: Option<u32>,
    /// With --trials: run up to J trials side by side (default 1: one
    /// after another). The aggregate is the same whatever J.
    #[arg(long, value_name = "J", requires = "trials", value_parser = clap::value_parser!(u32).range(1..=64))]
    pub jobs: Option<u32>,
    /// With --trials: what differs between trials: `all` (every robot's
    /// and target's position, and the noise) or `noise` (only the noise:
    /// each trial its own run seed, the config's geometry) [default: all].
    #[arg(long, value_enum, value_name = "WHAT", requires = "trials")]
    pub vary: Option<VaryArg>,
    /// How the robots run: a process each over iceoryx2 (`iox`) or over
    /// Zenoh on TCP (`zenoh`), or all as threads of one process talking in
    /// memory (`memory`).
    #[arg(long, value_enum, default_value = "iox")]
    pub transport: Transport,
    /// Delete the record OUT holds (a previous run's or trials') before
    /// writing this one; without it, an OUT that is not empty is refused.
    /// A folder that holds no record is never deleted.
    #[arg(long)]
    pub replace: bool,
    /// Serve a live view of the run (field, robots, links, posteriors,
    /// errors; click a link to toggle it, buttons to pause, heal, kill,
    /// restart) at http://ADDR/: `--live` alone on 127.0.0.1 with a free
    /// port (printed), `--live=8080`, `--live=0.0.0.0:8080`.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = "", conflicts_with = "trials")]
    pub live: Option<String>,
}

/// The exit status is the run's [`Ending`] (README, "Exit status").
pub fn main(args: &Args) -> Result<ExitCode> {
    // `--rate` is checked with the config's own bounds, and recorded.
    let overrides = orchestrator::config::Overrides { seed: args.seed, steps: args.steps, rate: args.rate };
    let scenario = orchestrator::config::load_overridden(&args.config, &overrides)?;
    let transport = TransportKind::from(args.transport);
    // Before anything starts, and once for all trials.
    check_transport(&scenario, transport)?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&scenario));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    if let Some(trials) = args.trials {
        let jobs = args.jobs.unwrap_or(1) as usize;
        let vary = args.vary.map_or(Vary::All, Vary::from);
        let opts = TrialsOptions { rate: args.rate, progress: std::io::stderr().is_terminal(), replace: args.replace, jobs, transport, vary };
        return main_trials(scenario, out, trials, opts, &runtime);
    }
    let n = scenario.n_robots();
    let how = match transport {
        TransportKind::Memory => " as threads of one process",
        TransportKind::Zenoh => " over zenoh",
        TransportKind::Iox => "",
    };
    eprintln!("swarm: running {} with {n} agents{how} into {}", scenario.name, out.display());
    let outcome = runtime.block_on(run(
        scenario,
        RunOptions {
            out,
            rate: args.rate,
            progress: std::io::stderr().is_terminal(),
            replace: args.replace,
            transport,
            live: args.live.clone(),
        },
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
    opts: TrialsOptions,
    runtime: &tokio::runtime::Runtime,
) -> Result<ExitCode> {
    let plan = trials::plan(&scenario, &out, trials, opts.vary).context("cannot set up the trials")?;
    let n = scenario.n_robots();
    let side_by_side = if opts.jobs > 1 { format!(", {} at a time", opts.jobs) } else { String::new() };
    let only_noise = if opts.vary == Vary::Noise { ", varying only the noise" } else { "" };
    eprintln!("swarm: {trials} trials of {} with {n} agents{side_by_side}{only_noise} into {}", scenario.name, out.display());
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
