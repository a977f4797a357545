//! The receiving side of the links: what arrived is decoded, validated and
//! gated by the link set here, and nowhere else, so the filters only ever
//! see messages that a real network with that topology would have delivered
//! (ALGORITHMS.md section 1). A step's buffers travel over the links of the
//! step before (`tick.links_in`); the rounds of a consensus happen within a
//! step, over its links to live peers (`tick.links_in_now`).

use protocol::agent_to_agent::{AgentMessage, Payload};
use protocol::agent_to_orchestrator::Inbox;
use protocol::orchestrator_to_agent::{ClockMode, Tick};
use protocol::codec::peek_agent_header;
use protocol::validate::{check_agent_message, check_header, Context, Invalid};
use protocol::{decode, AgentId};

use transport::Arrival;

/// A message that may be fused, with its size on the wire.
#[derive(Debug, Clone, PartialEq)]
pub struct Accepted {
    pub from: AgentId,
    pub message: AgentMessage,
    pub bytes: usize,
}

/// One step's arrivals, sorted.
#[derive(Debug, Default)]
pub struct Sorted {
    pub accepted: Vec<Accepted>,
    /// Sent at the current step by a peer that started it first: they belong
    /// to the next step and are looked at again then.
    pub held: Vec<Arrival>,
}

/// Sorts one step's arrivals into accepted messages, held ones and counted
/// drops. Lockstep: a message is accepted only if it was sent at step
/// `k - 1` over a link that was up then (`tick.links_in`), and at most one
/// per sender (extra copies count as invalid). Realtime: a late message
/// (any step before `k`) is accepted at the first step it reaches, over a
/// link that is up then.
pub fn sort(arrivals: Vec<Arrival>, tick: &Tick, ctx: &Context, clock: ClockMode, stats: &mut Inbox) -> Sorted {
    let expected_step = tick.header.step.saturating_sub(1);
    let mut accepted: Vec<Accepted> = Vec::new();
    let mut held = Vec::new();
    for arrival in arrivals {
        match gate(arrival.owner, &arrival.bytes, tick, ctx, clock) {
            Gate::Open => {}
            Gate::Held => {
                held.push(arrival);
                continue;
            }
            Gate::LinkDown => {
                stats.link_down += 1;
                continue;
            }
        }
        let message = match decode::<AgentMessage>(&arrival.bytes) {
            Ok(m) => m,
            Err(_) => {
                stats.undecodable += 1;
                continue;
            }
        };
        if let Err(why) = check_agent_message(&message, ctx, arrival.owner) {
            match why {
                Invalid::ForeignSwarm(_) => stats.foreign_swarm += 1,
                Invalid::WrongSender { .. } => stats.wrong_sender += 1,
                Invalid::StepOutOfRange(_) => stats.wrong_step += 1,
                _ => stats.invalid += 1,
            }
            continue;
        }
        // This step's consensus rounds (from a peer that started them
        // first) are held for the rounds; a round of an earlier step came
        // after its rounds were over.
        if message.header.step == tick.header.step {
            held.push(arrival);
            continue;
        }
        if message.payloads.iter().any(|p| p.round().is_some()) {
            // A round of an earlier step: from a robot whose link was down
            // then (every robot hears every round's broadcast), or from a
            // neighbour after the rounds had ended without it.
            if tick.links_in.contains(&arrival.owner) {
                stats.wrong_step += 1;
            } else {
                stats.link_down += 1;
            }
            continue;
        }
        let on_time = match clock {
            ClockMode::Lockstep => message.header.step == expected_step,
            ClockMode::Realtime => message.header.step < tick.header.step,
        };
        if !on_time {
            stats.wrong_step += 1;
            continue;
        }
        if !tick.links_in.contains(&arrival.owner) {
            stats.link_down += 1;
            continue;
        }
        let duplicate = |a: &Accepted| {
            a.from == arrival.owner && (clock == ClockMode::Lockstep || a.message.header.step == message.header.step)
        };
        if accepted.iter().any(duplicate) {
            stats.invalid += 1;
            continue;
        }
        stats.accepted += 1;
        accepted.push(Accepted { from: arrival.owner, message, bytes: arrival.bytes.len() });
    }
    accepted.sort_by_key(|a| (a.from, a.message.header.step));
    Sorted { accepted, held }
}

/// What the header alone says of an arrival with a valid header.
enum Gate {
    /// Of this step (from a peer that started it first): held, undecoded,
    /// for this step's rounds or the next step, which look at it in full.
    Held,
    /// Of a past step, from a robot whose link to this one was down then:
    /// a real network would never have delivered it.
    LinkDown,
    /// Anything else, a header that fails validation included: decoded
    /// and checked in full.
    Open,
}

/// Sorts an arrival on its header, before the cost of a decode: most of
/// what a robot hears in a large swarm came over a link that is down, and
/// a decode per held message per look is wasted work.
fn gate(owner: AgentId, bytes: &[u8], tick: &Tick, ctx: &Context, clock: ClockMode) -> Gate {
    let Ok(header) = peek_agent_header(bytes) else { return Gate::Open };
    if check_header(&header, ctx, owner).is_err() {
        return Gate::Open;
    }
    let past = match clock {
        ClockMode::Lockstep => header.step + 1 == tick.header.step,
        ClockMode::Realtime => header.step < tick.header.step,
    };
    if header.step == tick.header.step {
        Gate::Held
    } else if past && !tick.links_in.contains(&owner) {
        Gate::LinkDown
    } else {
        Gate::Open
    }
}

/// Whether these bytes from `owner` are of this step (sorted again at the
/// next one) over a link that is down now (`tick.links_in_now`): the next
/// step's [`sort`] drops them as sent over a link that was down, since
/// its `links_in` are this step's links (with the robots that were not
/// live now, who sent nothing). Only for an agent without rounds, which
/// look at this step's messages within the step.
pub fn early_over_a_down_link(owner: AgentId, bytes: &[u8], tick: &Tick, ctx: &Context, clock: ClockMode) -> bool {
    matches!(gate(owner, bytes, tick, ctx, clock), Gate::Held) && !tick.links_in_now.contains(&owner)
}

/// Whether [`sort`] would drop these bytes from `owner`, on their header
/// alone, as sent over a link that was down: they need not be kept.
pub fn over_a_down_link(owner: AgentId, bytes: &[u8], tick: &Tick, ctx: &Context, clock: ClockMode) -> bool {
    matches!(gate(owner, bytes, tick, ctx, clock), Gate::LinkDown)
}

/// What an arrival during the rounds of step `tick.header.step` is.
#[derive(Debug)]
pub enum RoundArrival {
    /// A valid round message of this step over a link that is up now.
    Round { from: AgentId, round: u32, payload: Payload, bytes: usize },
    /// A round message of this step over a link that is down: dropped.
    LinkDown,
    /// A round message of another step, or invalid: dropped.
    Stale,
    /// Not a round message: the rounds leave it for the next step.
    Other,
}

/// Sorts one arrival during the rounds of a step.
pub fn sort_round(arrival: &Arrival, tick: &Tick, ctx: &Context) -> RoundArrival {
    let Ok(mut message) = decode::<AgentMessage>(&arrival.bytes) else { return RoundArrival::Other };
    let Some(round) = message.payloads.first().and_then(Payload::round) else { return RoundArrival::Other };
    if message.header.step != tick.header.step || check_agent_message(&message, ctx, arrival.owner).is_err() {
        return RoundArrival::Stale;
    }
    if !tick.links_in_now.contains(&arrival.owner) {
        return RoundArrival::LinkDown;
    }
    let payload = message.payloads.swap_remove(0);
    let bytes = protocol::codec::encoded_len(&payload);
    RoundArrival::Round { from: arrival.owner, round, payload, bytes }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::agent_to_agent::Pair;
    use protocol::{encode, Header, Pose, SwarmId};

    const SWARM: SwarmId = SwarmId(7);

    fn ctx() -> Context {
        Context { swarm: SWARM, n_agents: 3, n_targets: 1, cells: 4, last_step: 10 }
    }

    fn tick(step: u32, links_in: Vec<AgentId>) -> Tick {
        Tick {
            header: Header { swarm: SWARM, sender: Header::ORCHESTRATOR, step },
            pose: Pose::default(),
            truth: vec![],
            links_in,
            links_out: vec![],
            links_in_now: vec![],
            want_pdf: false,
            obstacles: vec![],
            gone: vec![],
            people: vec![],
            teamwork: None,
        }
    }

    fn message(swarm: SwarmId, sender: u16, step: u32, pair_agent: u16) -> Vec<u8> {
        encode(&AgentMessage {
            header: Header { swarm, sender, step },
            payloads: vec![Payload::Lifo(vec![Pair {
                agent: pair_agent,
                step: step.max(1),
                pose: Pose::default(),
                readings: vec![],
            }])],
            people: vec![],
        })
    }

    fn arrival(owner: AgentId, bytes: Vec<u8>) -> Arrival {
        Arrival { owner, bytes }
    }

    /// The drop before the copy is the drop `sort` makes, and only that:
    /// each of the arrivals below is dropped uncopied exactly when sorting
    /// it alone counts it under `link_down`.
    #[test]
    fn what_is_dropped_uncopied_is_what_sort_drops_as_link_down() {
        let cases = [
            (2, message(SWARM, 2, 4, 2), true),       // past step, link down
            (1, message(SWARM, 1, 4, 1), false),      // past step, link up
            (2, message(SWARM, 2, 5, 2), false),      // this step: held
            (2, vec![0xde, 0xad], false),             // garbage: decoded, refused
            (2, message(SwarmId(8), 2, 4, 2), false), // foreign: counted as such
        ];
        for (i, (owner, bytes, down)) in cases.into_iter().enumerate() {
            let t = tick(5, vec![1]);
            assert_eq!(over_a_down_link(owner, &bytes, &t, &ctx(), ClockMode::Lockstep), down, "case {i}");
            let mut stats = Inbox::default();
            sort(vec![arrival(owner, bytes)], &t, &ctx(), ClockMode::Lockstep, &mut stats);
            assert_eq!(stats.link_down == 1, down, "case {i}: {stats:?}");
        }
    }

    /// A message of this step from a robot not linked now: dropped now,
    /// it is what the next step's sort would count as over a down link;
    /// from a linked robot it is kept, and the next step accepts it.
    #[test]
    fn an_early_message_over_a_down_link_is_what_the_next_step_drops() {
        let mut now = tick(5, vec![1]);
        now.links_in_now = vec![1];
        let next = tick(6, vec![1]); // the links of step 5
        for (owner, down) in [(2, true), (1, false)] {
            let bytes = message(SWARM, owner, 5, owner);
            assert_eq!(early_over_a_down_link(owner, &bytes, &now, &ctx(), ClockMode::Lockstep), down);
            let mut stats = Inbox::default();
            let got = sort(vec![arrival(owner, bytes)], &next, &ctx(), ClockMode::Lockstep, &mut stats);
            assert_eq!((stats.link_down == 1, got.accepted.len() == 1), (down, !down), "owner {owner}");
        }
    }

    #[test]
    fn each_kind_of_bad_message_is_counted_and_dropped() {
        let arrivals = vec![
            arrival(1, message(SWARM, 1, 4, 1)),          // good
            arrival(2, message(SWARM, 2, 4, 2)),          // link 2 -> me down
            arrival(1, vec![0xde, 0xad]),                 // garbage
            arrival(1, message(SwarmId(8), 1, 4, 1)),     // foreign swarm
            arrival(1, message(SWARM, 2, 4, 1)),          // wrong sender
            arrival(1, message(SWARM, 1, 3, 1)),          // stale step
            arrival(1, message(SWARM, 1, 4, 9)),          // agent id out of range
            arrival(1, message(SWARM, 1, 4, 1)),          // duplicate
            arrival(1, message(SWARM, 1, 5, 1)),          // next step's: held
        ];
        let mut stats = Inbox::default();
        let got = sort(arrivals, &tick(5, vec![1]), &ctx(), ClockMode::Lockstep, &mut stats);
        assert_eq!(got.accepted.len(), 1);
        assert_eq!(got.accepted[0].from, 1);
        assert_eq!(got.held.len(), 1);
        assert_eq!(
            stats,
            Inbox {
                accepted: 1,
                link_down: 1,
                undecodable: 1,
                foreign_swarm: 1,
                wrong_sender: 1,
                wrong_step: 1,
                invalid: 2,
                never_came: 0,
            }
        );
    }

    /// Over a down link a past step's message is dropped on its header,
    /// body unread (a garbage body counts as link-down, not undecodable);
    /// over an up link the same bytes are decoded and refused; a down-link
    /// message of this step is still held for the next one.
    #[test]
    fn a_down_link_drops_on_the_header_alone() {
        let mut garbled = message(SWARM, 2, 4, 2);
        garbled.truncate(12);
        garbled.extend([0xff; 5]);
        let arrivals = vec![
            arrival(2, garbled.clone()),
            arrival(2, message(SWARM, 2, 5, 2)),
            arrival(2, message(SwarmId(8), 2, 4, 2)), // foreign: still checked
        ];
        let mut stats = Inbox::default();
        let got = sort(arrivals, &tick(5, vec![1]), &ctx(), ClockMode::Lockstep, &mut stats);
        assert!(got.accepted.is_empty());
        assert_eq!(got.held.len(), 1);
        assert_eq!(stats, Inbox { link_down: 1, foreign_swarm: 1, ..Inbox::default() });
        let mut stats = Inbox::default();
        sort(vec![arrival(2, garbled)], &tick(5, vec![2]), &ctx(), ClockMode::Lockstep, &mut stats);
        assert_eq!(stats, Inbox { undecodable: 1, ..Inbox::default() });
    }

    #[test]
    fn non_finite_numbers_never_pass() {
        let bytes = encode(&AgentMessage {
            header: Header { swarm: SWARM, sender: 1, step: 1 },
            payloads: vec![Payload::Lifo(vec![Pair {
                agent: 1,
                step: 1,
                pose: Pose { x: f64::NAN, y: 0.0, theta: 0.0 },
                readings: vec![],
            }])],
            people: vec![],
        });
        let mut stats = Inbox::default();
        assert!(sort(vec![arrival(1, bytes)], &tick(2, vec![1]), &ctx(), ClockMode::Lockstep, &mut stats).accepted.is_empty());
        assert_eq!(stats.invalid, 1);
    }

    #[test]
    fn realtime_takes_late_messages_once_each() {
        let arrivals = vec![
            arrival(1, message(SWARM, 1, 2, 1)),
            arrival(1, message(SWARM, 1, 4, 1)),
            arrival(1, message(SWARM, 1, 4, 1)),
            arrival(1, message(SWARM, 1, 5, 1)),
        ];
        let mut stats = Inbox::default();
        let got = sort(arrivals, &tick(5, vec![1]), &ctx(), ClockMode::Realtime, &mut stats);
        let steps: Vec<u32> = got.accepted.iter().map(|a| a.message.header.step).collect();
        assert_eq!(steps, [2, 4]);
        assert_eq!(got.held.len(), 1);
        assert_eq!(stats.invalid, 1);
    }
}
