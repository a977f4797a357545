//! Agents as threads of one test, talking through the in-memory transport:
//! the same runtime and bytes as the real processes, without shared memory.

use std::time::Duration;

use agent::runtime;
use transport::memory::Hub;
use protocol::agent_to_orchestrator::{Report, Upward};
use protocol::model::{EstimatorKind, FifoOptions, TargetModel};
use protocol::orchestrator_to_agent::{AgentSpec, ClockMode, Command, Tick, TransportLimits};
use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
use protocol::{decode, encode, GridSpec, Header, Pose, SwarmId, Vec2};

const SWARM: SwarmId = SwarmId(42);
const N: usize = 3;
const STEPS: u32 = 8;

fn spec(agent: u16) -> AgentSpec {
    AgentSpec {
        swarm: SWARM,
        agent,
        seed: 5,
        steps: STEPS,
        grid: GridSpec { x_min: 0.0, x_max: 20.0, y_min: 0.0, y_max: 20.0, nx: 20, ny: 20 },
        sensors: vec![SensorSpec { model: SensorModel::Range { sigma: 2.0 }, domain: SensorDomain::default() }; N],
        targets: vec![TargetModel::STATIC],
        estimators: vec![EstimatorKind::Lifo],
        fifo: FifoOptions::default(),
        clock: ClockMode::Lockstep,
        first_step: 1,
        previous_last_step: 0,
        cbdf_rounds: 10,
        limits: TransportLimits { max_message_bytes: 1 << 20, subscriber_buffer: 4 },
        prior: protocol::planning::Prior::Uniform,
        mission: None,
        teamwork: None,
    }
}

/// Line 0 - 1 - 2: agent i hears its neighbours.
fn neighbours(i: u16) -> Vec<u16> {
    (0..N as u16).filter(|&j| j.abs_diff(i) == 1).collect()
}

fn tick(i: u16, k: u32) -> Vec<u8> {
    encode(&Command::Tick(Tick {
        header: Header { swarm: SWARM, sender: Header::ORCHESTRATOR, step: k },
        pose: Pose { x: 2.0 + 8.0 * f64::from(i), y: 3.0, theta: 0.0 },
        truth: vec![Vec2::new(11.0, 12.0)],
        links_in: if k == 1 { vec![] } else { neighbours(i) },
        links_out: neighbours(i),
        links_in_now: neighbours(i),
        want_pdf: false,
        obstacles: vec![],
        gone: vec![],
        people: vec![],
        teamwork: None,
    }))
}

#[test]
fn three_agents_on_a_line_exchange_and_count_what_they_drop() {
    let hub = Hub::new(N);
    let threads: Vec<_> = (0..N as u16)
        .map(|i| {
            let mut ports = hub.endpoint(i);
            std::thread::spawn(move || runtime::run(spec(i), &mut ports))
        })
        .collect();
    let ready = hub.take_reports(N, Duration::from_secs(10));
    assert_eq!(ready.len(), N);
    assert!(ready.iter().all(|(_, b)| matches!(decode::<Upward>(b), Ok(Upward::Ready { .. }))));

    let mut reports: Vec<Vec<Report>> = vec![Vec::new(); N];
    for k in 1..=STEPS {
        if k == 4 {
            hub.inject(1, 0, b"\x02 not a message".to_vec());
        }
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
        hub.send_command(i, encode(&Command::Shutdown(Header { swarm: SWARM, sender: Header::ORCHESTRATOR, step: STEPS })));
    }
    for t in threads {
        assert_eq!(t.join().expect("agent thread").expect("clean exit"), runtime::Exit::Shutdown);
    }

    for (i, rs) in reports.iter().enumerate() {
        assert_eq!(rs.len(), STEPS as usize, "agent {i}");
        // Agent 2 is two hops from agent 0: its buffer holds all three
        // robots from step 3 on (Proposition 1), never before.
        let cb = |k: usize| rs[k - 1].estimates[0].cb_pairs;
        let far = if i == 1 { 2 } else { 3 };
        assert!(cb(far - 1) < 3 && cb(far) == 3, "agent {i}: {:?}", (1..=STEPS as usize).map(cb).collect::<Vec<_>>());
    }
    // Everyone hears everyone on the medium but accepts only neighbours.
    let at = |i: usize, k: usize| rs_inbox(&reports, i, k);
    assert_eq!(at(0, 5).accepted, 1);
    assert_eq!(at(0, 5).link_down, 1);
    assert_eq!(at(1, 5).accepted, 2);
    // The injected garbage reached agent 1 at step 4 and was counted.
    assert_eq!(at(1, 4).undecodable, 1);
    assert_eq!(reports.iter().flatten().map(|r| r.inbox.undecodable).sum::<u32>(), 1);
}

fn rs_inbox(reports: &[Vec<Report>], i: usize, k: usize) -> protocol::agent_to_orchestrator::Inbox {
    reports[i][k - 1].inbox
}
