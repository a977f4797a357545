//! The orchestrator's side of the transport: commands to each agent,
//! reports from all of them. iceoryx2 ([`iox`]) for `--transport iox` and
//! `memory` (whose host talks to `swarm` as an agent process does), the
//! run's Zenoh router for `--transport zenoh` (`transport::zenoh::router`).

mod iox;

use std::time::Instant;

use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{AgentId, SwarmId};

use crate::supervise::TransportKind;
use iox::IoxBus;

/// Why the bus could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("cannot set up the shared-memory transport: {0}")]
    Iox(#[from] transport::iox::SetupError),
    #[cfg(feature = "zenoh")]
    #[error("cannot set up the zenoh transport: {0}")]
    Zenoh(#[from] transport::zenoh::OpenError),
    #[cfg(not(feature = "zenoh"))]
    #[error("this swarm was built without zenoh (cargo feature `zenoh`)")]
    NoZenoh,
}

/// Why a command could not be sent.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    #[error(transparent)]
    Iox(#[from] transport::iox::SendError),
    #[cfg(feature = "zenoh")]
    #[error(transparent)]
    Zenoh(#[from] transport::zenoh::PublishError),
}

pub enum Bus {
    Iox(IoxBus),
    #[cfg(feature = "zenoh")]
    Zenoh(transport::zenoh::router::Router),
}

impl Bus {
    /// Opens every port of the run before any agent starts.
    pub fn open(
        kind: TransportKind,
        swarm: SwarmId,
        n: usize,
        limits: &TransportLimits,
        listen: Option<&str>,
    ) -> Result<Self, OpenError> {
        match kind {
            TransportKind::Iox | TransportKind::Memory => {
                Ok(Bus::Iox(IoxBus::open(swarm, n, limits)?))
            }
            #[cfg(feature = "zenoh")]
            TransportKind::Zenoh => Ok(Bus::Zenoh(transport::zenoh::router::Router::open_on(
                swarm, n, listen,
            )?)),
            #[cfg(not(feature = "zenoh"))]
            TransportKind::Zenoh => {
                let _ = listen;
                Err(OpenError::NoZenoh)
            }
        }
    }

    /// The endpoint agents connect to, for a bus that has one (Zenoh's
    /// router); iceoryx2 needs none.
    pub fn endpoint(&self) -> Option<String> {
        match self {
            Bus::Iox(_) => None,
            #[cfg(feature = "zenoh")]
            Bus::Zenoh(router) => Some(router.endpoint().to_owned()),
        }
    }

    /// Sends a command to `agent` and wakes it.
    pub fn command(&self, agent: AgentId, bytes: &[u8]) -> Result<(), CommandError> {
        match self {
            Bus::Iox(bus) => Ok(bus.command(agent, bytes)?),
            #[cfg(feature = "zenoh")]
            Bus::Zenoh(router) => Ok(router.command(agent, bytes)?),
        }
    }

    /// Waits until a report may be waiting or `deadline` passes, then takes
    /// every waiting report with the id of the agent whose service it came
    /// on.
    pub fn reports(&self, deadline: Instant) -> Vec<(AgentId, Vec<u8>)> {
        match self {
            Bus::Iox(bus) => bus.reports(deadline),
            #[cfg(feature = "zenoh")]
            Bus::Zenoh(router) => router.reports(deadline),
        }
    }

    /// The agent processes (robot, own pid) whose Zenoh liveliness went
    /// since the last call: dead, or on a host not heard from for a lease.
    /// iceoryx2 has none: its agents are all children of `swarm`.
    pub fn vanished(&self) -> Vec<(AgentId, u32)> {
        match self {
            Bus::Iox(_) => Vec::new(),
            #[cfg(feature = "zenoh")]
            Bus::Zenoh(router) => router.vanished(),
        }
    }

    /// Removes what dead processes of this run left in shared memory (an
    /// agent killed with SIGKILL cannot clean up its own node); over Zenoh
    /// a dead agent's connection closes, and there is nothing to clean.
    pub fn cleanup_dead(&self) -> usize {
        match self {
            Bus::Iox(bus) => bus.cleanup_dead(),
            #[cfg(feature = "zenoh")]
            Bus::Zenoh(_) => 0,
        }
    }
}
