//! The agent process: read the spec from stdin, open the shared-memory
//! ports, run the steps. Shared by the `agent` binary and `swarm agent`.

use std::io::Read;
use std::process::ExitCode;

use anyhow::{Context, Result};
use protocol::orchestrator_to_agent::AgentSpec;

use crate::runtime::{self, Exit};
use crate::transport::ports::IoxPorts;

/// Logging to stderr, filtered by `RUST_LOG` (default: warnings).
pub fn init_tracing() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).try_init();
}

/// Exit codes: 0 after a shutdown or a termination signal, 3 when the
/// orchestrator disappeared, 1 on any error (printed to stderr).
pub fn main() -> ExitCode {
    init_tracing();
    match run() {
        Ok(Exit::Shutdown | Exit::Terminated) => ExitCode::SUCCESS,
        Ok(Exit::Orphaned) => ExitCode::from(3),
        Err(e) => {
            eprintln!("agent: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<Exit> {
    let mut bytes = Vec::new();
    std::io::stdin().read_to_end(&mut bytes).context("reading the agent spec from stdin")?;
    let spec: AgentSpec = protocol::decode(&bytes).context("decoding the agent spec")?;
    let mut ports = IoxPorts::open(spec.swarm, spec.agent, spec.n_agents(), &spec.limits)
        .with_context(|| format!("opening the ports of agent {}", spec.agent))?;
    Ok(runtime::run(spec, &mut ports)?)
}
