//! How the swarm's bytes move. An agent sees only the [`Transport`] trait,
//! so tests can run agents in-process ([`memory`]); the shipped binaries use
//! iceoryx2 shared memory ([`ports::IoxPorts`] for an agent, or
//! [`ports::OrchestratorSide`] alone for one whose peers are reached some
//! other way; [`iox`] for the orchestrator's bus), one process per agent,
//! and [`clean`] removes what dead runs left behind.
//!
//! The transport moves bytes and says which service they came on; decoding,
//! validation and link gating happen above it, in the agent's inbox.

pub mod clean;
pub mod iox;
pub mod memory;
pub mod ports;
pub mod termination;

use std::time::Duration;

use protocol::AgentId;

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
}
