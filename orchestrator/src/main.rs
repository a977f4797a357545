//! `swarm`: the orchestrator's command line.

use std::process::ExitCode;

use clap::Parser;

mod cli;

use cli::{Cli, Command};

/// Exit status: 0 success, 1 an error (printed), 2 a usage error (clap);
/// `swarm run` also 3 (stopped early) and 4 (an agent lost without being
/// asked), see `orchestrator::run::Ending` and README, "Exit status".
fn main() -> ExitCode {
    let success = |()| ExitCode::SUCCESS;
    let result = match Cli::parse().command {
        Command::Run(args) => {
            init_tracing();
            cli::run::main(&args)
        }
        Command::Check(args) => cli::check::main(&args).map(success),
        Command::Ctl(args) => cli::ctl::main(&args).map(success),
        Command::Export(args) => cli::export::main(&args).map(success),
        Command::List(args) => cli::list::main(&args).map(success),
        Command::Logs(args) => cli::logs::main(&args).map(success),
        Command::Report(args) => cli::report::main(&args).map(success),
        Command::Clean(args) => {
            init_tracing();
            cli::clean::main(&args).map(success)
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("swarm: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Logging to stderr, filtered by `RUST_LOG` (default: warnings).
fn init_tracing() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}
