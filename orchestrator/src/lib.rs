//! The swarm orchestrator: scenario, world, links, clock, supervision,
//! baselines, record and report. The binary `swarm` is a thin CLI over it.

pub mod config;
pub mod links;
pub mod scenario;
pub mod world;
