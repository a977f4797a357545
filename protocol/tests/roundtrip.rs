//! Property tests: every message survives encode/decode unchanged, and no
//! byte string makes `decode` panic.

use proptest::prelude::*;
use protocol::agent_to_agent::{AgentMessage, Pair, Payload, TargetReading, TrackRow};
use protocol::agent_to_orchestrator::{Estimate, Inbox, Report, Upward};
use protocol::model::EstimatorKind;
use protocol::orchestrator_to_agent::{Command, Gone, Tick};
use protocol::planning::{KalmanState, PlanReport};
use protocol::sensor::Reading;
use protocol::control::{ControlReply, ControlRequest};
use protocol::orchestrator_to_agent::AgentSpec;
use protocol::codec::peek_agent_header;
use protocol::{decode, encode, DecodeError, Header, Message, Pose, SwarmId, Vec2, PROTOCOL_VERSION};

fn header() -> impl Strategy<Value = Header> {
    (any::<u64>(), any::<u16>(), any::<u32>())
        .prop_map(|(s, sender, step)| Header { swarm: SwarmId(s), sender, step })
}

fn vec2() -> impl Strategy<Value = Vec2> {
    (-1e6..1e6f64, -1e6..1e6f64).prop_map(|(x, y)| Vec2::new(x, y))
}

fn pose() -> impl Strategy<Value = Pose> {
    (-1e6..1e6f64, -1e6..1e6f64, -4.0..4.0f64).prop_map(|(x, y, theta)| Pose { x, y, theta })
}

fn reading() -> impl Strategy<Value = Reading> {
    prop_oneof![
        Just(Reading::Miss),
        any::<f64>().prop_filter("NaN != NaN", |z| !z.is_nan()).prop_map(Reading::Scalar),
        vec2().prop_map(Reading::Planar),
    ]
}

fn pair() -> impl Strategy<Value = Pair> {
    (any::<u16>(), any::<u32>(), pose(), prop::collection::vec((any::<u16>(), reading()), 0..4))
        .prop_map(|(agent, step, pose, rs)| Pair {
            agent,
            step,
            pose,
            readings: rs
                .into_iter()
                .map(|(target, reading)| TargetReading { target, reading })
                .collect(),
        })
}

fn track_row() -> impl Strategy<Value = TrackRow> {
    (any::<u32>(), prop::collection::vec(any::<u8>(), 0..3)).prop_map(|(time, has)| TrackRow { time, has })
}

fn payload() -> impl Strategy<Value = Payload> {
    prop_oneof![
        prop::collection::vec(pair(), 0..12).prop_map(Payload::Lifo),
        (prop::collection::vec(pair(), 0..12), prop::collection::vec(track_row(), 0..12))
            .prop_map(|(pairs, track_list)| Payload::Fifo { pairs, track_list }),
        prop::collection::vec(pair(), 0..12).prop_map(Payload::LifoPf),
        (prop::collection::vec(pair(), 0..12), prop::collection::vec(track_row(), 0..12))
            .prop_map(|(pairs, track_list)| Payload::FifoPf { pairs, track_list }),
        (1u32..20, prop::collection::vec(prop::collection::vec(0.0..1.0f64, 0..9), 0..3))
            .prop_map(|(round, pdfs)| Payload::Cbdf { round, pdfs }),
    ]
}

fn agent_message() -> impl Strategy<Value = AgentMessage> {
    let person = (any::<u16>(), any::<u32>(), any::<u16>(), prop::collection::vec(prop::option::of((-1e3..1e3f64, -1e3..1e3f64)), 0..12))
        .prop_map(|(agent, step, person, samples)| protocol::people::PersonPair {
            agent,
            step,
            person,
            samples: samples.into_iter().map(|s| s.map(|(x, y)| protocol::Vec2::new(x, y))).collect(),
        });
    (header(), prop::collection::vec(payload(), 0..3), prop::collection::vec(person, 0..2))
        .prop_map(|(header, payloads, people)| AgentMessage { header, payloads, people })
}

fn estimate() -> impl Strategy<Value = Estimate> {
    let kind = prop::sample::select(EstimatorKind::ALL.to_vec());
    (kind, vec2(), vec2(), 0.0..10.0f64, any::<u32>(), prop::option::of(prop::collection::vec(0.0..1.0f64, 0..16)))
        .prop_map(|(estimator, map, mean, entropy, bytes, pdf)| Estimate {
            estimator,
            target: 0,
            map,
            mean,
            cov: [1.0, 0.0, 0.0, 1.0],
            entropy,
            true_cell_mass: 0.5,
            diverged: false,
            cb_pairs: bytes % 64,
            cb_bytes: bytes,
            stored_lag: bytes % 7,
            lost_pairs: bytes % 5,
            sent_bytes: bytes / 2,
            recv_bytes: bytes / 3,
            pdf,
        })
}

fn plan() -> impl Strategy<Value = PlanReport> {
    (pose(), prop::collection::vec(vec2(), 0..8), prop::option::of(vec2()), any::<u32>(), prop::option::of("[a-z ]{0,12}"))
        .prop_map(|(next, planned, kalman, n, fallback)| PlanReport {
            next,
            speed: f64::from(n % 4),
            input: [0.5, -0.25],
            planned,
            objective: f64::from(n) / 7.0,
            fallback,
            iterations: n % 20,
            solve_us: n,
            fallbacks: n % 3,
            kalman: kalman.map(|mean| KalmanState { mean, cov: [2.0, 0.1, 0.1, 3.0] }),
            pnd: (n % 2 == 0).then_some(0.25),
            components: n % 5,
            localised: n % 2 == 1,
        })
}

fn encode_version() -> Vec<u8> {
    postcard::to_allocvec(&PROTOCOL_VERSION).unwrap_or_default()
}

/// What decoded must encode and decode again to the same bytes.
fn stable<T: Message>(bytes: &[u8]) -> Result<(), TestCaseError> {
    if let Ok(m) = decode::<T>(bytes) {
        let once = encode(&m);
        let again = decode::<T>(&once).map_err(|e| TestCaseError::fail(format!("re-decode: {e}")))?;
        prop_assert_eq!(encode(&again), once);
    }
    Ok(())
}

fn decode_as_everything(bytes: &[u8]) -> Result<(), TestCaseError> {
    stable::<AgentMessage>(bytes)?;
    stable::<Command>(bytes)?;
    stable::<Upward>(bytes)?;
    stable::<AgentSpec>(bytes)?;
    stable::<ControlRequest>(bytes)?;
    stable::<ControlReply>(bytes)
}

proptest! {
    #[test]
    fn agent_messages_round_trip(m in agent_message()) {
        prop_assert_eq!(decode::<AgentMessage>(&encode(&m)), Ok(m));
    }

    /// The header read alone is the decoded message's header.
    #[test]
    fn an_agent_message_header_peeks_as_it_decodes(m in agent_message()) {
        prop_assert_eq!(peek_agent_header(&encode(&m)), Ok(m.header));
    }

    /// A peek never panics, and on bytes that decode it agrees with decode.
    #[test]
    fn a_peek_of_any_bytes_agrees_with_decode(bytes in prop::collection::vec(any::<u8>(), 0..64)) {
        let peeked = peek_agent_header(&bytes);
        if let Ok(m) = decode::<AgentMessage>(&bytes) {
            prop_assert_eq!(peeked, Ok(m.header));
        }
    }

    #[test]
    fn commands_round_trip(h in header(), p in pose(), truth in prop::collection::vec(vec2(), 0..4),
                           links in prop::collection::vec(any::<u16>(), 0..8), want_pdf in any::<bool>(),
                           obstacles in prop::collection::vec(vec2(), 0..4),
                           gone in prop::collection::vec((any::<u16>(), any::<u32>()), 0..4),
                           teamwork in prop::option::of(teamwork_tick().prop_map(Box::new))) {
        let gone = gone.into_iter().map(|(agent, last_step)| Gone { agent, last_step }).collect();
        let c = Command::Tick(Tick { header: h, pose: p, truth, links_in: links.clone(), links_out: links.clone(), links_in_now: links, want_pdf, obstacles, gone, people: vec![vec![Vec2::new(1.0, 2.0)]], teamwork });
        prop_assert_eq!(decode::<Command>(&encode(&c)), Ok(c));
    }

    #[test]
    fn reports_round_trip(h in header(), p in pose(), es in prop::collection::vec(estimate(), 0..3),
                          plan in prop::option::of(plan()), teamwork in prop::option::of(teamwork_report().prop_map(Box::new))) {
        let u = Upward::Report(Report { header: h, pose: p, readings: vec![], estimates: es, inbox: Inbox::default(), plan, people: vec![], teamwork });
        prop_assert_eq!(decode::<Upward>(&encode(&u)), Ok(u));
    }

    /// Random bytes, decoded as every message type the runtime decodes:
    /// an error or a message, never a panic; what decodes re-encodes to
    /// bytes that decode again.
    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        decode_as_everything(&bytes)?;
    }

    /// The same behind a correct version prefix, so the bodies reach the
    /// message decoders instead of stopping at the version.
    #[test]
    fn random_bodies_never_panic(body in prop::collection::vec(any::<u8>(), 0..256)) {
        let mut bytes = encode_version();
        bytes.extend_from_slice(&body);
        decode_as_everything(&bytes)?;
    }

    /// Bytes that do not start with this protocol version are an error for
    /// every message type, whatever follows.
    #[test]
    fn wrong_version_is_always_an_error(version in any::<u16>().prop_filter("ours", |v| *v != PROTOCOL_VERSION),
                                        body in prop::collection::vec(any::<u8>(), 0..64)) {
        let mut bytes = postcard::to_allocvec(&version).unwrap_or_default();
        bytes.extend_from_slice(&body);
        let expected = || Some(DecodeError::Version { found: version });
        prop_assert_eq!(decode::<AgentMessage>(&bytes).err(), expected());
        prop_assert_eq!(decode::<Command>(&bytes).err(), expected());
        prop_assert_eq!(decode::<Upward>(&bytes).err(), expected());
        prop_assert!(decode::<AgentSpec>(&bytes).is_err());
        prop_assert!(decode::<ControlRequest>(&bytes).is_err());
        prop_assert!(decode::<ControlReply>(&bytes).is_err());
    }

    /// Every strict prefix of a valid message is an error (the decoder
    /// never accepts a cut-off message), and so is a message with bytes
    /// after it.
    #[test]
    fn truncated_or_extended_messages_are_errors(m in agent_message(), extra in prop::collection::vec(any::<u8>(), 1..8)) {
        let bytes = encode(&m);
        for cut in 0..bytes.len() {
            prop_assert!(decode::<AgentMessage>(&bytes[..cut]).is_err(), "prefix of {} bytes decoded", cut);
        }
        let mut longer = bytes.clone();
        longer.extend_from_slice(&extra);
        prop_assert_eq!(decode::<AgentMessage>(&longer).err(), Some(DecodeError::TrailingBytes(extra.len())));
    }

    /// Bytes of a valid message with a random corruption: no panic.
    #[test]
    fn corrupted_messages_never_panic(m in agent_message(), at in any::<prop::sample::Index>(), b in any::<u8>()) {
        let mut bytes = encode(&m);
        let i = at.index(bytes.len());
        bytes[i] = b;
        let _ = decode::<AgentMessage>(&bytes);
    }
}

fn teamwork_tick() -> impl Strategy<Value = protocol::teamwork::TeamworkTick> {
    use protocol::teamwork::{DoneBy, TaskDone, TeamworkTick};
    let done = prop::option::of((any::<u32>(), 0..3u8).prop_map(|(step, b)| TaskDone {
        step,
        by: [DoneBy::Person, DoneBy::Robot, DoneBy::Both][usize::from(b)],
    }));
    (vec2(), vec2(), prop::collection::vec(done, 0..8), prop::option::of(any::<u16>()))
        .prop_map(|(person, robot, done, oracle_goal)| TeamworkTick { person, robot, done, oracle_goal })
}

fn teamwork_report() -> impl Strategy<Value = protocol::teamwork::TeamworkReport> {
    use protocol::teamwork::{PlanChange, PlanReason, TeamworkReport};
    let change = (0..5u8, prop::option::of(any::<u16>()), prop::collection::vec(any::<u16>(), 0..6), prop::collection::vec(any::<u16>(), 0..6), -1e3..1e3f64, any::<u32>())
        .prop_map(|(r, person_first, person, robot, makespan, solve_us)| PlanChange {
            reason: [PlanReason::Start, PlanReason::Exhausted, PlanReason::Deadlock, PlanReason::PersonReached, PlanReason::Deviation][usize::from(r)],
            person_first,
            person,
            robot,
            makespan,
            solve_us,
        });
    (vec2(), prop::option::of(any::<u16>()), prop::collection::vec(0.0..1.0f64, 0..8), prop::option::of(change))
        .prop_map(|(next, goal, belief, change)| TeamworkReport { next, goal, belief, change })
}
