use std::collections::VecDeque;

use protocol::agent_to_agent::{AgentMessage, Pair, Payload};
use protocol::model::{EstimatorKind, FifoOptions, TargetModel};
use protocol::orchestrator_to_agent::{Gone, TransportLimits};
use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
use protocol::{encode, GridSpec, Header, Pose, SwarmId};
use transport::{TransportError, Wake};

use super::*;

const SWARM: SwarmId = SwarmId(9);

fn spec(agent: AgentId, first_step: Step, clock: ClockMode) -> AgentSpec {
    AgentSpec {
        swarm: SWARM,
        agent,
        seed: 1,
        steps: 10,
        grid: GridSpec {
            x_min: 0.0,
            x_max: 4.0,
            y_min: 0.0,
            y_max: 4.0,
            nx: 4,
            ny: 4,
        },
        sensors: vec![
            SensorSpec {
                model: SensorModel::Range { sigma: 1.0 },
                domain: SensorDomain::default()
            };
            5
        ],
        targets: vec![TargetModel::STATIC],
        estimators: vec![EstimatorKind::Lifo],
        fifo: FifoOptions::default(),
        clock,
        first_step,
        previous_last_step: 0,
        cbdf_rounds: 0,
        limits: TransportLimits {
            max_message_bytes: 1 << 16,
            subscriber_buffer: 4,
        },
        prior: protocol::planning::Prior::Uniform,
        mission: None,
        teamwork: None,
    }
}

fn tick(step: Step, links_in: Vec<AgentId>, gone: Vec<AgentId>) -> Tick {
    Tick {
        header: Header {
            swarm: SWARM,
            sender: Header::ORCHESTRATOR,
            step,
        },
        pose: Pose::default(),
        truth: vec![],
        links_in,
        links_out: vec![],
        links_in_now: vec![],
        want_pdf: false,
        obstacles: vec![],
        gone: gone
            .into_iter()
            .map(|agent| Gone {
                agent,
                last_step: 1,
            })
            .collect(),
        people: vec![],
        teamwork: None,
    }
}

fn step_message(sender: AgentId, step: Step) -> Arrival {
    let pair = Pair {
        agent: sender,
        step,
        pose: Pose::default(),
        readings: vec![],
    };
    let bytes = encode(&AgentMessage {
        header: Header {
            swarm: SWARM,
            sender,
            step,
        },
        payloads: vec![Payload::Lifo(vec![pair])],
        people: vec![],
    });
    Arrival {
        owner: sender,
        bytes,
    }
}

fn round_message(sender: AgentId, step: Step) -> Arrival {
    let payloads = vec![Payload::Cbdf {
        round: 1,
        pdfs: vec![],
    }];
    Arrival {
        owner: sender,
        bytes: encode(&AgentMessage {
            header: Header {
                swarm: SWARM,
                sender,
                step,
            },
            payloads,
            people: vec![],
        }),
    }
}

/// A transport that brings one batch of arrivals per wait, and says
/// whether it orders them before ticks.
struct Scripted {
    ordered: bool,
    batches: VecDeque<Vec<Arrival>>,
    ready: Vec<Arrival>,
    waits: usize,
}

impl Scripted {
    fn new(ordered: bool, batches: Vec<Vec<Arrival>>) -> Self {
        Self {
            ordered,
            batches: batches.into(),
            ready: Vec::new(),
            waits: 0,
        }
    }
}

impl Transport for Scripted {
    fn next_command(&mut self, _: Duration) -> Result<Wake, TransportError> {
        Ok(Wake::Idle)
    }
    fn drain_peers(&mut self) -> Vec<Arrival> {
        std::mem::take(&mut self.ready)
    }
    fn broadcast(&mut self, _: &[u8]) -> Result<(), TransportError> {
        Ok(())
    }
    fn send_up(&mut self, _: &[u8]) -> Result<(), TransportError> {
        Ok(())
    }
    fn wake_peers(&mut self, _: &[AgentId]) -> Result<(), TransportError> {
        Ok(())
    }
    fn wait_peers(&mut self, timeout: Duration) {
        self.waits += 1;
        match self.batches.pop_front() {
            Some(batch) => self.ready.extend(batch),
            None => std::thread::sleep(timeout),
        }
    }
    fn ordered(&self) -> bool {
        self.ordered
    }
}

#[test]
fn messages_that_come_after_the_tick_are_waited_for() {
    let mut t = Scripted::new(
        false,
        vec![vec![], vec![step_message(2, 4)], vec![step_message(3, 4)]],
    );
    let mut arrivals = vec![step_message(1, 4)];
    let (missing, waited) = complete(
        &mut arrivals,
        &tick(5, vec![1, 2, 3], vec![]),
        &spec(0, 1, ClockMode::Lockstep),
        &mut t,
    );
    assert_eq!((missing, waited), (vec![], true));
    assert_eq!(arrivals.len(), 3);
    assert_eq!(t.waits, 3);
}

#[test]
fn nothing_waits_when_everything_is_in() {
    let mut t = Scripted::new(false, vec![]);
    let mut arrivals = vec![step_message(2, 4), step_message(1, 4)];
    let (missing, waited) = complete(
        &mut arrivals,
        &tick(5, vec![1, 2], vec![]),
        &spec(0, 1, ClockMode::Lockstep),
        &mut t,
    );
    assert_eq!((missing, waited, t.waits), (vec![], false, 0));
}

/// An ordered transport, the realtime clock, the first step of the run and
/// of a restarted process: nothing to wait for.
#[test]
fn ordered_transports_other_clocks_and_first_steps_never_wait() {
    for (ordered, first_step, clock, k) in [
        (true, 1, ClockMode::Lockstep, 5),
        (false, 1, ClockMode::Realtime, 5),
        (false, 1, ClockMode::Lockstep, 1),
        (false, 5, ClockMode::Lockstep, 5),
    ] {
        let mut t = Scripted::new(ordered, vec![]);
        let (missing, waited) = complete(
            &mut Vec::new(),
            &tick(k, vec![1], vec![]),
            &spec(0, first_step, clock),
            &mut t,
        );
        assert_eq!(
            (missing, waited, t.waits),
            (vec![], false, 0),
            "{ordered} {first_step} {clock:?} {k}"
        );
    }
}

/// Only the step before's own message of a live neighbour over a link
/// that was up counts: not its rounds, not its next step's message, not a
/// message on another's key; gone neighbours are not waited for.
#[test]
fn only_the_right_message_of_a_live_neighbour_counts() {
    let mut t = Scripted::new(false, vec![]);
    let forged = Arrival {
        owner: 3,
        bytes: step_message(1, 4).bytes,
    };
    let mut arrivals = vec![
        round_message(1, 4),
        step_message(2, 5),
        forged,
        step_message(4, 4),
    ];
    let started = Instant::now();
    let (missing, waited) = complete(
        &mut arrivals,
        &tick(5, vec![0, 1, 2, 3, 4], vec![4]),
        &spec(0, 1, ClockMode::Lockstep),
        &mut t,
    );
    assert_eq!((missing, waited), (vec![1, 2, 3], true));
    let took = started.elapsed();
    assert!(took >= PEER_WAIT && took < PEER_WAIT * 3, "{took:?}");
    let mut waits = Waits::default();
    waits.add(&[1, 2, 3], true);
    waits.add(&[], false);
    assert_eq!(
        waits,
        Waits {
            steps_waited: 1,
            never_came: 3
        }
    );
}
