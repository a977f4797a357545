//! The agent's iceoryx2 ports: its own buffer publisher, a subscriber on
//! every other agent's buffer, its command subscriber and wake listener, and
//! its report publisher with a notifier that wakes the orchestrator.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use iceoryx2::node::NodeWaitFailure;
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{service, AgentId, SwarmId};

use super::iox::{self, BytesPublisher, BytesSubscriber, Svc};
use super::{Arrival, Transport, TransportError, Wake};

pub struct IoxPorts {
    /// Held, not used: the ports live only as long as their node.
    _node: Node<Svc>,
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
        // Before iceoryx2 touches the dispositions: a SIGHUP ignored by
        // whoever started us (nohup) stays ignored.
        let hangup_ignored = termination::ignored(libc::SIGHUP);
        let node = iox::node(swarm, &format!("agent-{me}"), SignalHandlingMode::HandleTerminationRequests)?;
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
        Ok(Self { _node: node, buffer, peers, commands, wake, report, orchestrator, peer_wakes, pending: VecDeque::new() })
    }

    fn take_commands(&mut self) {
        let pending = &mut self.pending;
        iox::drain(&self.commands, |bytes| pending.push_back(bytes));
    }

    fn termination_requested(&self) -> bool {
        termination::requested()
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
        let deadline = Instant::now() + timeout;
        loop {
            let waited = self.wake.timed_wait(|_| {}, deadline.saturating_duration_since(Instant::now()));
            if self.termination_requested() {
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

/// The agent's own termination flag, set by SIGTERM, SIGINT and SIGHUP.
/// iceoryx2's handler keeps one "last signal" that any later signal
/// overwrites (and reading it clears it), so a termination request could
/// be lost; this flag, once set, stays set.
mod termination {
    use std::sync::atomic::{AtomicBool, Ordering};

    static REQUESTED: AtomicBool = AtomicBool::new(false);

    extern "C" fn on_signal(_: libc::c_int) {
        // Only an atomic store: async-signal-safe.
        REQUESTED.store(true, Ordering::SeqCst);
    }

    pub fn requested() -> bool {
        REQUESTED.load(Ordering::SeqCst)
    }

    pub fn request() {
        REQUESTED.store(true, Ordering::SeqCst);
    }

    /// Whether `signal` is ignored in this process now.
    pub fn ignored(signal: libc::c_int) -> bool {
        // SAFETY: a null new action only reads the current one into `old`,
        // which is plain old data and valid when zeroed.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
        }
    }

    /// Handles SIGTERM and SIGINT (and SIGHUP if `hangup`) with the flag.
    /// No `SA_RESTART`: a blocking wait returns at once, and the flag is
    /// looked at right after it.
    pub fn install(hangup: bool) -> std::io::Result<()> {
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
