//! The swarm orchestrator: scenario, world, links, clock, supervision,
//! baselines, record and report. The binary `swarm` is a thin CLI over it.

pub mod baseline;
pub mod bus;
pub mod run_loop;
pub mod config;
pub mod control;
pub mod export;
pub mod fds;
pub mod hosts;
pub mod links;
pub mod live;
pub mod registry;
pub mod report;
pub mod run;
pub mod scenario;
pub mod score;
pub mod supervise;
pub mod trials;
pub mod world;
