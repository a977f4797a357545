//! `swarm`: the orchestrator's command line.

use std::process::ExitCode;

use clap::Parser;

mod cli;

use cli::{Cli, Command};

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        // The agent sets up its own logging and exit codes.
        Command::Agent => return agent::process::main(),
        Command::Run(args) => {
            agent::process::init_tracing();
            cli::run::main(&args)
        }
        Command::Check(args) => cli::check::main(&args),
        Command::Ctl(args) => cli::ctl::main(&args),
        Command::Report(args) => cli::report::main(&args),
        Command::Clean(args) => {
            agent::process::init_tracing();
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
