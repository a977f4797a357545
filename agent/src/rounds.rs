//! The rounds of one step, for an estimator that has them (CbDF): send its
//! share, wait until every live in-neighbour's message of the same round is
//! in (or a timeout), mix, repeat. What arrives is sorted and gated by the
//! inbox; other traffic that arrives meanwhile is kept for the next step.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use estimation::estimator::Estimator;
use protocol::agent_to_agent::{AgentMessage, Payload};
use protocol::agent_to_orchestrator::Inbox;
use protocol::orchestrator_to_agent::Tick;
use protocol::validate::Context;
use protocol::{encode, AgentId, Header};
use tracing::warn;
use transport::{Arrival, Transport, TransportError};

use crate::inbox::{sort_round, RoundArrival};

/// How long a round waits for a silent neighbour before going on without
/// it. Only a failing peer makes a round wait this long; it bounds a
/// transport wait and never enters an estimate.
const ROUND_TIMEOUT: Duration = Duration::from_secs(2);
/// Longest single wait, so the deadline is checked often enough.
const WAIT_SLICE: Duration = Duration::from_millis(50);

/// What the rounds cost and carried.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Exchanged {
    /// Bytes of one round's payload.
    pub payload_bytes: usize,
    pub sent_bytes: usize,
    pub recv_bytes: usize,
    /// Rounds that went on without some neighbour.
    pub timed_out: u32,
}

pub fn exchange(
    est: &mut dyn Estimator,
    tick: &Tick,
    header: Header,
    ctx: &Context,
    transport: &mut dyn Transport,
    held: &mut Vec<Arrival>,
    stats: &mut Inbox,
) -> Result<Exchanged, TransportError> {
    let mut out = Exchanged::default();
    // What arrived before the rounds began may hold some of them already.
    let mut early: Vec<Arrival> = std::mem::take(held);
    for r in 1..=est.rounds() {
        let payloads: Vec<Payload> = est.share(r).into_iter().collect();
        out.payload_bytes = payloads.iter().map(protocol::codec::encoded_len).sum();
        transport.broadcast(&encode(&AgentMessage { header, payloads, people: vec![] }))?;
        out.sent_bytes += out.payload_bytes * tick.links_out.len();
        transport.wake_peers(&tick.links_out)?;

        let mut got: BTreeMap<AgentId, Payload> = BTreeMap::new();
        let deadline = Instant::now() + ROUND_TIMEOUT;
        loop {
            let arrivals: Vec<Arrival> = std::mem::take(&mut early).into_iter().chain(transport.drain_peers()).collect();
            for a in arrivals {
                match sort_round(&a, tick, ctx) {
                    RoundArrival::Round { round, .. } if round > r => early.push(a),
                    RoundArrival::Round { from, round, payload, bytes } if round == r => {
                        out.recv_bytes += bytes;
                        got.insert(from, payload);
                    }
                    RoundArrival::LinkDown => stats.link_down += 1,
                    RoundArrival::Round { .. } | RoundArrival::Stale => stats.wrong_step += 1,
                    RoundArrival::Other => held.push(a),
                }
            }
            if tick.links_in_now.iter().all(|n| got.contains_key(n)) {
                break;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                warn!(round = r, heard = got.len(), of = tick.links_in_now.len(), "consensus round timed out");
                out.timed_out += 1;
                break;
            }
            transport.wait_peers(left.min(WAIT_SLICE));
        }
        let received: Vec<&Payload> = got.values().collect();
        if let Err(e) = est.mix(r, &received) {
            warn!(round = r, "consensus average failed, PDF kept: {e}");
        }
    }
    held.extend(early);
    Ok(out)
}
