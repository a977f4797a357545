//! The consensus rounds of one step: send the PDFs, wait until every live
//! in-neighbour's PDFs of the same round are in (or a timeout), average,
//! repeat. Other traffic that arrives meanwhile is kept for the next step.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use protocol::agent_to_agent::{AgentMessage, Payload};
use protocol::agent_to_orchestrator::Inbox;
use protocol::orchestrator_to_agent::Tick;
use protocol::validate::{check_agent_message, Context};
use protocol::{decode, encode, AgentId, Header};
use tracing::warn;

use crate::consensus::Cbdf;
use crate::transport::{Arrival, Transport, TransportError};

/// How long a round waits for a silent neighbour before going on without
/// it. Only a failing peer makes a round wait this long.
const ROUND_TIMEOUT: Duration = Duration::from_secs(2);
/// Longest single wait, so the deadline is checked often enough.
const WAIT_SLICE: Duration = Duration::from_millis(50);

/// What the rounds cost and carried.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Exchanged {
    /// Bytes of one round's payload (the PDFs).
    pub payload_bytes: usize,
    pub sent_bytes: usize,
    pub recv_bytes: usize,
    /// Rounds that went on without some neighbour.
    pub timed_out: u32,
}

/// What an arrival is to the round in progress.
enum Kind {
    /// A round of this step's consensus, from `owner`.
    Round { round: u32, pdfs: Vec<Vec<f64>>, bytes: usize },
    /// A consensus message of another step, or invalid: dropped.
    Stale,
    /// Anything else: not the rounds' business.
    Other,
}

fn classify(a: &Arrival, header: &Header, ctx: &Context) -> Kind {
    let Ok(message) = decode::<AgentMessage>(&a.bytes) else { return Kind::Other };
    let Some(Payload::Cbdf { round, pdfs }) = message.payloads.first() else { return Kind::Other };
    if message.header.step != header.step || check_agent_message(&message, ctx, a.owner).is_err() {
        return Kind::Stale;
    }
    Kind::Round { round: *round, pdfs: pdfs.clone(), bytes: protocol::codec::encoded_len(&message.payloads[0]) }
}

pub fn exchange(
    cbdf: &mut Cbdf,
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
    for r in 1..=cbdf.rounds() {
        let payload = cbdf.share(r);
        out.payload_bytes = protocol::codec::encoded_len(&payload);
        transport.broadcast(&encode(&AgentMessage { header, payloads: vec![payload] }))?;
        out.sent_bytes += out.payload_bytes * tick.links_out.len();
        transport.wake_peers(&tick.links_out)?;

        let mut got: BTreeMap<AgentId, Vec<Vec<f64>>> = BTreeMap::new();
        let deadline = Instant::now() + ROUND_TIMEOUT;
        loop {
            let arrivals: Vec<Arrival> = std::mem::take(&mut early).into_iter().chain(transport.drain_peers()).collect();
            for a in arrivals {
                match classify(&a, &header, ctx) {
                    Kind::Round { round, .. } if round > r => early.push(a),
                    Kind::Round { round, pdfs, bytes } if round == r => {
                        if tick.links_in_now.contains(&a.owner) {
                            out.recv_bytes += bytes;
                            got.insert(a.owner, pdfs);
                        } else {
                            stats.link_down += 1;
                        }
                    }
                    Kind::Round { .. } | Kind::Stale => stats.wrong_step += 1,
                    Kind::Other => held.push(a),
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
        let received: Vec<&[Vec<f64>]> = got.values().map(Vec::as_slice).collect();
        if let Err(e) = cbdf.mix(&received) {
            warn!(round = r, "consensus average failed, PDF kept: {e}");
        }
    }
    held.extend(early);
    Ok(out)
}
