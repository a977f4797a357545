//! The safety layer over Planner B. The MPC keeps the safe distance only
//! over its own horizon and only from obstacles moving as it predicts; a
//! robot that sits still facing an obstacle that comes at it finds every
//! plan infeasible once the obstacle enters that horizon, too late to turn
//! and get away. So a plan's first input is applied only if, after it, an
//! evasive manoeuvre exists that keeps the robot outside the safe distance
//! of every obstacle over a longer horizon (long enough to turn around).
//! If not, the robot takes the manoeuvre that keeps the largest clearance
//! instead; if even that one breaks the safe distance under the
//! prediction, the breach is unavoidable as far as the robot can tell, and
//! the plan says so with the clearance it expects.
//!
//! Obstacles are predicted with constant acceleration, estimated from the
//! last three positions: the MPC's constant velocity (Eq. 4.11b) drifts a
//! metre in four seconds off an obstacle that circles, more than enough to
//! call a manoeuvre safe that is not.

use std::f64::consts::{PI, TAU};

use nalgebra::Vector2;

use super::barrier::{clearance, Obstacle};
use super::kinematics::{Model, Robot, RobotState};

/// Compass directions an evasive manoeuvre may turn to.
const HEADINGS: usize = 16;

/// An obstacle as the safety layer predicts it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moving {
    pub obstacle: Obstacle,
    /// Estimated from the last three positions; zero when unknown.
    pub acceleration: Vector2<f64>,
}

impl Moving {
    /// Centre `t` seconds ahead. `obstacle.velocity` is the backward
    /// difference of the last two positions, the velocity half a step ago
    /// (Eq. 4.11a); half a step of acceleration brings it to now.
    pub fn at(&self, t: f64, dt: f64) -> Vector2<f64> {
        let a = self.acceleration;
        let v = self.obstacle.velocity + a * (0.5 * dt);
        self.obstacle.position + v * t + a * (0.5 * t * t)
    }
}

/// What the layer decided for one step.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// The plan's first input leaves an escape: apply the plan.
    Safe,
    /// Apply `inputs` (a manoeuvre over the safety horizon) instead: it
    /// keeps `clearance` (predicted, metres from the nearest boundary).
    Evasive { inputs: Vec<f64>, clearance: f64 },
    /// No manoeuvre keeps the safe distance under the prediction; `inputs`
    /// keeps the most, `clearance`.
    Unavoidable { inputs: Vec<f64>, clearance: f64 },
}

/// The layer's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Safety {
    pub safe_distance: f64,
    /// Steps looked ahead.
    pub horizon: usize,
}

impl Safety {
    /// A horizon of the steps a half turn takes at the full turn rate, plus
    /// two to drive off.
    pub fn for_robot(robot: &Robot, safe_distance: f64) -> Safety {
        let turn = robot.limits.omega_max * robot.dt;
        let half_turn = if turn > 0.0 { (PI / turn).ceil() as usize } else { 0 };
        Safety { safe_distance, horizon: half_turn.clamp(1, 40) + 2 }
    }

    /// Checks the plan's `first` input from `state`, and finds a manoeuvre
    /// if it fails.
    pub fn check(&self, robot: &Robot, state: &RobotState, first: [f64; 2], obstacles: &[Moving]) -> Verdict {
        if obstacles.is_empty() || self.value(robot, state, first, obstacles).0 >= self.safe_distance {
            return Verdict::Safe;
        }
        let candidates = manoeuvres(robot, state, self.horizon).into_iter().map(|m| {
            let first = [m[0], m[1]];
            let (value, escape) = self.value(robot, state, first, obstacles);
            let mut inputs = first.to_vec();
            inputs.extend_from_slice(&escape[..escape.len().min(2 * (self.horizon - 1))]);
            (value, inputs)
        });
        match best(candidates) {
            Some((clearance, inputs)) if clearance >= self.safe_distance => Verdict::Evasive { inputs, clearance },
            Some((clearance, inputs)) => Verdict::Unavoidable { inputs, clearance },
            None => Verdict::Safe,
        }
    }

    /// The clearance the robot can keep if it applies `first` now and then
    /// its best manoeuvre, and that manoeuvre's inputs.
    fn value(&self, robot: &Robot, state: &RobotState, first: [f64; 2], obstacles: &[Moving]) -> (f64, Vec<f64>) {
        let next = robot.step(state, first);
        let now = nearest(robot, &next, 1, obstacles);
        let rest = self.horizon.saturating_sub(1);
        let escapes = manoeuvres(robot, &next, rest).into_iter().map(|m| (path_clearance(robot, &next, 1, &m, obstacles), m));
        match best(escapes) {
            Some((c, m)) => (now.min(c), m),
            None => (now, Vec::new()),
        }
    }
}

/// The candidate of largest clearance; ties keep the first (manoeuvres
/// come in a fixed order, so the choice is deterministic).
fn best(candidates: impl Iterator<Item = (f64, Vec<f64>)>) -> Option<(f64, Vec<f64>)> {
    candidates.fold(None, |best, c| match best {
        Some(b) if !(c.0 > b.0) => Some(b),
        _ => Some(c),
    })
}

/// The smallest clearance from the robot at `state`, `step` steps from
/// now, to the predicted obstacles.
fn nearest(robot: &Robot, state: &RobotState, step: usize, obstacles: &[Moving]) -> f64 {
    let t = step as f64 * robot.dt;
    let p = Vector2::new(state.x, state.y);
    obstacles.iter().map(|o| clearance(&o.obstacle.shape, &o.at(t, robot.dt), &p)).fold(f64::INFINITY, f64::min)
}

/// The smallest clearance along `inputs` applied from `state`, which is
/// `step` steps from now.
fn path_clearance(robot: &Robot, state: &RobotState, step: usize, inputs: &[f64], obstacles: &[Moving]) -> f64 {
    let mut s = *state;
    let mut worst = f64::INFINITY;
    for (k, u) in inputs.chunks_exact(2).enumerate() {
        s = robot.step(&s, [u[0], u[1]]);
        worst = worst.min(nearest(robot, &s, step + k + 1, obstacles));
    }
    worst
}

/// The evasive manoeuvres from `state` over `steps` steps: turn towards
/// one of [`HEADINGS`] compass directions at the full rate while driving
/// at none, half or all of the top speed (accelerating towards it, for
/// the unicycle), and braking to a stop in place; a robot that may
/// reverse (`v_min < 0`) also backs off at half and all of its reverse
/// speed, holding its heading or turning. Each is a feedback law of the
/// state, so the manoeuvre taken from the next state continues this one.
pub(crate) fn manoeuvres(robot: &Robot, state: &RobotState, steps: usize) -> Vec<Vec<f64>> {
    let (v_min, v_max) = (robot.limits.v_min, robot.limits.v_max);
    let mut out = vec![drive(robot, state, steps, None, 0.0)];
    for h in 0..HEADINGS {
        let heading = TAU * h as f64 / HEADINGS as f64;
        for speed in [0.0, 0.5 * v_max, v_max] {
            out.push(drive(robot, state, steps, Some(heading), speed));
        }
    }
    if v_min < 0.0 && robot.model == Model::Unicycle {
        for speed in [v_min, 0.5 * v_min] {
            out.push(drive(robot, state, steps, None, speed));
            for h in 0..HEADINGS {
                out.push(drive(robot, state, steps, Some(TAU * h as f64 / HEADINGS as f64), speed));
            }
        }
    }
    out
}

/// Inputs that turn towards `heading` (or keep the heading) and hold
/// `speed`.
fn drive(robot: &Robot, state: &RobotState, steps: usize, heading: Option<f64>, speed: f64) -> Vec<f64> {
    let (lo, hi) = robot.input_bounds();
    let omega_max = robot.limits.omega_max;
    let mut s = *state;
    let mut out = Vec::with_capacity(2 * steps);
    for _ in 0..steps {
        let turn = heading.map_or(0.0, |h| estimation::sensor::wrap_angle(h - s.theta));
        let omega = (turn / robot.dt).clamp(-omega_max, omega_max);
        let u = match robot.model {
            Model::SimpleUnicycle => [speed.clamp(lo[0], hi[0]), omega.clamp(lo[1], hi[1])],
            Model::Unicycle => [omega.clamp(lo[0], hi[0]), ((speed - s.v) / robot.dt).clamp(lo[1], hi[1])],
        };
        s = robot.step(&s, u);
        out.extend_from_slice(&u);
    }
    out
}

#[cfg(test)]
#[path = "safety_tests.rs"]
mod tests;
