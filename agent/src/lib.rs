//! One robot of the swarm, as a library so that tests and the orchestrator's
//! centralised baseline share the exact same sensor and filter code.
//!
//! The estimation layers (`sensor`, `filter`, `dbf`) never see the topology
//! or the truth: they see readings and what arrived. `inbox` is where the
//! link set is enforced; `runtime` is the step loop; `transport` moves bytes.
//! `planner` holds the MPC planners of chapter 4 as a pure library;
//! `mission` runs one on the robot's own belief every step.

pub mod belief;
pub mod consensus;
pub mod dbf;
pub mod estimator;
pub mod filter;
pub mod inbox;
pub mod mission;
pub mod planner;
pub mod process;
pub mod rounds;
pub mod runtime;
pub mod sensor;
pub mod transport;
