//! Warm starts and fallbacks shared by both planners: the previous plan
//! shifted by one step, and what to do when a solve is unusable.

use std::time::Instant;

use super::kinematics::{Robot, RobotState};
use super::sqp::{SqpResult, SqpStatus};
use super::{FallbackReason, Outcome, Plan};

/// Constraint violation accepted as solver tolerance.
pub const FEASIBILITY_TOL: f64 = super::sqp::FEASIBILITY_TOL;

/// The previous solution and the fallback counter.
pub struct Warm {
    pub horizon: usize,
    /// Flattened inputs of the last plan (2 * horizon), or none yet.
    pub last: Option<Vec<f64>>,
    pub fallbacks: u64,
}

/// Input box repeated over the horizon.
pub fn bounds(robot: &Robot, n: usize) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = robot.input_bounds();
    ((0..n).map(|j| lo[j % 2]).collect(), (0..n).map(|j| hi[j % 2]).collect())
}

/// Whether an SQP result may be used, or why not.
pub fn accept(r: &SqpResult) -> Result<(), FallbackReason> {
    match &r.status {
        SqpStatus::Converged => {}
        SqpStatus::MaxIterations => {
            if !(r.objective < r.start_objective) {
                return Err(FallbackReason::MaxIterationsNoProgress);
            }
        }
        SqpStatus::TimeLimit => return Err(FallbackReason::TimeLimit),
        SqpStatus::QpFailed(e) => return Err(FallbackReason::QpFailed(e.clone())),
        SqpStatus::NonFinite => return Err(FallbackReason::NonFinite),
    }
    if !r.objective.is_finite() || r.inputs.iter().any(|v| !v.is_finite()) {
        return Err(FallbackReason::NonFinite);
    }
    if r.max_violation > FEASIBILITY_TOL {
        return Err(FallbackReason::ConstraintViolation);
    }
    Ok(())
}

impl Warm {
    pub fn new(_robot: &Robot, horizon: usize) -> Self {
        Self { horizon, last: None, fallbacks: 0 }
    }

    /// The previous plan shifted by one step (last input repeated), or
    /// the stop input over the horizon at the first step.
    pub fn start(&self, robot: &Robot, state: &RobotState) -> Vec<f64> {
        match &self.last {
            Some(u) if u.len() == 2 * self.horizon && self.horizon > 0 => {
                let mut s = u[2..].to_vec();
                s.extend_from_slice(&u[u.len() - 2..]);
                s
            }
            _ => self.stop(robot, state),
        }
    }

    /// Brakes as hard as allowed, then holds still.
    pub fn stop(&self, robot: &Robot, state: &RobotState) -> Vec<f64> {
        let mut s = *state;
        let mut out = Vec::with_capacity(2 * self.horizon);
        for _ in 0..self.horizon {
            let u = robot.stop_input(&s);
            s = robot.step(&s, u);
            out.extend_from_slice(&u);
        }
        out
    }

    /// Records a solved plan.
    pub fn solved(
        &mut self,
        robot: &Robot,
        state: &RobotState,
        inputs: Vec<f64>,
        objective: f64,
        iterations: u32,
        t0: Instant,
    ) -> Plan {
        self.finish(robot, state, inputs, objective, Outcome::Solved, iterations, t0)
    }

    /// The shifted previous plan, or a stop when there is none or it is
    /// not finite; counted.
    pub fn fallback(&mut self, robot: &Robot, state: &RobotState, reason: FallbackReason, t0: Instant) -> Plan {
        let shifted = self.start(robot, state);
        let inputs = if shifted.iter().all(|v| v.is_finite()) { shifted } else { self.stop(robot, state) };
        self.fallback_with(robot, state, inputs, reason, t0)
    }

    /// A fallback with inputs chosen by the caller; counted. Its objective
    /// is reported as infinite: no solve stands behind it.
    pub fn fallback_with(
        &mut self,
        robot: &Robot,
        state: &RobotState,
        inputs: Vec<f64>,
        reason: FallbackReason,
        t0: Instant,
    ) -> Plan {
        self.fallbacks += 1;
        self.finish(robot, state, inputs, f64::INFINITY, Outcome::Fallback(reason), 0, t0)
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &mut self,
        robot: &Robot,
        state: &RobotState,
        inputs: Vec<f64>,
        objective: f64,
        outcome: Outcome,
        iterations: u32,
        t0: Instant,
    ) -> Plan {
        let inputs: Vec<f64> = inputs
            .chunks_exact(2)
            .flat_map(|u| robot.clamp_input(state, [u[0], u[1]]))
            .collect();
        let states = robot.rollout(state, &inputs);
        let input = [inputs.first().copied().unwrap_or(0.0), inputs.get(1).copied().unwrap_or(0.0)];
        self.last = Some(inputs);
        Plan { input, states, objective, outcome, iterations, solve_time: t0.elapsed() }
    }
}
