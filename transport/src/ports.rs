//! The agent's iceoryx2 ports: its own buffer publisher, a subscriber on
//! every other agent's buffer, its command subscriber and wake listener, and
//! its report publisher with a notifier that wakes the orchestrator.

use std::collections::VecDeque;
use std::time::Duration;

use iceoryx2::prelude::*;
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{service, AgentId, SwarmId};

use super::iox::{self, BytesPublisher, BytesSubscriber, Svc};
use super::{Arrival, Transport, TransportError, Wake};

pub struct IoxPorts {
    node: Node<Svc>,
    buffer: BytesPublisher,
    peers: Vec<(AgentId, BytesSubscriber)>,
    commands: BytesSubscriber,
    wake: iceoryx2::port::listener::Listener<Svc>,
    report: BytesPublisher,
    orchestrator: iceoryx2::port::notifier::Notifier<Svc>,
    /// Notifiers on every other agent's wake service, by agent id.
    peer_wakes: Vec<(AgentId, iceoryx2::port::notifier::Notifier<Svc>)>,
    pending: VecDeque<Vec<u8>>,
}

impl IoxPorts {
    /// Opens every port of agent `me` in a swarm of `n` agents. When this
    /// returns, messages that any peer publishes reach this agent.
    pub fn open(swarm: SwarmId, me: AgentId, n: usize, limits: &TransportLimits) -> Result<Self, TransportError> {
        let node = iox::node(swarm, &format!("agent-{me}"), SignalHandlingMode::HandleTerminationRequests)?;
        // Installs iceoryx2's termination handler now, before the first step.
        let _ = node.wait(Duration::ZERO);
        let others = n.saturating_sub(1);
        let buffer = iox::publisher(&node, &service::agent_buffer(swarm, me), n, others, limits)?;
        let mut peers = Vec::with_capacity(others);
        let mut peer_wakes = Vec::with_capacity(others);
        for peer in (0..n).filter_map(|p| AgentId::try_from(p).ok()).filter(|&p| p != me) {
            let sub = iox::subscriber(&node, &service::agent_buffer(swarm, peer), n, others, limits)?;
            peers.push((peer, sub));
            peer_wakes.push((peer, iox::notifier(&node, &service::agent_wake(swarm, peer), n, n)?));
        }
        let commands = iox::subscriber(&node, &service::agent_command(swarm, me), n, 1, limits)?;
        let wake = iox::listener(&node, &service::agent_wake(swarm, me), n, n)?;
        let report = iox::publisher(&node, &service::agent_report(swarm, me), n, 1, limits)?;
        let orchestrator = iox::notifier(&node, &service::orchestrator_wake(swarm), n, n)?;
        Ok(Self { node, buffer, peers, commands, wake, report, orchestrator, peer_wakes, pending: VecDeque::new() })
    }

    fn take_commands(&mut self) {
        let pending = &mut self.pending;
        iox::drain(&self.commands, |bytes| pending.push_back(bytes));
    }

    fn termination_requested(&self) -> bool {
        self.node.wait(Duration::ZERO).is_err()
    }
}

impl Transport for IoxPorts {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        self.take_commands();
        if let Some(bytes) = self.pending.pop_front() {
            return Ok(Wake::Command(bytes));
        }
        // The wake-up may be lost if it raced our drain; the command is then
        // in the subscriber already, so look again after the wait.
        let waited = self.wake.timed_wait(|_| {}, timeout);
        if self.termination_requested() {
            return Ok(Wake::Terminate);
        }
        if let Err(e) = waited {
            return Err(TransportError::Wait(format!("{e:?}")));
        }
        self.take_commands();
        Ok(self.pending.pop_front().map_or(Wake::Idle, Wake::Command))
    }

    fn drain_peers(&mut self) -> Vec<Arrival> {
        let mut out = Vec::new();
        for (owner, sub) in &self.peers {
            iox::drain(sub, |bytes| out.push(Arrival { owner: *owner, bytes }));
        }
        out
    }

    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        Ok(iox::send_bytes(&self.buffer, bytes)?)
    }

    fn wake_peers(&mut self, peers: &[AgentId]) -> Result<(), TransportError> {
        for (id, notifier) in &self.peer_wakes {
            if peers.contains(id) {
                notifier.notify().map_err(|e| TransportError::Wait(format!("cannot wake agent {id}: {e:?}")))?;
            }
        }
        Ok(())
    }

    fn wait_peers(&mut self, timeout: Duration) {
        // Command notifications consumed here are not lost: commands are
        // read from their subscriber, not from the notifications.
        let _ = self.wake.timed_wait(|_| {}, timeout);
    }

    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        iox::send_bytes(&self.report, bytes)?;
        self.orchestrator
            .notify()
            .map_err(|e| TransportError::Wait(format!("cannot wake the orchestrator: {e:?}")))?;
        Ok(())
    }
}
