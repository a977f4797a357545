//! The lockstep clock over a transport whose ticks overtake the peers'
//! messages (as a network may): three agents as threads on the in-memory
//! hub, behind a transport that hides every peer message at the first look
//! after a tick and hands it over only once the agent waits. With the
//! peer wait the reports are those of the ordered hub, step for step; a
//! transport that claimed to be ordered would lose those messages.

use std::time::Duration;

use agent::runtime;
use protocol::agent_to_orchestrator::{Report, Upward};
use protocol::model::{EstimatorKind, FifoOptions, TargetModel};
use protocol::orchestrator_to_agent::{AgentSpec, ClockMode, Command, Tick, TransportLimits};
use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
use protocol::{decode, encode, AgentId, GridSpec, Header, Pose, SwarmId, Vec2};
use transport::memory::{Hub, MemoryPorts};
use transport::{Arrival, Transport, TransportError, Wake};

const SWARM: SwarmId = SwarmId(43);
const N: usize = 3;
const STEPS: u32 = 6;

fn spec(agent: u16) -> AgentSpec {
    AgentSpec {
        swarm: SWARM,
        agent,
        seed: 5,
        steps: STEPS,
        grid: GridSpec {
            x_min: 0.0,
            x_max: 20.0,
            y_min: 0.0,
            y_max: 20.0,
            nx: 20,
            ny: 20,
        },
        sensors: vec![
            SensorSpec {
                model: SensorModel::Range { sigma: 2.0 },
                domain: SensorDomain::default()
            };
            N
        ],
        targets: vec![TargetModel::STATIC],
        estimators: vec![EstimatorKind::Lifo, EstimatorKind::Fifo],
        fifo: FifoOptions::default(),
        clock: ClockMode::Lockstep,
        first_step: 1,
        previous_last_step: 0,
        cbdf_rounds: 0,
        limits: TransportLimits {
            max_message_bytes: 1 << 20,
            subscriber_buffer: 4,
        },
        prior: protocol::planning::Prior::Uniform,
        mission: None,
        teamwork: None,
    }
}

/// Every robot hears the other two.
fn tick(i: u16, k: u32) -> Vec<u8> {
    let others: Vec<AgentId> = (0..N as u16).filter(|&j| j != i).collect();
    encode(&Command::Tick(Tick {
        header: Header {
            swarm: SWARM,
            sender: Header::ORCHESTRATOR,
            step: k,
        },
        pose: Pose {
            x: 2.0 + 8.0 * f64::from(i),
            y: 3.0,
            theta: 0.0,
        },
        truth: vec![Vec2::new(11.0, 12.0)],
        links_in: if k == 1 { vec![] } else { others.clone() },
        links_out: others.clone(),
        links_in_now: others,
        want_pdf: false,
        obstacles: vec![],
        gone: vec![],
        people: vec![],
        teamwork: None,
    }))
}

/// The hub, with the tick overtaking: what peers sent is hidden from the
/// first drain after each command and shown once the agent waits.
struct Overtaken {
    inner: MemoryPorts,
    hidden: Vec<Arrival>,
    just_ticked: bool,
    /// What it says of itself: `false` is the truth.
    claims_ordered: bool,
}

impl Transport for Overtaken {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        let wake = self.inner.next_command(timeout)?;
        self.just_ticked = matches!(wake, Wake::Command(_));
        Ok(wake)
    }
    fn drain_peers(&mut self) -> Vec<Arrival> {
        if std::mem::take(&mut self.just_ticked) {
            self.hidden.extend(self.inner.drain_peers());
            return Vec::new();
        }
        let mut out = std::mem::take(&mut self.hidden);
        out.extend(self.inner.drain_peers());
        out
    }
    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.inner.broadcast(bytes)
    }
    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.inner.send_up(bytes)
    }
    fn wake_peers(&mut self, peers: &[AgentId]) -> Result<(), TransportError> {
        self.inner.wake_peers(peers)
    }
    fn wait_peers(&mut self, timeout: Duration) {
        if self.hidden.is_empty() {
            self.inner.wait_peers(timeout);
        }
    }
    fn ordered(&self) -> bool {
        self.claims_ordered
    }
}

/// Runs the swarm to the end; `wrap` makes each agent's transport.
fn run_swarm<T: Transport + Send + 'static>(wrap: fn(MemoryPorts) -> T) -> Vec<Vec<Report>> {
    let hub = Hub::new(N);
    let threads: Vec<_> = (0..N as u16)
        .map(|i| {
            let mut ports = wrap(hub.endpoint(i));
            std::thread::spawn(move || runtime::run(spec(i), &mut ports))
        })
        .collect();
    assert_eq!(hub.take_reports(N, Duration::from_secs(10)).len(), N);
    let mut reports: Vec<Vec<Report>> = vec![Vec::new(); N];
    for k in 1..=STEPS {
        for i in 0..N as u16 {
            hub.send_command(i, tick(i, k));
        }
        for (from, bytes) in hub.take_reports(N, Duration::from_secs(10)) {
            match decode::<Upward>(&bytes) {
                Ok(Upward::Report(r)) => reports[usize::from(from)].push(r),
                other => panic!("unexpected upward message {other:?}"),
            }
        }
    }
    for i in 0..N as u16 {
        hub.send_command(
            i,
            encode(&Command::Shutdown(Header {
                swarm: SWARM,
                sender: Header::ORCHESTRATOR,
                step: STEPS,
            })),
        );
    }
    for t in threads {
        assert_eq!(
            t.join().expect("agent thread").expect("clean exit"),
            runtime::Exit::Shutdown
        );
    }
    reports
}

fn overtaken(inner: MemoryPorts) -> Overtaken {
    Overtaken {
        inner,
        hidden: Vec::new(),
        just_ticked: false,
        claims_ordered: false,
    }
}

fn overtaken_but_claims_ordered(inner: MemoryPorts) -> Overtaken {
    Overtaken {
        claims_ordered: true,
        ..overtaken(inner)
    }
}

#[test]
fn waiting_for_the_peers_gives_the_ordered_record() {
    let ordered = run_swarm(|p| p);
    let waited = run_swarm(overtaken);
    for (i, (a, b)) in ordered.iter().zip(&waited).enumerate() {
        assert_eq!(a.len(), STEPS as usize);
        assert_eq!(a, b, "agent {i}: the reports differ");
    }
    // From step 2 on, each hears both others at every step.
    assert!(waited
        .iter()
        .all(|rs| rs.iter().skip(1).all(|r| r.inbox.accepted == 2)));
}

#[test]
fn without_the_wait_the_overtaken_messages_are_lost() {
    let lost = run_swarm(overtaken_but_claims_ordered);
    // Every look is the first after a tick: nothing is ever seen.
    assert!(
        lost.iter()
            .all(|rs| rs.iter().all(|r| r.inbox.accepted == 0)),
        "{:?}",
        lost[0].iter().map(|r| r.inbox).collect::<Vec<_>>()
    );
}
