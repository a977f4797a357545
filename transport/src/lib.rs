//! How the swarm's bytes move. An agent sees only the [`Transport`] trait,
//! so tests can run agents in-process ([`memory`]); the shipped binaries use
//! iceoryx2 shared memory ([`ports::IoxPorts`] for an agent, or
//! [`ports::OrchestratorSide`] alone for one whose peers are reached some
//! other way; [`iox`] for the orchestrator's bus), one process per agent,
//! and [`clean`] removes what dead runs left behind. With the `zenoh`
//! feature (on in the binaries), [`zenoh`] carries the same bytes over TCP
//! (`swarm run --transport zenoh`).
//!
//! The transport moves bytes and says which service they came on; decoding,
//! validation and link gating happen above it, in the agent's inbox.

pub mod clean;
pub mod iox;
pub mod memory;
pub mod ports;
pub mod termination;
#[cfg(feature = "zenoh")]
pub mod zenoh;

use std::time::Duration;

use protocol::AgentId;

/// The environment variable in which `swarm` tells an agent process the
/// Zenoh endpoint of its run's router (`tcp/127.0.0.1:PORT`); without it
/// the agent uses iceoryx2. Defined here, not in [`zenoh`], so that a build
/// without the feature can still say why it cannot run such an agent.
pub const ZENOH_ENDPOINT_VAR: &str = "SWARM_ZENOH_ENDPOINT";

/// What waiting for the orchestrator gave.
#[derive(Debug, PartialEq)]
pub enum Wake {
    /// A command's bytes.
    Command(Vec<u8>),
    /// Nothing within the timeout.
    Idle,
    /// SIGTERM or SIGINT: finish now.
    Terminate,
}

/// Bytes that arrived on the buffer service owned by `owner`.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrival {
    pub owner: AgentId,
    pub bytes: Vec<u8>,
}

/// Why the transport failed. Any of these ends the agent: a robot that
/// cannot talk to the orchestrator has nothing to do.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error(transparent)]
    Setup(#[from] iox::SetupError),
    #[error(transparent)]
    Send(#[from] iox::SendError),
    #[cfg(feature = "zenoh")]
    #[error(transparent)]
    ZenohSetup(#[from] crate::zenoh::OpenError),
    #[cfg(feature = "zenoh")]
    #[error(transparent)]
    ZenohSend(#[from] crate::zenoh::PublishError),
    #[error("waiting for a command failed: {0}")]
    Wait(String),
    #[error("the orchestrator is gone")]
    Disconnected,
}

pub trait Transport {
    /// Blocks until a command arrives, the timeout passes, or a termination
    /// signal is received.
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError>;
    /// Everything that arrived from other agents since the last call.
    fn drain_peers(&mut self) -> Vec<Arrival>;
    /// [`Transport::drain_peers`], keeping only what `keep(owner, bytes)`
    /// keeps. Shared memory lends `keep` the bytes in place, so what it
    /// drops is never copied: in a large swarm most of what a robot hears
    /// came over a link that is down.
    fn drain_peers_kept(&mut self, keep: &mut dyn FnMut(AgentId, &[u8]) -> bool) -> Vec<Arrival> {
        let mut all = self.drain_peers();
        all.retain(|a| keep(a.owner, &a.bytes));
        all
    }
    /// Sends this agent's message of the step on its own buffer service.
    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
    /// Sends a message to the orchestrator and wakes it.
    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
    /// Wakes `peers` (after a broadcast they are waiting for, as in the
    /// rounds of a consensus).
    fn wake_peers(&mut self, peers: &[AgentId]) -> Result<(), TransportError>;
    /// Waits until a peer or the orchestrator may have sent something, or
    /// the timeout passes.
    fn wait_peers(&mut self, timeout: Duration);
    /// Whether whatever a peer sent before the orchestrator's next command
    /// is in [`Transport::drain_peers`] once that command is returned. True
    /// of shared memory and of memory (a peer's bytes are in place when its
    /// send returns, before it reports); not of a network, where the peer's
    /// message and the orchestrator's tick travel different paths: there the
    /// agent waits for its neighbours' messages itself (issue 14).
    fn ordered(&self) -> bool {
        true
    }
}

/// A boxed transport is a transport: the agent process picks its backend
/// at start-up (`agent::process`).
impl<T: Transport + ?Sized> Transport for Box<T> {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        (**self).next_command(timeout)
    }
    fn drain_peers(&mut self) -> Vec<Arrival> {
        (**self).drain_peers()
    }
    fn drain_peers_kept(&mut self, keep: &mut dyn FnMut(AgentId, &[u8]) -> bool) -> Vec<Arrival> {
        (**self).drain_peers_kept(keep)
    }
    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        (**self).broadcast(bytes)
    }
    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        (**self).send_up(bytes)
    }
    fn wake_peers(&mut self, peers: &[AgentId]) -> Result<(), TransportError> {
        (**self).wake_peers(peers)
    }
    fn wait_peers(&mut self, timeout: Duration) {
        (**self).wait_peers(timeout)
    }
    fn ordered(&self) -> bool {
        (**self).ordered()
    }
}
