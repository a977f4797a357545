//! MPC planners of chapter 4: Planner A tracks a target seen through a
//! sector-shaped field of view (section 4.2), Planner B searches for a
//! static target with a binary sensor among obstacles (section 4.3). Both
//! are single-shooting SQP over the input sequence with Clarabel QPs.
//! Pure library: the runtime calls `plan` once per step.

pub mod barrier;
pub mod problem;
pub mod follow;
pub mod follow_safety;
pub mod fov;
pub mod gmm;
pub mod hessian;
pub mod kalman;
pub mod kinematics;
pub mod pnd;
pub mod qp;
pub mod rollout;
pub mod safety;
pub mod search;
pub mod sqp;
pub mod tracking;
pub mod tracking_cost;
mod warm;

use std::time::Duration;

pub use kinematics::{Field, Limits, Model, Robot, RobotState};
pub use hessian::HessianModel;
pub use sqp::{SqpOptions, SqpStatus};

/// Why a planner did not use the optimiser's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum FallbackReason {
    /// A QP subproblem failed (its error carries the solver status).
    QpFailed(qp::QpError),
    /// Iteration limit reached without improving on the warm start.
    MaxIterationsNoProgress,
    TimeLimit,
    /// A belief, state or objective value was not finite.
    NonFinite,
    /// The start state violates a barrier (an obstacle is too close).
    InfeasibleStart,
    /// The returned plan violates the state constraints beyond tolerance.
    ConstraintViolation,
    /// The plan's first step left no escape from a moving obstacle
    /// (`safety`): an evasive manoeuvre that keeps `predicted_clearance`
    /// was applied instead.
    Evasive { predicted_clearance: f64 },
    /// No manoeuvre keeps the safe distance under the obstacles'
    /// prediction; the one that keeps the most, `predicted_clearance`,
    /// was applied.
    Unavoidable { predicted_clearance: f64 },
}

/// Result of a planning step or the fallback taken instead.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    Solved,
    Fallback(FallbackReason),
}

/// What the runtime applies (`input`) and reports.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub input: [f64; 2],
    /// Planned states k+1..k+H (re-simulated with `Robot::step`).
    pub states: Vec<RobotState>,
    pub objective: f64,
    pub outcome: Outcome,
    pub iterations: u32,
    /// Wall time of the solve, for reporting only.
    pub solve_time: Duration,
}
