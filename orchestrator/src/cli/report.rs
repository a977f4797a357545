//! `swarm report RUN_DIR`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use orchestrator::report::{self, Options};

/// Draw a run's figures and summary into RUN_DIR/report/: MAP error and
/// entropy per agent against CF, PDFs with the truth, robots and links,
/// bytes per link, CB size against its bound, the links up per step, and
/// summary.md; for planned robots also the trajectories, tr(P) and the
/// clearance to obstacles. A folder of trial-*/ records is averaged over its trials.
#[derive(clap::Args)]
pub struct Args {
    /// The record (`swarm run --out`), or a folder of trial-*/ records.
    pub run_dir: PathBuf,
    /// The steps whose PDFs to draw, e.g. 1,10,50 [default: every step
    /// with a recorded PDF of the agent].
    #[arg(long, value_delimiter = ',')]
    pub steps: Option<Vec<u32>>,
    /// Whose PDFs to draw [default: 0].
    #[arg(long)]
    pub agent: Option<u16>,
    /// For planned robots: the steps to draw the sensing domains and
    /// plans at in trajectories.svg, e.g. 1,40,80 [default: four evenly
    /// spaced, first to last].
    #[arg(long, value_delimiter = ',')]
    pub plan_steps: Option<Vec<u32>>,
}

pub fn main(args: &Args) -> Result<()> {
    let start = Instant::now();
    let options = Options {
        steps: args.steps.clone(),
        agent: args.agent.unwrap_or(0),
        plan_steps: args.plan_steps.clone(),
    };
    let report =
        report::write(&args.run_dir, &options).with_context(|| format!("reporting on {}", args.run_dir.display()))?;
    for f in &report.files {
        println!("{}", f.display());
    }
    let trials = if report.trials > 1 { format!(" from {} trials", report.trials) } else { String::new() };
    eprintln!(
        "swarm: {} files{trials} in {} ({:.2} s)",
        report.files.len(),
        report.dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
