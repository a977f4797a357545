//! Baselines that run in the orchestrator, outside the agents.

pub mod cf;
