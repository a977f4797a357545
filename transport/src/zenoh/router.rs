//! The orchestrator's side over Zenoh: the run's router session, listening
//! on `tcp/127.0.0.1:PORT` (or the `[zenoh] listen` endpoint of a swarm
//! across hosts), with a publisher on every agent's command key and a
//! subscriber on every agent's report key. Report callbacks (Zenoh's
//! threads) send into a channel that [`Router::reports`] waits on. The
//! router declares the orchestrator's liveliness token and watches every
//! agent's ([`Router::vanished`]).

use std::collections::BTreeMap;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ::zenoh::pubsub::Subscriber;
use ::zenoh::Session;
use protocol::{service, AgentId, SwarmId};

use super::{
    check_endpoint, free_endpoint, open, subscribe, token, watch, OpenError, Outlet, PublishError,
    Role,
};

/// The agents' liveliness as the router saw it.
#[derive(Default)]
struct Liveness {
    /// Per agent, the pid of its process whose token is there.
    alive: BTreeMap<AgentId, u32>,
    /// Processes whose token went, in the order they went.
    vanished: Vec<(AgentId, u32)>,
}

/// Ports tried before giving up: another program may take a free port
/// between the kernel's pick and the router's listen.
const PORT_ATTEMPTS: usize = 5;

/// Longest single wait for a report, as the iceoryx2 bus's: the clock
/// looks at its other inputs (exits, Ctrl-C, control) at least this often.
const REPORT_SLICE: Duration = Duration::from_millis(200);

pub struct Router {
    endpoint: String,
    commands: Vec<Outlet>,
    reports: Receiver<(AgentId, Vec<u8>)>,
    liveness: Arc<Mutex<Liveness>>,
    _subscribers: Vec<Subscriber<()>>,
    /// The orchestrator's token: its agents exit when it goes.
    _alive: ::zenoh::liveliness::LivelinessToken,
    /// Declared last, so dropped last: closing it disconnects the agents.
    _session: Session,
}

impl Router {
    /// Opens the router of swarm `swarm` of `n` agents on a free port of
    /// 127.0.0.1, and every port the orchestrator uses, before any agent
    /// starts. Agents connect to [`Router::endpoint`].
    pub fn open(swarm: SwarmId, n: usize) -> Result<Self, OpenError> {
        Self::open_on(swarm, n, None)
    }

    /// [`Router::open`], listening on `listen` (`tcp/HOST:PORT`, an address
    /// of this machine that every host of the run can reach: `[zenoh]
    /// listen`) instead of a free port of 127.0.0.1.
    pub fn open_on(swarm: SwarmId, n: usize, listen: Option<&str>) -> Result<Self, OpenError> {
        let (session, endpoint) = match listen {
            Some(endpoint) => {
                check_endpoint("zenoh.listen", endpoint)?;
                (open(Role::Router, endpoint)?, endpoint.to_owned())
            }
            None => Self::free_session()?,
        };
        Self::declare(swarm, n, session, endpoint)
    }

    fn free_session() -> Result<(Session, String), OpenError> {
        let mut attempt = 0;
        Ok(loop {
            let endpoint = free_endpoint()?;
            match open(Role::Router, &endpoint) {
                Ok(session) => break (session, endpoint),
                Err(e) if attempt + 1 < PORT_ATTEMPTS => {
                    tracing::debug!("{e}; trying another port");
                    attempt += 1;
                }
                Err(e) => return Err(e),
            }
        })
    }

    fn declare(
        swarm: SwarmId,
        n: usize,
        session: Session,
        endpoint: String,
    ) -> Result<Self, OpenError> {
        let (tx, reports) = mpsc::channel();
        let mut commands = Vec::with_capacity(n);
        let mut subscribers = Vec::with_capacity(n);
        for id in (0..n).filter_map(|i| AgentId::try_from(i).ok()) {
            commands.push(Outlet::declare(
                &session,
                &service::agent_command(swarm, id),
            )?);
            let tx = tx.clone();
            subscribers.push(subscribe(
                &session,
                &service::agent_report(swarm, id),
                move |bytes| {
                    // The receiver goes only with the router, after its
                    // subscribers: nobody is left to tell.
                    let _ = tx.send((id, bytes));
                },
            )?);
        }
        let liveness = Arc::new(Mutex::new(Liveness::default()));
        let seen = Arc::clone(&liveness);
        subscribers.push(watch(
            &session,
            &service::agents_alive(swarm),
            move |key, alive| {
                let Some((agent, pid)) = service::parse_agent_alive(swarm, key) else {
                    return;
                };
                let mut l = seen.lock().unwrap_or_else(|p| p.into_inner());
                if alive {
                    l.alive.insert(agent, pid);
                } else if l.alive.get(&agent) == Some(&pid) {
                    // Only the robot's current process: a predecessor's late
                    // goodbye says nothing of its successor.
                    l.alive.remove(&agent);
                    l.vanished.push((agent, pid));
                }
            },
        )?);
        let alive = token(&session, &service::orchestrator_alive(swarm))?;
        tracing::info!(%endpoint, "zenoh router listening");
        Ok(Self {
            endpoint,
            commands,
            reports,
            liveness,
            _subscribers: subscribers,
            _alive: alive,
            _session: session,
        })
    }

    /// Where agents connect: `tcp/127.0.0.1:PORT`.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// Sends a command to `agent` (its subscriber's callback wakes it).
    pub fn command(&self, agent: AgentId, bytes: &[u8]) -> Result<(), PublishError> {
        match self.commands.get(usize::from(agent)) {
            Some(outlet) => outlet.send(bytes),
            None => Err(PublishError {
                key: format!("agent {agent}"),
                len: bytes.len(),
                reason: "no such agent".into(),
            }),
        }
    }

    /// The agent processes whose liveliness token disappeared since the
    /// last call, with the pid each declared: each died, or its host has
    /// not been heard from for a lease.
    pub fn vanished(&self) -> Vec<(AgentId, u32)> {
        std::mem::take(
            &mut self
                .liveness
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .vanished,
        )
    }

    /// Waits until a report is in or `deadline` passes (at most
    /// [`REPORT_SLICE`]), then takes every waiting report with the id of
    /// the key it came on.
    pub fn reports(&self, deadline: Instant) -> Vec<(AgentId, Vec<u8>)> {
        let mut out: Vec<(AgentId, Vec<u8>)> = self.reports.try_iter().collect();
        if out.is_empty() {
            let timeout = deadline
                .saturating_duration_since(Instant::now())
                .min(REPORT_SLICE);
            match self.reports.recv_timeout(timeout) {
                Ok(first) => out.push(first),
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => return out,
            }
            out.extend(self.reports.try_iter());
        }
        out
    }
}
