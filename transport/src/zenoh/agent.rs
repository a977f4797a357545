//! An agent process's Zenoh ports: a client session connected to the
//! run's router, a publisher on its own buffer key and on its report key,
//! and a subscriber on its command key and on every other agent's buffer
//! key. The subscribers' callbacks (Zenoh's threads) push into one
//! [`Inbox`]; the agent's thread takes from it. The process declares a
//! liveliness token ([`service::agent_alive`]) that the orchestrator
//! watches, and watches the orchestrator's: when that one goes, waiting
//! for a command fails with [`TransportError::Disconnected`] and the agent
//! exits, wherever it runs.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use ::zenoh::pubsub::Subscriber;
use ::zenoh::Session;
use protocol::{service, AgentId, SwarmId};

use super::{check_endpoint, open, subscribe, token, watch, Outlet, Role};
use crate::{Arrival, Transport, TransportError, Wake, ZENOH_ENDPOINT_VAR};

/// Longest single wait for a command: a termination signal does not wake
/// a condition variable, so the flag is looked at this often.
const SIGNAL_SLICE: Duration = Duration::from_millis(50);

#[derive(Default)]
struct Queues {
    commands: VecDeque<Vec<u8>>,
    arrivals: Vec<Arrival>,
    /// The orchestrator's liveliness token disappeared: its process died,
    /// or this host lost it for a lease.
    orchestrator_gone: bool,
}

/// What the callbacks fill and the agent empties.
#[derive(Default)]
struct Inbox {
    queues: Mutex<Queues>,
    changed: Condvar,
}

impl Inbox {
    fn lock(&self) -> MutexGuard<'_, Queues> {
        // A callback that panicked mid-push leaves whole entries behind.
        self.queues.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn push(&self, f: impl FnOnce(&mut Queues)) {
        f(&mut self.lock());
        self.changed.notify_all();
    }

    /// Waits until `ready` holds or `timeout` passes; returns the guard.
    fn wait_until(
        &self,
        timeout: Duration,
        ready: impl Fn(&Queues) -> bool,
    ) -> MutexGuard<'_, Queues> {
        let guard = self.lock();
        self.changed
            .wait_timeout_while(guard, timeout, |q| !ready(q))
            .map(|(guard, _)| guard)
            .unwrap_or_else(|p| p.into_inner().0)
    }
}

/// Agent `me`'s ports over Zenoh.
pub struct ZenohPorts {
    inbox: Arc<Inbox>,
    buffer: Outlet,
    report: Outlet,
    /// Whether termination was asked.
    stop: fn() -> bool,
    /// Undeclared when dropped, so they live as long as the ports.
    _subscribers: Vec<Subscriber<()>>,
    /// This process's liveliness token, which the orchestrator watches.
    _alive: ::zenoh::liveliness::LivelinessToken,
    /// Declared last, so dropped last (after its ports): the last handle
    /// closes the session, which tells the router at once.
    _session: Session,
}

impl ZenohPorts {
    /// Opens every port of agent `me` in a swarm of `n` agents, connected
    /// to the router at `endpoint` (the value of [`ZENOH_ENDPOINT_VAR`]).
    /// `stop` says whether termination was asked (an agent process:
    /// [`crate::termination::requested`], installed by the caller; Zenoh installs
    /// no signal handler of its own). The subscriptions go
    /// out before any data on the one connection to the router (Zenoh
    /// sends declarations at a higher priority), so once the orchestrator
    /// has this agent's `Ready`, the router routes to them. A peer learns
    /// of them through the router too, later, and drops what it publishes
    /// before that (Zenoh filters writes by the subscriptions it knows):
    /// the swarm's handshake covers it, since the router passes these
    /// declarations on to every peer (ahead of any data, on the same
    /// connection) before it hands this agent's `Ready` to the
    /// orchestrator, which ticks nobody before every `Ready` is in.
    pub fn open(
        swarm: SwarmId,
        me: AgentId,
        n: usize,
        endpoint: &str,
        stop: fn() -> bool,
    ) -> Result<Self, TransportError> {
        check_endpoint(ZENOH_ENDPOINT_VAR, endpoint)?;
        let session = open(Role::Client, endpoint)?;
        let inbox = Arc::new(Inbox::default());
        let mut subscribers = Vec::with_capacity(n);
        let commands = Arc::clone(&inbox);
        subscribers.push(subscribe(
            &session,
            &service::agent_command(swarm, me),
            move |bytes| {
                commands.push(|q| q.commands.push_back(bytes));
            },
        )?);
        for owner in (0..n)
            .filter_map(|p| AgentId::try_from(p).ok())
            .filter(|&p| p != me)
        {
            let peers = Arc::clone(&inbox);
            subscribers.push(subscribe(
                &session,
                &service::agent_buffer(swarm, owner),
                move |bytes| {
                    peers.push(|q| q.arrivals.push(Arrival { owner, bytes }));
                },
            )?);
        }
        let orchestrator = Arc::clone(&inbox);
        subscribers.push(watch(
            &session,
            &service::orchestrator_alive(swarm),
            move |_, alive| {
                if !alive {
                    orchestrator.push(|q| q.orchestrator_gone = true);
                }
            },
        )?);
        let buffer = Outlet::declare(&session, &service::agent_buffer(swarm, me))?;
        let report = Outlet::declare(&session, &service::agent_report(swarm, me))?;
        let alive = token(
            &session,
            &service::agent_alive(swarm, me, std::process::id()),
        )?;
        Ok(Self {
            inbox,
            buffer,
            report,
            stop,
            _subscribers: subscribers,
            _alive: alive,
            _session: session,
        })
    }
}

impl Transport for ZenohPorts {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        let deadline = Instant::now() + timeout;
        loop {
            if (self.stop)() {
                return Ok(Wake::Terminate);
            }
            let left = deadline.saturating_duration_since(Instant::now());
            let mut queues = self
                .inbox
                .wait_until(left.min(SIGNAL_SLICE), |q| !q.commands.is_empty());
            if let Some(bytes) = queues.commands.pop_front() {
                return Ok(Wake::Command(bytes));
            }
            // After every command it sent (a shutdown among them): no
            // parent-death signal reaches an agent on another host.
            if queues.orchestrator_gone {
                return Err(TransportError::Disconnected);
            }
            if left.is_zero() {
                return Ok(Wake::Idle);
            }
        }
    }

    fn drain_peers(&mut self) -> Vec<Arrival> {
        std::mem::take(&mut self.inbox.lock().arrivals)
    }

    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        Ok(self.buffer.send(bytes)?)
    }

    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        Ok(self.report.send(bytes)?)
    }

    fn wake_peers(&mut self, _peers: &[AgentId]) -> Result<(), TransportError> {
        // A subscriber's callback wakes its agent when the bytes arrive.
        Ok(())
    }

    fn wait_peers(&mut self, timeout: Duration) {
        // Only peers' bytes end it: a waiting command would make a caller
        // that loops on this spin.
        drop(self.inbox.wait_until(timeout, |q| !q.arrivals.is_empty()));
    }

    fn ordered(&self) -> bool {
        false
    }
}
