//! Chapter 6 of the dissertation: a person and a robot working together.
//!
//! * Adaptive task allocation (section 6.2): a [`Layout`] of one-agent and
//!   joint tasks in the plane, the discounted value of Eq. 6.1
//!   ([`ValueModel`]), Bayesian goal inference with the Boltzmann policy
//!   ([`GoalBelief`]), the min-makespan allocation of appendix A.4 as a MILP
//!   ([`milp::solve`], `good_lp` over microlp, HiGHS with the `highs`
//!   feature) and by exhaustive search ([`exhaustive::solve`]), the four
//!   robots of the study ([`RobotKind`]) and a noisily rational simulated
//!   person ([`Person`]), put together by [`sim::run`].
//! * t-predictability (section 6.3): [`predict`], exact by enumeration and
//!   the l-best approximation (branch and bound over the lowest-cost plan
//!   remainders).
//!
//! Units: positions in metres, both agents move at the same constant speed
//! (metres per second), times in seconds. No transport, no runtime: the
//! agent's mission and the orchestrator's world use this crate (the
//! orchestrator only the person's side: [`person`], [`layout`], [`value`]).

pub mod exhaustive;
pub mod geom;
#[cfg(feature = "robot")]
pub mod heuristic;
#[cfg(feature = "robot")]
pub mod inference;
pub mod layout;
#[cfg(feature = "robot")]
pub mod milp;
pub mod person;
pub mod plan;
pub mod predict;
#[cfg(feature = "robot")]
pub mod robot;
#[cfg(feature = "robot")]
pub mod sim;
#[cfg(feature = "robot")]
pub mod study;
pub mod value;
pub mod world;

pub use geom::P2;
#[cfg(feature = "robot")]
pub use inference::GoalBelief;
pub use layout::{Layout, LayoutGen, Task, TaskKind};

pub use person::{Person, PersonModel};
pub use plan::{JointPlan, Problem};
#[cfg(feature = "robot")]
pub use robot::{Robot, RobotKind};

pub use value::ValueModel;

#[cfg(all(test, feature = "robot"))]
mod tests;
