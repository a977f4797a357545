//! `swarm`: the orchestrator's command line.

use std::process::ExitCode;

use clap::Parser;

mod cli;

use cli::{Cli, Command};

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Run(args) => {
            init_tracing();
            cli::run::main(&args)
        }
        Command::Check(args) => cli::check::main(&args),
        Command::Ctl(args) => cli::ctl::main(&args),
        Command::Report(args) => cli::report::main(&args),
        Command::Clean(args) => {
            init_tracing();
            cli::clean::main(&args)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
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
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).try_init();
}
