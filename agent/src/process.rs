//! The agent process: read the spec from stdin, open the shared-memory
//! ports, run the steps. Shared by the `agent` binary and `swarm agent`.

use std::io::Read;
use std::process::ExitCode;

use anyhow::{Context, Result};
use protocol::orchestrator_to_agent::AgentSpec;

use crate::runtime::{self, Exit};
use transport::ports::IoxPorts;
use transport::Transport;

/// Logging to stderr, filtered by `RUST_LOG` (default: warnings).
pub fn init_tracing() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).try_init();
}

/// Exit codes: 0 after a shutdown or a termination signal, 3 when the
/// orchestrator disappeared, 1 on any error (printed to stderr).
pub fn main() -> ExitCode {
    main_with(|_, ports| ports)
}

/// [`main`] with the agent's transport wrapped by `wrap` (given the spec):
/// the hook for test programs that run the normal agent but misbehave on
/// the wire (`swarm-saboteur`). The normal agent passes the ports through.
pub fn main_with<T: Transport>(wrap: impl FnOnce(&AgentSpec, IoxPorts) -> T) -> ExitCode {
    init_tracing();
    match run(wrap) {
        Ok(Exit::Shutdown | Exit::Terminated) => ExitCode::SUCCESS,
        Ok(Exit::Orphaned) => ExitCode::from(3),
        Err(e) => {
            eprintln!("agent: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run<T: Transport>(wrap: impl FnOnce(&AgentSpec, IoxPorts) -> T) -> Result<Exit> {
    let mut bytes = Vec::new();
    std::io::stdin().read_to_end(&mut bytes).context("reading the agent spec from stdin")?;
    let spec: AgentSpec = protocol::decode(&bytes).context("decoding the agent spec")?;
    let ports = IoxPorts::open(spec.swarm, spec.agent, spec.n_agents(), &spec.limits)
        .with_context(|| format!("opening the ports of agent {}", spec.agent))?;
    let mut transport = wrap(&spec, ports);
    Ok(runtime::run(spec, &mut transport)?)
}
