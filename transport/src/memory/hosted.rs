//! A robot hosted as one thread of a single `agent` process (`swarm run
//! --transport memory`). Its peers are the other threads, reached through
//! the in-process [`Hub`]; the orchestrator is reached over iceoryx2 on the
//! same services an agent process of its own uses (its command subscriber
//! and wake listener, its report publisher, the orchestrator's wake), so the
//! orchestrator's side does not change with the transport.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{service, AgentId, SwarmId};

use super::{Hub, MemoryPorts};
use crate::iox::{self, BytesPublisher, BytesSubscriber, Svc};
use crate::{Arrival, Transport, TransportError, Wake};

/// Agent `me`'s orchestrator-facing iceoryx2 ports, without the peer
/// services a hosted robot does not use.
pub struct UpPorts {
    /// Held, not used: the ports live only as long as their node.
    _node: Node<Svc>,
    commands: BytesSubscriber,
    wake: Listener<Svc>,
    report: BytesPublisher,
    orchestrator: Notifier<Svc>,
    pending: VecDeque<Vec<u8>>,
}

impl UpPorts {
    /// Opens the ports in the calling thread (iceoryx2 ports are not
    /// `Send`, so each robot thread opens its own). iceoryx2 is kept away
    /// from the signals: [`termination::install`] handles them, once for
    /// the whole process, before the first robot starts.
    pub fn open(swarm: SwarmId, me: AgentId, n: usize, limits: &TransportLimits) -> Result<Self, TransportError> {
        let node = iox::node(swarm, &format!("agent-{me}"), SignalHandlingMode::Disabled)?;
        let commands = iox::subscriber(&node, &service::agent_command(swarm, me), n, 1, limits)?;
        let wake = iox::listener(&node, &service::agent_wake(swarm, me), n, n)?;
        let report = iox::publisher(&node, &service::agent_report(swarm, me), n, 1, limits)?;
        let orchestrator = iox::notifier(&node, &service::orchestrator_wake(swarm), n, n)?;
        Ok(Self { _node: node, commands, wake, report, orchestrator, pending: VecDeque::new() })
    }

    fn take_commands(&mut self) {
        let pending = &mut self.pending;
        iox::drain(&self.commands, |bytes| pending.push_back(bytes));
    }

    /// As an agent process waits for its orchestrator (`ports::IoxPorts`).
    /// A signal interrupts the wait of one thread only; the others see the
    /// termination flag at their next look, at most `timeout` later.
    pub fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        if termination::requested() {
            return Ok(Wake::Terminate);
        }
        self.take_commands();
        if let Some(bytes) = self.pending.pop_front() {
            return Ok(Wake::Command(bytes));
        }
        // A wake-up that raced the drain leaves the command in the
        // subscriber: look again after the wait.
        let deadline = Instant::now() + timeout;
        loop {
            let waited = self.wake.timed_wait(|_| {}, deadline.saturating_duration_since(Instant::now()));
            if termination::requested() {
                return Ok(Wake::Terminate);
            }
            match waited {
                Ok(_) => break,
                // A caught signal or a stop and continue: only a
                // termination request ends the robot.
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

    pub fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        iox::send_bytes(&self.report, bytes)?;
        self.orchestrator
            .notify()
            .map_err(|e| TransportError::Wait(format!("cannot wake the orchestrator: {e:?}")))?;
        Ok(())
    }
}

/// A hosted robot's transport: the orchestrator over iceoryx2, the peers
/// over the hub. The hub delivers every broadcast to every other robot, as
/// the iceoryx2 mesh does; the receiving robot's inbox gates the links.
pub struct Hosted {
    up: UpPorts,
    peers: MemoryPorts,
}

impl Hosted {
    pub fn new(up: UpPorts, hub: &Hub, me: AgentId) -> Self {
        Self { up, peers: hub.endpoint(me) }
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

/// The host process's termination flag, set by SIGTERM, SIGINT and
/// SIGHUP; once set it stays set (a later SIGCONT does not erase it), and
/// every robot thread reads it.
pub mod termination {
    use std::sync::atomic::{AtomicBool, Ordering};

    static REQUESTED: AtomicBool = AtomicBool::new(false);

    extern "C" fn on_signal(_: libc::c_int) {
        // Only an atomic store: async-signal-safe.
        REQUESTED.store(true, Ordering::SeqCst);
    }

    pub fn requested() -> bool {
        REQUESTED.load(Ordering::SeqCst)
    }

    /// Whether `signal` is ignored in this process now.
    fn ignored(signal: libc::c_int) -> bool {
        // SAFETY: a null new action only reads the current one into `old`,
        // which is plain old data and valid when zeroed.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
        }
    }

    /// Handles SIGTERM and SIGINT, and SIGHUP unless whoever started us
    /// ignored it (nohup). No `SA_RESTART`: a blocking wait returns at once
    /// in the thread the signal lands on.
    pub fn install() -> std::io::Result<()> {
        let hangup = !ignored(libc::SIGHUP);
        let all = [libc::SIGTERM, libc::SIGINT, libc::SIGHUP];
        for &signal in if hangup { &all[..] } else { &all[..2] } {
            // SAFETY: `on_signal` is async-signal-safe and lives for the
            // whole process; the action is fully initialised below.
            let rc = unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
                libc::sigemptyset(&mut action.sa_mask);
                action.sa_flags = 0;
                libc::sigaction(signal, &action, std::ptr::null_mut())
            };
            if rc != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
        Ok(())
    }
}
