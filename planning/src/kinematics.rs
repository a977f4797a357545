//! Robot motion models of section 2.3.1: the unicycle with acceleration
//! (Eq. 2.12) and the simple unicycle (Eq. 2.13), forward Euler with `dt`.

use std::f64::consts::FRAC_PI_4;

/// Which of the two unicycle models a robot follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Eq. 2.12: state (x, y, theta, v), input `[omega, a]`.
    Unicycle,
    /// Eq. 2.13: state (x, y, theta), input `[v, omega]`.
    SimpleUnicycle,
}

/// Bounds on inputs and speed (section 4.2.4 defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub v_min: f64,
    pub v_max: f64,
    pub a_min: f64,
    pub a_max: f64,
    pub omega_max: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { v_min: 0.0, v_max: 3.0, a_min: -3.0, a_max: 1.0, omega_max: FRAC_PI_4 }
    }
}

/// The rectangle robots live in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
}

impl Field {
    /// Clamps a position into the field.
    pub fn clamp(&self, x: f64, y: f64) -> (f64, f64) {
        (x.clamp(self.x_min, self.x_max), y.clamp(self.y_min, self.y_max))
    }
}

/// Pose plus speed. For the simple unicycle `v` is the last commanded speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
}

/// One robot: its model, bounds, step length and field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    pub model: Model,
    pub limits: Limits,
    pub dt: f64,
    pub field: Field,
}

impl Robot {
    /// Lower and upper bounds of one input vector, in the model's input order.
    pub fn input_bounds(&self) -> ([f64; 2], [f64; 2]) {
        let l = &self.limits;
        match self.model {
            Model::Unicycle => ([-l.omega_max, l.a_min], [l.omega_max, l.a_max]),
            Model::SimpleUnicycle => ([l.v_min, -l.omega_max], [l.v_max, l.omega_max]),
        }
    }

    /// The input clamped to its box. A non-finite component becomes the
    /// value that stops the robot turning or accelerating (0 clamped).
    pub fn clamp_input(&self, _s: &RobotState, u: [f64; 2]) -> [f64; 2] {
        let (lo, hi) = self.input_bounds();
        let mut out = [0.0; 2];
        for k in 0..2 {
            let v = if u[k].is_finite() { u[k] } else { 0.0 };
            out[k] = v.clamp(lo[k], hi[k]);
        }
        out
    }

    /// The plain Euler step without any clamping: what the planners
    /// optimise over, so that its constraints are smooth functions.
    pub fn step_raw(&self, s: &RobotState, u: [f64; 2]) -> RobotState {
        let dt = self.dt;
        match self.model {
            Model::Unicycle => RobotState {
                x: s.x + s.v * s.theta.cos() * dt,
                y: s.y + s.v * s.theta.sin() * dt,
                theta: s.theta + u[0] * dt,
                v: s.v + u[1] * dt,
            },
            Model::SimpleUnicycle => RobotState {
                x: s.x + u[0] * s.theta.cos() * dt,
                y: s.y + u[0] * s.theta.sin() * dt,
                theta: s.theta + u[1] * dt,
                v: u[0],
            },
        }
    }

    /// The step the world applies: inputs clamped, speed clamped, position
    /// kept in the field. Equal to `step_raw` whenever the plan is feasible.
    pub fn step(&self, s: &RobotState, u: [f64; 2]) -> RobotState {
        let u = self.clamp_input(s, u);
        let mut n = self.step_raw(s, u);
        n.v = n.v.clamp(self.limits.v_min, self.limits.v_max);
        (n.x, n.y) = self.field.clamp(n.x, n.y);
        n
    }

    /// States k+1..k+H under `inputs` (flattened pairs) using `step`.
    pub fn rollout(&self, s: &RobotState, inputs: &[f64]) -> Vec<RobotState> {
        let mut out = Vec::with_capacity(inputs.len() / 2);
        let mut cur = *s;
        for u in inputs.chunks_exact(2) {
            cur = self.step(&cur, [u[0], u[1]]);
            out.push(cur);
        }
        out
    }

    /// Like `rollout` but unclamped.
    pub fn rollout_raw(&self, s: &RobotState, inputs: &[f64], out: &mut Vec<RobotState>) {
        out.clear();
        let mut cur = *s;
        for u in inputs.chunks_exact(2) {
            cur = self.step_raw(&cur, [u[0], u[1]]);
            out.push(cur);
        }
    }

    /// Inequality constraints `c <= 0` on the raw rollout: field bounds on
    /// every position, and for the unicycle the speed bounds.
    pub fn state_constraints(&self, states: &[RobotState], c: &mut Vec<f64>) {
        let f = &self.field;
        for s in states {
            c.extend_from_slice(&[f.x_min - s.x, s.x - f.x_max, f.y_min - s.y, s.y - f.y_max]);
            if self.model == Model::Unicycle {
                c.extend_from_slice(&[self.limits.v_min - s.v, s.v - self.limits.v_max]);
            }
        }
    }

    /// Inputs that stop the robot as fast as the bounds allow.
    pub fn stop_input(&self, s: &RobotState) -> [f64; 2] {
        match self.model {
            Model::Unicycle => self.clamp_input(s, [0.0, -s.v / self.dt]),
            Model::SimpleUnicycle => self.clamp_input(s, [0.0, 0.0]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(model: Model) -> Robot {
        Robot {
            model,
            limits: Limits::default(),
            dt: 0.5,
            field: Field { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0 },
        }
    }

    #[test]
    fn unicycle_step_is_euler_and_clamps() {
        let r = robot(Model::Unicycle);
        let s = RobotState { x: 1.0, y: 1.0, theta: 0.0, v: 2.0 };
        let n = r.step(&s, [0.1, 0.5]);
        assert!((n.x - 2.0).abs() < 1e-12 && (n.theta - 0.05).abs() < 1e-12 && (n.v - 2.25).abs() < 1e-12);
        let n = r.step(&RobotState { v: 2.9, ..s }, [10.0, 10.0]);
        assert_eq!(n.v, 3.0);
        assert!((n.theta - FRAC_PI_4 * 0.5).abs() < 1e-12);
        let n = r.step(&RobotState { x: 9.5, v: 3.0, ..s }, [0.0, 0.0]);
        assert_eq!(n.x, 10.0, "robots never leave the field");
        let n = r.step(&s, [f64::NAN, f64::INFINITY]);
        assert!(n.x.is_finite() && n.theta == 0.0 && n.v == 2.0);
    }

    #[test]
    fn simple_unicycle_uses_speed_input() {
        let r = robot(Model::SimpleUnicycle);
        let s = RobotState { x: 1.0, y: 1.0, theta: std::f64::consts::FRAC_PI_2, v: 0.0 };
        let n = r.step(&s, [2.0, -5.0]);
        assert!((n.y - 2.0).abs() < 1e-12 && (n.x - 1.0).abs() < 1e-12);
        assert!((n.theta - (s.theta - FRAC_PI_4 * 0.5)).abs() < 1e-12);
        assert_eq!(r.clamp_input(&s, [-1.0, 0.0]), [0.0, 0.0]);
    }
}
