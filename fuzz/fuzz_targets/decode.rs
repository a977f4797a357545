//! Every message type the runtime decodes, on the same bytes: decoding
//! must return Ok or Err, never panic; what decodes must validate without
//! panicking and survive a re-encode unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::agent_to_agent::AgentMessage;
use protocol::agent_to_orchestrator::Upward;
use protocol::control::{ControlReply, ControlRequest};
use protocol::orchestrator_to_agent::{AgentSpec, Command};
use protocol::validate::{self, Context};
use protocol::{decode, encode, Message, SwarmId};

/// A small swarm, so that decoded messages reach the deeper checks.
const CTX: Context = Context { swarm: SwarmId(1), n_agents: 4, n_targets: 2, cells: 16, last_step: 50 };

/// Re-encoding what decoded must give a message that decodes to the same
/// bytes again (postcard accepts overlong varints, so the first bytes may
/// differ; the canonical form must be stable).
fn stable<T: Message>(m: &T) {
    let once = encode(m);
    match decode::<T>(&once) {
        Ok(again) => assert_eq!(encode(&again), once, "re-encoding changed the bytes"),
        Err(e) => panic!("a decoded message does not decode after encoding: {e}"),
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = decode::<AgentMessage>(data) {
        let _ = validate::check_agent_message(&m, &CTX, m.header.sender);
        stable(&m);
    }
    if let Ok(c) = decode::<Command>(data) {
        let _ = validate::check_command(&c, &CTX);
        stable(&c);
    }
    if let Ok(u) = decode::<Upward>(data) {
        let _ = validate::check_upward(&u, &CTX, 0);
        stable(&u);
    }
    if let Ok(s) = decode::<AgentSpec>(data) {
        stable(&s);
    }
    if let Ok(r) = decode::<ControlRequest>(data) {
        stable(&r);
    }
    if let Ok(r) = decode::<ControlReply>(data) {
        stable(&r);
    }
});
