//! One robot of the swarm, as a library so that tests and the orchestrator's
//! centralised baseline share the exact same sensor and filter code.
//!
//! The estimation layers (`sensor`, `filter`, `dbf`) never see the topology
//! or the truth: they see readings and what arrived.

pub mod dbf;
pub mod filter;
pub mod sensor;
