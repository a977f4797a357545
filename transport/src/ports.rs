//! The agent's iceoryx2 ports: its own buffer publisher and a subscriber on
//! every other agent's buffer (the peer side), and the orchestrator side -
//! its command subscriber and wake listener, its report publisher with a
//! notifier that wakes the orchestrator. Notifiers on peers' wake services
//! (only consensus rounds wake peers) are opened on first use.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

use iceoryx2::node::NodeWaitFailure;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{service, AgentId, SwarmId};

use super::iox::{self, BytesSubscriber, Outbox, Svc};
use super::{termination, Arrival, Transport, TransportError, Wake};

/// Who handles SIGTERM, SIGINT and SIGHUP in the process that opens an
/// agent's ports.
#[derive(Debug, Clone, Copy)]
pub enum Signals {
    /// An agent process: the ports install the agent's termination flag,
    /// and [`OrchestratorSide::next_command`] reports a request as
    /// [`Wake::Terminate`].
    Agent,
    /// The process's own (a robot as a thread of a host process): nothing
    /// is installed, and the function says when termination was asked.
    Host(fn() -> bool),
}

/// An agent's orchestrator-facing ports, without any peer port: what an
/// agent needs to take commands and send reports. [`IoxPorts`] is this plus
/// the peer side; an agent run as a thread of another process (talking to
/// its peers some other way) can open this alone.
pub struct OrchestratorSide {
    /// The agent's node; every port of the agent is created on it.
    node: Node<Svc>,
    commands: BytesSubscriber,
    wake: Listener<Svc>,
    report: Outbox,
    orchestrator: Notifier<Svc>,
    pending: VecDeque<Vec<u8>>,
    swarm: SwarmId,
    n: usize,
    /// Whether termination was asked: this process's flag, or the host's.
    stop: fn() -> bool,
}

impl OrchestratorSide {
    /// Opens the orchestrator-facing ports of agent `me` in a swarm of `n`
    /// agents, on a node of its own named `agent-<me>`.
    pub fn open(
        swarm: SwarmId,
        me: AgentId,
        n: usize,
        limits: &TransportLimits,
        signals: Signals,
    ) -> Result<Self, TransportError> {
        let name = format!("agent-{me}");
        let (node, stop) = match signals {
            Signals::Agent => (agent_node(swarm, &name)?, termination::requested as fn() -> bool),
            Signals::Host(stop) => (iox::node(swarm, &name, SignalHandlingMode::Disabled)?, stop),
        };
        let commands = iox::subscriber(&node, &service::agent_command(swarm, me), n, 1, limits)?;
        let wake = iox::listener(&node, &service::agent_wake(swarm, me), n, n)?;
        let report = Outbox::open(&node, &service::agent_report(swarm, me), n, 1, limits)?;
        let orchestrator = iox::notifier(&node, &service::orchestrator_wake(swarm), n, n)?;
        Ok(Self { node, commands, wake, report, orchestrator, pending: VecDeque::new(), swarm, n, stop })
    }

    fn take_commands(&mut self) {
        let pending = &mut self.pending;
        iox::drain(&self.commands, |bytes| pending.push_back(bytes));
    }

    /// Blocks until a command arrives, the timeout passes, or termination
    /// is asked (a signal, or the host's flag; a signal interrupts the wait
    /// of one thread only, the others see the flag at their next look).
    pub fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        if (self.stop)() {
            return Ok(Wake::Terminate);
        }
        self.take_commands();
        if let Some(bytes) = self.pending.pop_front() {
            return Ok(Wake::Command(bytes));
        }
        // The wake-up may be lost if it raced our drain; the command is then
        // in the subscriber already, so look again after the wait.
        let deadline = Instant::now() + timeout;
        loop {
            let waited = self.wake.timed_wait(|_| {}, deadline.saturating_duration_since(Instant::now()));
            if (self.stop)() {
                return Ok(Wake::Terminate);
            }
            match waited {
                Ok(_) => break,
                // Any caught signal, and a stop and continue (SIGSTOP or
                // Ctrl-Z, then SIGCONT; a debugger), cut the wait short:
                // only a termination request ends the agent.
                Err(ListenerWaitError::InterruptSignal) => {
                    self.take_commands();
                    if !self.pending.is_empty() || Instant::now() >= deadline {
                        break;
                    }
                }
                Err(e) => return Err(TransportError::Wait(format!("{e:?}"))),
            }
        }
        self.take_commands();
        Ok(self.pending.pop_front().map_or(Wake::Idle, Wake::Command))
    }

    /// Sends a message to the orchestrator and wakes it.
    pub fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.report.send(bytes)?;
        self.orchestrator
            .notify()
            .map_err(|e| TransportError::Wait(format!("cannot wake the orchestrator: {e:?}")))?;
        Ok(())
    }

    /// Waits until the agent is woken (a command, or a peer's wake) or the
    /// timeout passes. Command notifications consumed here are not lost:
    /// commands are read from their subscriber, not from the notifications.
    pub fn wait(&self, timeout: Duration) {
        let _ = self.wake.timed_wait(|_| {}, timeout);
    }
}

/// The agent's node with the agent's signal handling in place.
fn agent_node(swarm: SwarmId, name: &str) -> Result<Node<Svc>, TransportError> {
    // Before iceoryx2 touches the dispositions: a SIGHUP ignored by
    // whoever started us (nohup) stays ignored.
    let hangup_ignored = termination::ignored(libc::SIGHUP);
    let node = iox::node(swarm, name, SignalHandlingMode::HandleTerminationRequests)?;
    // Makes iceoryx2 install its signal handlers now (it would do so
    // lazily, at its first wait or shared-memory segment, over ours),
    // then puts ours over its SIGTERM/SIGINT ones: it keeps only the
    // last signal seen, so a SIGCONT after a SIGTERM (what systemd and
    // `timeout` send) erased the termination request.
    let requested_before = matches!(node.wait(Duration::ZERO), Err(NodeWaitFailure::TerminationRequest));
    termination::install(!hangup_ignored)
        .map_err(|e| iox::SetupError::Node(format!("cannot handle termination signals: {e}")))?;
    if requested_before {
        termination::request();
    }
    Ok(node)
}

pub struct IoxPorts {
    up: OrchestratorSide,
    buffer: Outbox,
    peers: Vec<(AgentId, BytesSubscriber)>,
    /// Notifiers on other agents' wake services, by agent id, opened the
    /// first time that agent is woken.
    peer_wakes: BTreeMap<AgentId, Notifier<Svc>>,
}

impl IoxPorts {
    /// Opens every port of agent `me` in a swarm of `n` agents. When this
    /// returns, messages that any peer publishes reach this agent.
    pub fn open(swarm: SwarmId, me: AgentId, n: usize, limits: &TransportLimits) -> Result<Self, TransportError> {
        let up = OrchestratorSide::open(swarm, me, n, limits, Signals::Agent)?;
        let others = n.saturating_sub(1);
        let buffer = Outbox::open(&up.node, &service::agent_buffer(swarm, me), n, others, limits)?;
        let mut peers = Vec::with_capacity(others);
        for peer in (0..n).filter_map(|p| AgentId::try_from(p).ok()).filter(|&p| p != me) {
            peers.push((peer, iox::subscriber(&up.node, &service::agent_buffer(swarm, peer), n, others, limits)?));
        }
        Ok(Self { up, buffer, peers, peer_wakes: BTreeMap::new() })
    }

    /// The ports that talk to the orchestrator.
    pub fn orchestrator_side(&mut self) -> &mut OrchestratorSide {
        &mut self.up
    }
}

impl Transport for IoxPorts {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        self.up.next_command(timeout)
    }

    fn drain_peers(&mut self) -> Vec<Arrival> {
        self.drain_peers_kept(&mut |_, _| true)
    }

    fn drain_peers_kept(&mut self, keep: &mut dyn FnMut(AgentId, &[u8]) -> bool) -> Vec<Arrival> {
        let mut out = Vec::new();
        for (owner, sub) in &self.peers {
            iox::drain_in_place(sub, |bytes| {
                if keep(*owner, bytes) {
                    out.push(Arrival { owner: *owner, bytes: bytes.to_vec() });
                }
            });
        }
        out
    }

    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        Ok(self.buffer.send(bytes)?)
    }

    fn wake_peers(&mut self, peers: &[AgentId]) -> Result<(), TransportError> {
        let (swarm, n) = (self.up.swarm, self.up.n);
        for &id in peers {
            let notifier = match self.peer_wakes.entry(id) {
                std::collections::btree_map::Entry::Occupied(o) => o.into_mut(),
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(iox::notifier(&self.up.node, &service::agent_wake(swarm, id), n, n)?)
                }
            };
            notifier.notify().map_err(|e| TransportError::Wait(format!("cannot wake agent {id}: {e:?}")))?;
        }
        Ok(())
    }

    fn wait_peers(&mut self, timeout: Duration) {
        self.up.wait(timeout);
    }

    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.up.send_up(bytes)
    }
}

