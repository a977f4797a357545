//! The `swarm` command line: one module per subcommand. Doc comments are
//! the help text.

pub mod check;
pub mod clean;
pub mod ctl;
pub mod export;
pub mod list;
pub mod logs;
pub mod report;
pub mod run;

use clap::{Parser, Subcommand};

/// Run a swarm of robots, each its own process, that estimate targets by
/// distributed Bayesian filtering over shared memory.
#[derive(Parser)]
#[command(name = "swarm", version)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    Run(run::Args),
    Check(check::Args),
    Clean(clean::Args),
    Ctl(ctl::Args),
    List(list::Args),
    Export(export::Args),
    Logs(logs::Args),
    Report(report::Args),
}
