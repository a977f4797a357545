//! `agent --host`: every robot of a swarm as a thread of this one process
//! (`swarm run --transport memory`). The robots run the same step loop as
//! agent processes ([`runtime::run`]); they exchange their buffers and
//! consensus rounds through an in-process hub, and each talks to the
//! orchestrator over iceoryx2 exactly as an agent process does, so the
//! orchestrator's clock, record and supervision are those of a normal run.
//!
//! The specs arrive on stdin as frames: a little-endian `u32` length, then
//! that many bytes of one encoded `AgentSpec`, robot 0 first
//! ([`split_specs`]; `swarm` writes them, see its `supervise::host_specs`).
//!
//! A robot that fails (an error or a panic) ends the whole host: the
//! orchestrator supervises processes, and a process that lost a robot is
//! not the swarm it was started as. It then sees every robot lost at once.

use std::io::Read;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use protocol::orchestrator_to_agent::AgentSpec;
use transport::memory::hosted::Hosted;
use transport::termination;
use transport::memory::Hub;

use crate::process;
use crate::runtime::{self, Exit};

/// The flag that makes the `agent` program a host.
pub const HOST_FLAG: &str = "host";

/// Exit codes as an agent process's: 0 after a shutdown or a termination
/// signal, 3 when the orchestrator disappeared, 1 when a robot failed
/// (printed to stderr), 101 when one panicked.
pub fn main() -> ExitCode {
    if let Err(gone) = process::tie_to_parent() {
        eprintln!("agent host: {gone}; exiting");
        return ExitCode::from(3);
    }
    process::init_tracing();
    // A panicking robot thread would otherwise leave the others running
    // in a process that can no longer be the swarm it was started as.
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        report(info);
        std::process::exit(101);
    }));
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("agent host: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Why the frames on stdin are not a swarm's specs.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FrameError {
    #[error("a spec frame is cut short at byte {at}")]
    Truncated { at: usize },
    #[error("spec {index}: {source}")]
    Decode { index: usize, source: protocol::DecodeError },
    #[error("no spec at all")]
    Empty,
    #[error("spec {index} is agent {agent} of swarm {swarm} with {n} agents; expected agent {index} of the first spec's swarm, {expected} specs")]
    Roster { index: usize, agent: u16, swarm: String, n: usize, expected: usize },
}

/// The specs in `bytes` (frames as the module says), checked to be robots
/// 0..n of one swarm of n.
pub fn split_specs(bytes: &[u8]) -> Result<Vec<AgentSpec>, FrameError> {
    let mut specs = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let len = bytes
            .get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_le_bytes)
            .ok_or(FrameError::Truncated { at })?;
        let start = at + 4;
        let end = start.checked_add(len as usize).filter(|&e| e <= bytes.len()).ok_or(FrameError::Truncated { at })?;
        let index = specs.len();
        let spec: AgentSpec =
            protocol::decode(&bytes[start..end]).map_err(|source| FrameError::Decode { index, source })?;
        specs.push(spec);
        at = end;
    }
    let first = specs.first().ok_or(FrameError::Empty)?;
    let (swarm, expected) = (first.swarm, specs.len());
    for (index, s) in specs.iter().enumerate() {
        if s.swarm != swarm || usize::from(s.agent) != index || s.n_agents() != expected {
            return Err(FrameError::Roster { index, agent: s.agent, swarm: s.swarm.to_string(), n: s.n_agents(), expected });
        }
    }
    Ok(specs)
}

fn run() -> Result<ExitCode> {
    let mut bytes = Vec::new();
    std::io::stdin().read_to_end(&mut bytes).context("reading the robots' specs from stdin")?;
    let specs = split_specs(&bytes).context("reading the robots' specs")?;
    termination::install_keeping_an_ignored_hangup().context("cannot handle termination signals")?;
    let hub = Hub::new(specs.len());
    let mut threads = Vec::with_capacity(specs.len());
    for spec in specs {
        let hub = hub.clone();
        let name = format!("robot-{}", spec.agent);
        threads.push(std::thread::Builder::new().name(name).spawn(move || robot(spec, &hub)).context("starting a robot thread")?);
    }
    let mut orphaned = false;
    for thread in threads {
        match thread.join() {
            Ok(exit) => orphaned |= exit == Exit::Orphaned,
            // The panic hook has ended the process already.
            Err(_) => bail!("a robot thread panicked"),
        }
    }
    Ok(if orphaned { ExitCode::from(3) } else { ExitCode::SUCCESS })
}

/// One robot, to the end of the run. A failure ends the host (module doc).
fn robot(spec: AgentSpec, hub: &Hub) -> Exit {
    let me = spec.agent;
    let ran = Hosted::open(spec.swarm, me, spec.n_agents(), &spec.limits, hub)
        .with_context(|| format!("opening the ports of agent {me}"))
        .and_then(|mut transport| runtime::run(spec, &mut transport).map_err(anyhow::Error::from));
    match ran {
        Ok(exit) => exit,
        Err(e) => {
            eprintln!("agent {me}: {e:#}; the host ends with it");
            std::process::exit(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garbage_and_cut_frames_are_refused() {
        assert_eq!(split_specs(&[]), Err(FrameError::Empty));
        assert_eq!(split_specs(&[5, 0]), Err(FrameError::Truncated { at: 0 }));
        assert_eq!(split_specs(&[9, 0, 0, 0, 1, 2]), Err(FrameError::Truncated { at: 0 }));
        assert!(matches!(split_specs(&[2, 0, 0, 0, 1, 2]), Err(FrameError::Decode { index: 0, .. })));
    }
}
