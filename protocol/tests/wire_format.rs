//! Pins the wire format. If one of these fails, the layout of a message
//! changed: bump `PROTOCOL_VERSION` and re-pin the bytes deliberately.

use protocol::agent_to_agent::{AgentMessage, Pair, Payload, TargetReading, TrackRow};
use protocol::agent_to_orchestrator::{Inbox, Upward};
use protocol::orchestrator_to_agent::{Command, Gone, Tick};
use protocol::sensor::Reading;
use protocol::codec::peek_agent_header;
use protocol::people::PersonPair;
use protocol::{decode, encode, DecodeError, Header, Pose, SwarmId, Vec2, PROTOCOL_VERSION};

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn header(step: u32, sender: u16) -> Header {
    Header { swarm: SwarmId(0x0102_0304_0506_0708), sender, step }
}

fn sample_message() -> AgentMessage {
    AgentMessage {
        header: header(3, 1),
        payloads: vec![Payload::Lifo(vec![Pair {
            agent: 2,
            step: 2,
            pose: Pose { x: 1.0, y: -2.0, theta: 0.5 },
            readings: vec![
                TargetReading { target: 0, reading: Reading::Scalar(0.25) },
                TargetReading { target: 1, reading: Reading::Miss },
            ],
        }])],
        people: vec![PersonPair { agent: 1, step: 3, person: 0, samples: vec![Some(Vec2::new(1.0, 2.0)), None] }],
    }
}

#[test]
fn agent_message_golden_bytes() {
    let bytes = encode(&sample_message());
    assert_eq!(
        hex(&bytes),
        "0a888e98a8c0e080810101030100010202000000000000f03f00000000000000c0000000000000e03f020001000000000000d03f0100010103000201000000000000f03f000000000000004000"
    );
    // Protocol v10 (issue 15 item 4): after the payloads the sender's
    // person pairs: one (01), agent 1, step 3, person 0, two samples:
    // Some (01) at (1, 2), None (00).
    assert_eq!(decode::<AgentMessage>(&bytes), Ok(sample_message()));
    // The header alone: version, swarm, sender, step; payloads unread.
    assert_eq!(peek_agent_header(&bytes[..12]), Ok(header(3, 1)));
    assert_eq!(peek_agent_header(&bytes[..11]).map_err(|_| ()), Err(()));
}

/// The particle-filter payloads are variants 2 and 3, after the grid ones.
#[test]
fn particle_payload_golden_bytes() {
    let m = AgentMessage {
        header: header(3, 1),
        payloads: vec![
            Payload::LifoPf(vec![]),
            Payload::FifoPf { pairs: vec![], track_list: vec![TrackRow { time: 1, has: vec![3] }] },
        ],
        people: vec![],
    };
    let bytes = encode(&m);
    // payloads: 2; LifoPf = 02, no pairs; FifoPf = 03, no pairs, one row
    // (time 1, bitmap of one byte 0x03); no person pairs (00).
    assert_eq!(hex(&bytes), "0a888e98a8c0e0808101010302020003000101010300");
    assert_eq!(decode::<AgentMessage>(&bytes), Ok(m));
}

#[test]
fn tick_golden_bytes() {
    let tick = Command::Tick(Tick {
        header: header(7, Header::ORCHESTRATOR),
        pose: Pose { x: 10.0, y: 20.0, theta: 0.0 },
        truth: vec![Vec2::new(50.0, 60.0)],
        links_in: vec![0, 2],
        links_out: vec![0],
        links_in_now: vec![2],
        want_pdf: true,
        obstacles: vec![Vec2::new(30.0, 40.0)],
        gone: vec![Gone { agent: 2, last_step: 6 }],
        people: vec![vec![Vec2::new(1.0, 2.0)]],
        teamwork: None,
    });
    let bytes = encode(&tick);
    assert_eq!(
        hex(&bytes),
        "0a00888e98a8c0e0808101ffff03070000000000002440000000000000344000000000000000000100000000000049400000000000004e400200020100010201010000000000003e4000000000000044400102060101000000000000f03f000000000000004000"
    );
    assert_eq!(decode::<Command>(&bytes), Ok(tick));
}

/// A task run's report (issue 16): appended to `Report` as an option.
#[test]
fn teamwork_report_golden_bytes() {
    use protocol::agent_to_orchestrator::Report;
    use protocol::teamwork::{PlanChange, PlanReason, TeamworkReport};
    let up = Upward::Report(Report {
        header: header(4, 0),
        pose: Pose::default(),
        readings: vec![],
        estimates: vec![],
        inbox: Inbox::default(),
        plan: None,
        people: vec![],
        teamwork: Some(Box::new(TeamworkReport {
            next: Vec2::new(1.0, 2.0),
            goal: Some(3),
            belief: vec![0.5, 0.5],
            change: Some(PlanChange { reason: PlanReason::Deviation, person_first: Some(1), person: vec![1], robot: vec![3, 0], makespan: 4.0, solve_us: 7 }),
        })),
    });
    let bytes = encode(&up);
    // ... inbox (eight zeros), plan None (00), people none (00), teamwork Some (01): next (1, 2), goal Some(3),
    // two beliefs, change Some: Deviation (04), person_first Some(1),
    // person [1], robot [3, 0], makespan 4.0, solve_us 7.
    assert_eq!(
        hex(&bytes),
        "0a01888e98a8c0e0808101000400000000000000000000000000000000000000000000000000000000000000000000000001000000000000f03f0000000000000040010302000000000000e03f000000000000e03f010401010101020300000000000000104007"
    );
    assert_eq!(decode::<Upward>(&bytes), Ok(up));
}

#[test]
fn version_is_checked_before_the_body() {
    let mut bytes = encode(&sample_message());
    bytes[0] = (PROTOCOL_VERSION + 1) as u8;
    assert_eq!(
        decode::<AgentMessage>(&bytes),
        Err(DecodeError::Version { found: PROTOCOL_VERSION + 1 })
    );
}

#[test]
fn trailing_bytes_are_rejected() {
    let mut bytes = encode(&sample_message());
    bytes.push(0);
    assert_eq!(decode::<AgentMessage>(&bytes), Err(DecodeError::TrailingBytes(1)));
}

#[test]
fn truncated_and_empty_messages_are_rejected() {
    let bytes = encode(&sample_message());
    assert_eq!(decode::<AgentMessage>(&[]), Err(DecodeError::MissingVersion));
    for len in 1..bytes.len() {
        assert!(decode::<AgentMessage>(&bytes[..len]).is_err(), "prefix of {len} bytes decoded");
    }
}

#[test]
fn a_message_of_one_kind_does_not_decode_as_another() {
    let up = encode(&Upward::Ready { header: header(0, 4), pid: 77 });
    assert!(decode::<AgentMessage>(&up).is_err());
    let _ = Inbox::default();
}

/// v9: a report's inbox ends with `never_came`, the neighbours' messages
/// of the step before that never came within the agent's wait.
#[test]
fn report_inbox_golden_bytes() {
    use protocol::agent_to_orchestrator::Report;
    let inbox = Inbox { accepted: 4, link_down: 1, never_came: 2, ..Inbox::default() };
    let report = Upward::Report(Report {
        header: header(5, 3),
        pose: Pose { x: 0.0, y: 0.0, theta: 0.0 },
        readings: vec![],
        estimates: vec![],
        inbox,
        plan: None,
        people: vec![],
        teamwork: None,
    });
    let bytes = encode(&report);
    // ... readings 00, estimates 00, inbox 04 01 00 00 00 00 00 02, plan
    // 00, people 00, teamwork 00.
    assert!(hex(&bytes).ends_with("00000401000000000002000000"), "{}", hex(&bytes));
    assert_eq!(decode::<Upward>(&bytes), Ok(report));
    assert_eq!(inbox.rejected(), 0, "what never came was never rejected");
}
