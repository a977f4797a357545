//! A robot hosted as one thread of a single `agent` process (`swarm run
//! --transport memory`). Its peers are the other threads, reached through
//! the in-process [`Hub`]; the orchestrator is reached over iceoryx2 on the
//! same services an agent process of its own uses (its command subscriber
//! and wake listener, its report publisher, the orchestrator's wake), so the
//! orchestrator's side does not change with the transport.

use std::time::Duration;

use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{AgentId, SwarmId};

use super::{Hub, MemoryPorts};
use crate::ports::{OrchestratorSide, Signals};
use crate::termination;
use crate::{Arrival, Transport, TransportError, Wake};

/// A hosted robot's transport: the orchestrator over iceoryx2, the peers
/// over the hub. The hub delivers every broadcast to every other robot, as
/// the iceoryx2 mesh does; the receiving robot's inbox gates the links.
pub struct Hosted {
    up: OrchestratorSide,
    peers: MemoryPorts,
}

impl Hosted {
    /// Opens robot `me`'s orchestrator-facing ports in the calling thread
    /// (iceoryx2 ports are not `Send`, so each robot thread opens its own)
    /// and joins it to the hub. iceoryx2 is kept away from the signals:
    /// [`termination::install_keeping_an_ignored_hangup`] handles them, once for the whole process,
    /// before the first robot starts.
    pub fn open(
        swarm: SwarmId,
        me: AgentId,
        n: usize,
        limits: &TransportLimits,
        hub: &Hub,
    ) -> Result<Self, TransportError> {
        let up = OrchestratorSide::open(swarm, me, n, limits, Signals::Host(termination::requested))?;
        Ok(Self { up, peers: hub.endpoint(me) })
    }
}

impl Transport for Hosted {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        self.up.next_command(timeout)
    }

    fn drain_peers(&mut self) -> Vec<Arrival> {
        self.peers.drain_peers()
    }

    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.peers.broadcast(bytes)
    }

    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.up.send_up(bytes)
    }

    fn wake_peers(&mut self, peers: &[AgentId]) -> Result<(), TransportError> {
        self.peers.wake_peers(peers)
    }

    fn wait_peers(&mut self, timeout: Duration) {
        self.peers.wait_peers(timeout);
    }
}
