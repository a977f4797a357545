//! Everything that crosses a process boundary in the swarm runtime.
//!
//! One codec: [`encode`] and a strict [`decode`]. postcard is positional, so
//! the order of fields and enum variants below *is* the wire format; any
//! change to it must bump [`PROTOCOL_VERSION`]. The golden-byte tests in
//! `tests/wire_format.rs` fail when the layout moves without that bump.
//!
//! Messages are grouped by direction: [`orchestrator_to_agent`],
//! [`agent_to_agent`], [`agent_to_orchestrator`]. Decoding only proves that
//! bytes have the right shape; [`validate`] checks that the values make sense
//! for this swarm (ids in range, finite numbers, bounded sizes).

pub mod agent_to_agent;
pub mod agent_to_orchestrator;
pub mod codec;
pub mod common;
pub mod control;
pub mod model;
pub mod orchestrator_to_agent;
pub mod people;
pub mod planning;
pub mod sensor;
pub mod service;
pub mod teamwork;
pub mod validate;

pub use codec::{decode, encode, DecodeError, Message, PROTOCOL_VERSION};
pub use common::{AgentId, GridSpec, Header, Pose, Step, SwarmId, TargetId, Vec2};
