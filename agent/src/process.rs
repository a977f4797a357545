//! The agent process: read the spec from stdin, open the ports (iceoryx2
//! shared memory, or Zenoh when `swarm` names a router in
//! [`ZENOH_ENDPOINT_VAR`]), run the steps. Shared by the `agent` binary and
//! `swarm agent`.

use std::io::Read;
use std::process::ExitCode;

use anyhow::{Context, Result};
use protocol::orchestrator_to_agent::AgentSpec;

use crate::runtime::{self, Exit};
use transport::ports::IoxPorts;
use transport::{Transport, ZENOH_ENDPOINT_VAR};

/// Logging to stderr, filtered by `RUST_LOG` (default: this program's
/// info lines, the libraries' warnings). `swarm` points stderr at
/// `logs/agent-<i>.log`: colour codes only on a terminal, never in a file.
pub fn init_tracing() {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(DEFAULT_LOG));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}

/// The log filter without `RUST_LOG`.
pub const DEFAULT_LOG: &str = "info,iceoryx2=warn,zenoh=warn,zenoh_transport=warn";

/// The environment variable in which `swarm` passes its own pid.
pub const ORCHESTRATOR_PID_VAR: &str = "SWARM_ORCHESTRATOR_PID";

/// Exit codes: 0 after a shutdown or a termination signal, 3 when the
/// orchestrator disappeared, 1 on any error (printed to stderr).
pub fn main() -> ExitCode {
    main_with(|_, ports| ports)
}

/// The ports of an agent process, whichever backend `swarm` chose.
pub type Ports = Box<dyn Transport>;

/// [`main`] with the agent's transport wrapped by `wrap` (given the spec):
/// the hook for test programs that run the normal agent but misbehave on
/// the wire (`swarm-saboteur`). The normal agent passes the ports through.
pub fn main_with<T: Transport>(wrap: impl FnOnce(&AgentSpec, Ports) -> T) -> ExitCode {
    // Before anything else: an agent whose orchestrator died while it was
    // being started would otherwise open its ports and wait for ever.
    if let Err(gone) = tie_to_parent() {
        eprintln!("agent: {gone}; exiting");
        return ExitCode::from(3);
    }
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

/// The orchestrator died before this agent got going.
#[derive(Debug, thiserror::Error)]
#[error("orchestrator {orchestrator} is gone (the parent is now {parent})")]
pub(crate) struct OrchestratorGone {
    orchestrator: u32,
    parent: u32,
}

/// Asks for SIGKILL when the parent dies (`swarm` asks for it as well,
/// between fork and exec, but the child of a wrapper program does not
/// inherit it),
/// then checks that the orchestrator named in [`ORCHESTRATOR_PID_VAR`]
/// still lives: had it died before the request, the signal never comes.
/// Without the variable (started by hand or a test) nothing is checked.
pub(crate) fn tie_to_parent() -> Result<(), OrchestratorGone> {
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and
    // touches no memory of ours. A failure leaves the check below.
    let _ = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) };
    let parent = std::os::unix::process::parent_id();
    let Some(orchestrator) = std::env::var(ORCHESTRATOR_PID_VAR).ok().and_then(|v| v.parse::<u32>().ok()) else {
        return Ok(());
    };
    // A different parent is a wrapper program (fine while the orchestrator
    // lives) or, once the orchestrator died, whoever adopted us.
    if parent == orchestrator || alive(orchestrator) {
        return Ok(());
    }
    Err(OrchestratorGone { orchestrator, parent })
}

/// Whether process `pid` runs (a zombie does not: it has died and only
/// waits for its parent to read its status).
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat.rsplit_once(") ").is_some_and(|(_, rest)| !rest.starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

fn run<T: Transport>(wrap: impl FnOnce(&AgentSpec, Ports) -> T) -> Result<Exit> {
    let mut bytes = Vec::new();
    std::io::stdin().read_to_end(&mut bytes).context("reading the agent spec from stdin")?;
    let spec: AgentSpec = protocol::decode(&bytes).context("decoding the agent spec")?;
    let ports = open_ports(&spec).with_context(|| format!("opening the ports of agent {}", spec.agent))?;
    let mut transport = wrap(&spec, ports);
    Ok(runtime::run(spec, &mut transport)?)
}

/// Zenoh if `swarm` named a router, else iceoryx2.
fn open_ports(spec: &AgentSpec) -> Result<Ports> {
    match std::env::var(ZENOH_ENDPOINT_VAR) {
        Ok(endpoint) => open_zenoh(spec, &endpoint),
        Err(_) => Ok(Box::new(IoxPorts::open(spec.swarm, spec.agent, spec.n_agents(), &spec.limits)?)),
    }
}

#[cfg(feature = "zenoh")]
fn open_zenoh(spec: &AgentSpec, endpoint: &str) -> Result<Ports> {
    use transport::termination;
    // Zenoh handles no signal: the agent's flag does, as over iceoryx2.
    termination::install_keeping_an_ignored_hangup().context("cannot handle termination signals")?;
    let ports = transport::zenoh::agent::ZenohPorts::open(
        spec.swarm,
        spec.agent,
        spec.n_agents(),
        endpoint,
        termination::requested,
    )?;
    Ok(Box::new(ports))
}

#[cfg(not(feature = "zenoh"))]
fn open_zenoh(_: &AgentSpec, endpoint: &str) -> Result<Ports> {
    anyhow::bail!("swarm asks for Zenoh ({ZENOH_ENDPOINT_VAR}={endpoint}), and this agent was built without it (cargo feature `zenoh`)")
}
