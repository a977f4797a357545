//! Planner A (section 4.2): MPC for searching and tracking a moving target
//! with a linear sensor whose measurements arrive only inside a sector.
//! Objective Eq. 4.4: `sum_i w1 tr(P_{k+i|k}) + w2 |x_hat_{k+i|k} - p_{k+i}|^2`
//! with the covariance recursion of Eq. 4.3 under the smooth arrival
//! weight of Eq. 4.5, and the target mean predicted without noise. Two
//! sequential solves: range factor only, then the full weight with the
//! bearings taken from the first solve's trajectory.

use std::time::Instant;

use nalgebra::Matrix2;

use super::kalman::{Kf, KfModel};
use super::kinematics::{Robot, RobotState};
use super::sqp::{self, SqpOptions};
pub use super::tracking_cost::TrackingParams;
use super::tracking_cost::Objective;
use super::warm::{self, Warm};
use super::{FallbackReason, Outcome, Plan};


/// Planner A with its warm start and fallback count.
pub struct TrackingPlanner {
    robot: Robot,
    params: TrackingParams,
    warm: Warm,
}

impl TrackingPlanner {
    pub fn new(robot: Robot, params: TrackingParams) -> Self {
        let warm = Warm::new(&robot, params.horizon.max(1));
        Self { robot, params, warm }
    }

    /// Number of steps that fell back instead of using a solve.
    pub fn fallbacks(&self) -> u64 {
        self.warm.fallbacks
    }

    pub fn params(&self) -> &TrackingParams {
        &self.params
    }

    /// One MPC step from `state` on the belief `kf` under `model`.
    pub fn plan(&mut self, state: &RobotState, kf: &Kf, model: &KfModel) -> Plan {
        let t0 = Instant::now();
        let start = self.warm.start(&self.robot, state);
        let belief_ok = kf.mean.iter().chain(kf.cov.iter()).all(|v| v.is_finite())
            && model_finite(model)
            && [state.x, state.y, state.theta, state.v].iter().all(|v| v.is_finite());
        if !belief_ok {
            return self.warm.fallback(&self.robot, state, FallbackReason::NonFinite, t0);
        }
        let (lo, hi) = warm::bounds(&self.robot, start.len());
        let mut first = Objective { robot: &self.robot, start: *state, kf, model, params: &self.params, bearings: None };
        let opts1 = SqpOptions { max_iterations: self.params.sqp.max_iterations.min(self.params.first_iterations), ..self.params.sqp };
        let r1 = sqp::solve(&first, &lo, &hi, &start, &opts1);
        if let Err(reason) = warm::accept(&r1) {
            return self.warm.fallback(&self.robot, state, reason, t0);
        }
        let bearings = reference_bearings(&self.robot, state, &r1.inputs, kf, model);
        first.bearings = Some(&bearings);
        let r2 = sqp::solve(&first, &lo, &hi, &r1.inputs, &self.params.sqp);
        match warm::accept(&r2) {
            Ok(()) => {
                let iterations = r1.iterations + r2.iterations;
                self.warm.solved(&self.robot, state, r2.inputs, r2.objective, iterations, t0)
            }
            Err(reason) => self.warm.fallback(&self.robot, state, reason, t0),
        }
    }
}

fn model_finite(m: &KfModel) -> bool {
    let mats: [&Matrix2<f64>; 4] = [&m.a, &m.q, &m.c, &m.r];
    mats.iter().all(|x| x.iter().all(|v| v.is_finite())) && m.bu.iter().all(|v| v.is_finite())
}

/// Direction from each planned position of the first step to the target
/// mean predicted for that step.
fn reference_bearings(robot: &Robot, state: &RobotState, u: &[f64], kf: &Kf, model: &KfModel) -> Vec<f64> {
    let mut states = Vec::new();
    robot.rollout_raw(state, u, &mut states);
    let mut mean = kf.mean;
    states
        .iter()
        .map(|s| {
            mean = model.a * mean + model.bu;
            (mean.y - s.y).atan2(mean.x - s.x)
        })
        .collect()
}

impl Outcome {
    pub fn is_solved(&self) -> bool {
        matches!(self, Outcome::Solved)
    }
}

#[cfg(test)]
#[path = "tracking_tests.rs"]
mod tests;
