//! The human-following NMPC of section 5.3.4 (Eq. 5.5) on the unicycle
//! with acceleration (Eq. 2.12), single-shooting SQP over Clarabel QPs
//! like Planners A and B.
//!
//! Objective (Eq. 5.5a) over the planned states `i = 1..N`:
//! `q1 (|p_i - p^h_i|^2 - d_c^2)^2 + q2 (v_i - v^h_i)^2` plus
//! `q3 (a_i^2 + omega_i^2)` over the inputs. The dissertation writes the
//! first term as an absolute value; its square is the same target and
//! smooth, which the SQP needs. Constraints: speed bounds, the field, the
//! safe distance to the person's predicted position (Eq. 5.5d, squared)
//! and, only for obstacles the unconstrained solution enters, the
//! ellipse approximations of appendix A.3 (Eq. 5.5e), re-solved with
//! those obstacles active.
//!
//! Under Eq. 2.12 the position at `k+1` is fixed by the state at `k` (the
//! input moves speed and heading first), so position constraints start
//! at `i = 2`: the position at `i = 1` was planned at the step before.

use std::time::Instant;

use nalgebra::{DMatrix, Vector2};

use super::barrier::{margin, Obstacle};
use super::follow_safety::{guard, Guard, Reach, Walls};
use super::kinematics::{Robot, RobotState};
use super::problem::Problem;
use super::rollout::{V, X, Y};
use super::sqp::{self, SqpOptions};
use super::warm::{self, Warm};
use super::{FallbackReason, Plan};

/// Weights and distances of Eq. 5.5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowParams {
    pub horizon: usize,
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
    /// Comfort distance `d_c`, m.
    pub comfort: f64,
    /// Safe distance `d_s` the plan keeps to the person's predicted
    /// position, m (the caller may add a margin for the estimate's error).
    pub safe: f64,
    /// Clearance the plan keeps to an obstacle's boundary, m (through the
    /// inflated ellipse of `barrier::margin`).
    pub obstacle_clearance: f64,
    /// Rounds of "solve, check, activate the violated obstacles".
    pub activation_rounds: u32,
    /// Steps the safety layer (`follow_safety`) looks ahead.
    pub guard_horizon: usize,
    /// The fastest a person walks, m/s: how fast the safety layer's
    /// reachable set grows (section 5.4.1's people walk 1-1.5 m/s).
    pub person_speed: f64,
    pub sqp: SqpOptions,
}

impl Default for FollowParams {
    /// Section 5.4.1: 5 steps, 2.8 m comfort, 1 m safe distance.
    fn default() -> Self {
        Self {
            horizon: 5,
            q1: 0.05,
            q2: 1.0,
            q3: 0.1,
            comfort: 2.8,
            safe: 1.0,
            obstacle_clearance: 0.3,
            activation_rounds: 3,
            // As `Safety::for_robot` at 90 degrees per second: a half turn
            // (4 steps) and two to drive off.
            guard_horizon: 6,
            person_speed: 1.5,
            sqp: SqpOptions::default(),
        }
    }
}

/// The person at one planned step: the tracking reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PersonRef {
    pub position: Vector2<f64>,
    pub speed: f64,
}

/// What a follow step decided besides the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct FollowPlan {
    pub plan: Plan,
    /// Obstacles whose constraints were active in the final solve.
    pub active: Vec<usize>,
    /// Solves taken (1 + activation rounds that found a violation).
    pub solves: u32,
    /// What the safety layer did (`Safe` when it had no reachable set).
    pub guard: Guard,
}

struct Objective<'a> {
    robot: &'a Robot,
    start: RobotState,
    /// References for `i = 1..=N`.
    refs: &'a [PersonRef],
    params: &'a FollowParams,
    obstacles: Vec<&'a Obstacle>,
}

/// `margin` and its gradient in the position, by central differences of
/// the closed form (two evaluations each way; exact enough for the QP).
fn margin_grad(o: &Obstacle, p: &Vector2<f64>, clearance: f64) -> (f64, Vector2<f64>) {
    let m = margin(&o.shape, &o.position, p, clearance);
    let h = 1e-6;
    let dx = (margin(&o.shape, &o.position, &(p + Vector2::new(h, 0.0)), clearance)
        - margin(&o.shape, &o.position, &(p - Vector2::new(h, 0.0)), clearance))
        / (2.0 * h);
    let dy = (margin(&o.shape, &o.position, &(p + Vector2::new(0.0, h)), clearance)
        - margin(&o.shape, &o.position, &(p - Vector2::new(0.0, h)), clearance))
        / (2.0 * h);
    (m, Vector2::new(dx, dy))
}

impl Objective<'_> {
    /// Rows of `constraints`: two speed bounds per step, then from the
    /// second step four field bounds, the person, and each obstacle.
    #[cfg(test)]
    fn n_constraints(&self) -> usize {
        let h = self.refs.len();
        2 * h + h.saturating_sub(1) * (5 + self.obstacles.len())
    }
}

impl Problem for Objective<'_> {
    fn objective(&self, u: &[f64]) -> f64 {
        let mut states = Vec::with_capacity(self.refs.len());
        self.robot.rollout_raw(&self.start, u, &mut states);
        let p = self.params;
        let dc2 = p.comfort * p.comfort;
        let mut f = 0.0;
        for (s, r) in states.iter().zip(self.refs) {
            let e = (s.x - r.position.x).powi(2) + (s.y - r.position.y).powi(2) - dc2;
            f += p.q1 * e * e + p.q2 * (s.v - r.speed).powi(2);
        }
        f + p.q3 * u.iter().map(|v| v * v).sum::<f64>()
    }

    fn gradient(&self, u: &[f64], g: &mut [f64]) {
        let ro = self.robot.rollout_sensitivity(&self.start, u);
        let p = self.params;
        let dc2 = p.comfort * p.comfort;
        for (gj, uj) in g.iter_mut().zip(u) {
            *gj = 2.0 * p.q3 * uj;
        }
        for (k, (s, r)) in ro.states.iter().zip(self.refs).enumerate() {
            let (dx, dy) = (s.x - r.position.x, s.y - r.position.y);
            let e = dx * dx + dy * dy - dc2;
            ro.accumulate(k, X, 4.0 * p.q1 * e * dx, g);
            ro.accumulate(k, Y, 4.0 * p.q1 * e * dy, g);
            ro.accumulate(k, V, 2.0 * p.q2 * (s.v - r.speed), g);
        }
    }

    fn constraints(&self, u: &[f64], c: &mut Vec<f64>) {
        let mut states = Vec::with_capacity(self.refs.len());
        self.robot.rollout_raw(&self.start, u, &mut states);
        let (l, f) = (&self.robot.limits, &self.robot.field);
        let ds2 = self.params.safe * self.params.safe;
        for s in &states {
            c.extend_from_slice(&[l.v_min - s.v, s.v - l.v_max]);
        }
        for (s, r) in states.iter().zip(self.refs).skip(1) {
            c.extend_from_slice(&[f.x_min - s.x, s.x - f.x_max, f.y_min - s.y, s.y - f.y_max]);
            c.push(ds2 - (s.x - r.position.x).powi(2) - (s.y - r.position.y).powi(2));
            let q = Vector2::new(s.x, s.y);
            for o in &self.obstacles {
                c.push(-margin(&o.shape, &o.position, &q, self.params.obstacle_clearance));
            }
        }
    }

    fn jacobian(&self, u: &[f64], m: usize) -> DMatrix<f64> {
        let ro = self.robot.rollout_sensitivity(&self.start, u);
        let n = u.len();
        let mut jac = DMatrix::zeros(m, n);
        let mut row = 0;
        let put = |jac: &mut DMatrix<f64>, row: usize, k: usize, wx: f64, wy: f64, wv: f64| {
            if row >= m {
                return;
            }
            for j in 0..2 * (k + 1) {
                jac[(row, j)] = wx * ro.row(k, X)[j] + wy * ro.row(k, Y)[j] + wv * ro.row(k, V)[j];
            }
        };
        for k in 0..ro.states.len() {
            put(&mut jac, row, k, 0.0, 0.0, -1.0);
            put(&mut jac, row + 1, k, 0.0, 0.0, 1.0);
            row += 2;
        }
        for (k, (s, r)) in ro.states.iter().zip(self.refs).enumerate().skip(1) {
            put(&mut jac, row, k, -1.0, 0.0, 0.0);
            put(&mut jac, row + 1, k, 1.0, 0.0, 0.0);
            put(&mut jac, row + 2, k, 0.0, -1.0, 0.0);
            put(&mut jac, row + 3, k, 0.0, 1.0, 0.0);
            put(&mut jac, row + 4, k, -2.0 * (s.x - r.position.x), -2.0 * (s.y - r.position.y), 0.0);
            row += 5;
            let q = Vector2::new(s.x, s.y);
            for o in &self.obstacles {
                let (_, gm) = margin_grad(o, &q, self.params.obstacle_clearance);
                put(&mut jac, row, k, -gm.x, -gm.y, 0.0);
                row += 1;
            }
        }
        jac
    }
}

/// The follower with its warm start.
pub struct FollowPlanner {
    robot: Robot,
    params: FollowParams,
    warm: Warm,
}

impl FollowPlanner {
    pub fn new(robot: Robot, params: FollowParams) -> Self {
        let warm = Warm::new(&robot, params.horizon.max(1));
        Self { robot, params, warm }
    }

    pub fn params(&self) -> &FollowParams {
        &self.params
    }

    pub fn fallbacks(&self) -> u64 {
        self.warm.fallbacks
    }

    /// One MPC step from `state`. `refs` holds the person at `i = 1..=N`
    /// (shorter is padded with its last entry; empty holds still). With
    /// `reach`, the plan's first input passes the safety layer or is
    /// replaced by what does (`follow_safety`).
    pub fn plan(&mut self, state: &RobotState, refs: &[PersonRef], obstacles: &[Obstacle], reach: Option<&Reach>) -> FollowPlan {
        let t0 = Instant::now();
        let h = self.params.horizon.max(1);
        let finite = [state.x, state.y, state.theta, state.v].iter().all(|v| v.is_finite())
            && refs.iter().all(|r| r.position.iter().all(|v| v.is_finite()) && r.speed.is_finite());
        if refs.is_empty() || !finite {
            let plan = self.warm.fallback(&self.robot, state, FallbackReason::NonFinite, t0);
            return FollowPlan { plan, active: Vec::new(), solves: 0, guard: Guard::Safe };
        }
        let refs: Vec<PersonRef> = (0..h).map(|i| refs[i.min(refs.len() - 1)]).collect();
        let start = self.warm.start(&self.robot, state);
        let (lo, hi) = warm::bounds(&self.robot, start.len());
        let mut active: Vec<usize> = Vec::new();
        let mut solves = 0;
        loop {
            let problem = Objective {
                robot: &self.robot,
                start: *state,
                refs: &refs,
                params: &self.params,
                obstacles: active.iter().map(|&o| &obstacles[o]).collect(),
            };
            let r = sqp::solve(&problem, &lo, &hi, &start, &self.params.sqp);
            solves += 1;
            // Which obstacles the solution's (clamped) rollout enters.
            let states = self.robot.rollout(state, &r.inputs);
            let clearance = self.params.obstacle_clearance;
            let entered: Vec<usize> = (0..obstacles.len())
                .filter(|o| !active.contains(o))
                .filter(|&o| {
                    let ob = &obstacles[o];
                    states.iter().skip(1).any(|s| margin(&ob.shape, &ob.position, &Vector2::new(s.x, s.y), clearance) < 0.0)
                })
                .collect();
            let rounds_left = solves <= self.params.activation_rounds;
            if !entered.is_empty() && rounds_left {
                active.extend(entered);
                continue;
            }
            let verdict = if entered.is_empty() { warm::accept(&r) } else { Err(FallbackReason::ConstraintViolation) };
            let (inputs, reason) = match verdict {
                Ok(()) => (r.inputs, None),
                Err(reason) => {
                    let shifted = self.warm.start(&self.robot, state);
                    let ok = shifted.iter().all(|v| v.is_finite());
                    (if ok { shifted } else { self.warm.stop(&self.robot, state) }, Some(reason))
                }
            };
            let g = reach.map_or(Guard::Safe, |reach| {
                let walls = Walls { obstacles, clearance: self.params.obstacle_clearance };
                guard(&self.robot, state, &inputs, reach, walls, self.params.guard_horizon)
            });
            let plan = match (&g, reason) {
                (Guard::Safe, None) => self.warm.solved(&self.robot, state, inputs, r.objective, r.iterations, t0),
                (Guard::Safe, Some(reason)) => self.warm.fallback_with(&self.robot, state, inputs, reason, t0),
                (Guard::Replaced { inputs, clearance }, _) => {
                    let reason = FallbackReason::Evasive { predicted_clearance: *clearance };
                    self.warm.fallback_with(&self.robot, state, self.horizon_of(inputs), reason, t0)
                }
                (Guard::Unavoidable { inputs, clearance }, _) => {
                    let reason = FallbackReason::Unavoidable { predicted_clearance: *clearance };
                    self.warm.fallback_with(&self.robot, state, self.horizon_of(inputs), reason, t0)
                }
            };
            return FollowPlan { plan, active, solves, guard: g };
        }
    }
}

impl FollowPlanner {
    /// A manoeuvre cut or padded (last input held) to the plan's horizon,
    /// the next step's warm start.
    fn horizon_of(&self, inputs: &[f64]) -> Vec<f64> {
        let n = 2 * self.params.horizon.max(1);
        let last = [inputs.get(inputs.len().wrapping_sub(2)).copied().unwrap_or(0.0), inputs.last().copied().unwrap_or(0.0)];
        (0..n).map(|j| inputs.get(j).copied().unwrap_or(last[j % 2])).collect()
    }
}

#[cfg(test)]
#[path = "follow_tests.rs"]
mod tests;
