//! `agent`: one robot of a swarm, as its own process; or, with `--host`,
//! every robot of the swarm as threads of this one. Started by `swarm`,
//! which writes the spec(s) to its stdin; not meant to be run by hand.

use clap::Parser;

/// One robot of a swarm: sensor, filters and transport in one process.
/// Reads its spec (protocol-encoded) from stdin; started by `swarm run`.
#[derive(Parser)]
#[command(version)]
struct Cli {
    /// Run every robot of the swarm as a thread of this process, the peers
    /// talking in memory (`swarm run --transport memory`); stdin holds one
    /// length-prefixed spec per robot.
    #[arg(long = agent::host::HOST_FLAG)]
    host: bool,
}

fn main() -> std::process::ExitCode {
    if Cli::parse().host {
        agent::host::main()
    } else {
        agent::process::main()
    }
}
