//! `agent`: one robot of a swarm, as its own process. Started by `swarm`,
//! which writes the robot's spec to its stdin; not meant to be run by hand.

use clap::Parser;

/// One robot of a swarm: sensor, filters and transport in one process.
/// Reads its spec (protocol-encoded) from stdin; started by `swarm run`.
#[derive(Parser)]
#[command(version)]
struct Cli {}

fn main() -> std::process::ExitCode {
    let _ = Cli::parse();
    agent::process::main()
}
