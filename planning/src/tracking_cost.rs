//! The objective of Planner A (Eq. 4.4) for one of the two sequential
//! steps, with its exact gradient: forward through the rollout and the
//! covariance recursion, then an adjoint sweep back through the recursion
//! gives d cost / d gamma_i, chained to the inputs by the rollout
//! sensitivities.

use nalgebra::{DMatrix, Matrix2, Vector2};

use super::fov::Smooth;
use super::kalman::{Kf, KfModel};
use super::kinematics::{Robot, RobotState};
use super::rollout::{Rollout, THETA, X, Y};
use super::problem::Problem;
use super::sqp::SqpOptions;

/// Weights and shape parameters of Planner A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingParams {
    pub horizon: usize,
    pub w1: f64,
    pub w2: f64,
    pub alpha1: f64,
    pub alpha2: f64,
    pub range: f64,
    pub half_angle: f64,
    /// The w2 term measures the target's distance to the point this far
    /// ahead of the robot (the middle of the sector) rather than to the
    /// robot itself. With 0 it is Eq. 4.4 literally, whose optimum sits on
    /// top of the estimate where any estimation error puts the target
    /// behind the sensor; a point ahead gives a stand-off that keeps it
    /// in the sector.
    pub lookahead: f64,
    /// Options of each of the two sequential solves.
    pub sqp: SqpOptions,
    /// Iteration cap of the first solve (at most `sqp.max_iterations`):
    /// it only supplies the reference bearings of the second.
    pub first_iterations: u32,
}

impl Default for TrackingParams {
    fn default() -> Self {
        Self {
            horizon: 10,
            w1: 1.0,
            w2: 0.02,
            alpha1: 0.05,
            alpha2: 10.0,
            range: 5.0,
            half_angle: std::f64::consts::FRAC_PI_6,
            lookahead: 2.5,
            sqp: SqpOptions::default(),
            first_iterations: 3,
        }
    }
}

/// Eq. 4.4 for one of the two sequential steps.
pub struct Objective<'a> {
    pub robot: &'a Robot,
    pub start: RobotState,
    pub kf: &'a Kf,
    pub model: &'a KfModel,
    pub params: &'a TrackingParams,
    /// `None`: first step (range factor only); `Some`: bearings per step.
    pub bearings: Option<&'a [f64]>,
}

/// What the adjoint sweep needs of one step of the recursion.
struct StepTape {
    /// `K C` of the update (none when the innovation covariance is singular).
    l: Option<Matrix2<f64>>,
    /// `K C P^-`: minus the derivative of the posterior by gamma.
    m: Matrix2<f64>,
    gamma: f64,
    dgamma_pos: Vector2<f64>,
    dgamma_theta: f64,
}

impl Objective<'_> {
    fn smooth(&self) -> Smooth {
        Smooth { alpha1: self.params.alpha1, alpha2: self.params.alpha2, half_angle: self.params.half_angle }
    }

    /// Arrival weight at step `i` and its derivatives by position and heading.
    fn gamma(&self, w: &Smooth, i: usize, s: &RobotState, mean: Vector2<f64>) -> (f64, Vector2<f64>, f64) {
        let pos = Vector2::new(s.x, s.y);
        let (r, dr) = w.range_factor_grad(pos, mean);
        match self.bearings {
            None => (r, dr, 0.0),
            Some(b) => {
                let (a, da) = w.angle_factor_grad(s.theta, b[i]);
                (r * a, dr * a, r * da)
            }
        }
    }

    /// The gradient given the rollout and its sensitivities.
    fn gradient_on(&self, ro: &Rollout, g: &mut [f64]) {
        let w = self.smooth();
        let (w1, w2, la) = (self.params.w1, self.params.w2, self.params.lookahead);
        let m = self.model;
        let h = ro.states.len();
        let mut tape = Vec::with_capacity(h);
        // Direct derivatives by (x, y, theta) of each state.
        let mut dstate = vec![[0.0; 3]; h];
        let (mut mean, mut p) = (self.kf.mean, self.kf.cov);
        for (i, s) in ro.states.iter().enumerate() {
            mean = m.a * mean + m.bu;
            let pm = m.predict_cov(&p);
            let (gamma, dgamma_pos, dgamma_theta) = self.gamma(&w, i, s, mean);
            let (l, mm) = match m.gain(&pm) {
                Some(k) => (Some(k * m.c), k * m.c * pm),
                None => (None, Matrix2::zeros()),
            };
            p = pm - mm * gamma;
            let (sin, cos) = s.theta.sin_cos();
            let e = mean - (Vector2::new(s.x, s.y) + Vector2::new(cos, sin) * la);
            dstate[i] = [-2.0 * w2 * e.x, -2.0 * w2 * e.y, -2.0 * w2 * la * (e.y * cos - e.x * sin)];
            tape.push(StepTape { l, m: mm, gamma, dgamma_pos, dgamma_theta });
        }
        // Adjoint of P_i (the posterior), swept backwards.
        let mut pm_bar = Matrix2::zeros();
        for i in (0..h).rev() {
            let t = &tape[i];
            let p_bar = Matrix2::identity() * w1 + m.a.transpose() * pm_bar * m.a;
            let dgamma = -p_bar.component_mul(&t.m).sum();
            pm_bar = match t.l {
                Some(l) => p_bar - (p_bar * l + l.transpose() * p_bar - l.transpose() * p_bar * l) * t.gamma,
                None => p_bar,
            };
            dstate[i][0] += dgamma * t.dgamma_pos.x;
            dstate[i][1] += dgamma * t.dgamma_pos.y;
            dstate[i][2] += dgamma * t.dgamma_theta;
        }
        g.iter_mut().for_each(|v| *v = 0.0);
        for (i, d) in dstate.iter().enumerate() {
            ro.accumulate(i, X, d[0], g);
            ro.accumulate(i, Y, d[1], g);
            ro.accumulate(i, THETA, d[2], g);
        }
    }
}

impl Problem for Objective<'_> {
    fn objective(&self, u: &[f64]) -> f64 {
        let w = self.smooth();
        let (mut s, mut mean, mut p) = (self.start, self.kf.mean, self.kf.cov);
        let mut cost = 0.0;
        for (i, ui) in u.chunks_exact(2).enumerate() {
            s = self.robot.step_raw(&s, [ui[0], ui[1]]);
            let pos = Vector2::new(s.x, s.y);
            mean = self.model.a * mean + self.model.bu;
            p = self.model.predict_cov(&p);
            let gamma = match self.bearings {
                None => w.range_factor(pos, mean),
                Some(b) => w.full(pos, s.theta, mean, b[i]),
            };
            p = self.model.update_cov(&p, gamma);
            let aim = pos + Vector2::new(s.theta.cos(), s.theta.sin()) * self.params.lookahead;
            cost += self.params.w1 * p.trace() + self.params.w2 * (mean - aim).norm_squared();
        }
        cost
    }

    fn gradient(&self, u: &[f64], g: &mut [f64]) {
        self.gradient_on(&self.robot.rollout_sensitivity(&self.start, u), g);
    }

    fn lagrangian_gradient(&self, u: &[f64], lambda: &[f64], g: &mut [f64]) {
        let ro = self.robot.rollout_sensitivity(&self.start, u);
        self.gradient_on(&ro, g);
        self.robot.add_constraint_adjoint(&ro, lambda, g);
    }

    fn constraints(&self, u: &[f64], c: &mut Vec<f64>) {
        let mut states = Vec::with_capacity(u.len() / 2);
        self.robot.rollout_raw(&self.start, u, &mut states);
        self.robot.state_constraints(&states, c);
    }

    fn jacobian(&self, u: &[f64], _m: usize) -> DMatrix<f64> {
        self.robot.state_constraint_jacobian(&self.robot.rollout_sensitivity(&self.start, u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Field, Limits, Model};
    use crate::problem::fd_gradient;

    /// The analytic gradient against central differences of the objective,
    /// for both steps, with a non-trivial A, R and C so every term of the
    /// adjoint is exercised.
    #[test]
    fn gradient_matches_finite_differences() {
        let robot = Robot { model: Model::Unicycle, limits: Limits::default(), dt: 0.5, field: Field { x_min: 0.0, x_max: 50.0, y_min: 0.0, y_max: 50.0 } };
        let model = KfModel {
            a: Matrix2::new(1.0, 0.1, -0.05, 0.98),
            bu: Vector2::new(0.1, -0.2),
            q: Matrix2::new(0.02, 0.005, 0.005, 0.01),
            c: Matrix2::new(1.0, 0.2, 0.0, 0.9),
            r: Matrix2::new(1.0, 0.3, 0.3, 0.6),
        };
        let kf = Kf { mean: Vector2::new(24.0, 22.0), cov: Matrix2::new(4.0, 1.0, 1.0, 3.0) };
        let params = TrackingParams::default();
        let start = RobotState { x: 20.0, y: 20.0, theta: 0.4, v: 1.5 };
        let u: Vec<f64> = (0..2 * params.horizon).map(|j| 0.6 * ((j as f64) * 1.7).sin()).collect();
        let bearings: Vec<f64> = (0..params.horizon).map(|i| 0.3 + 0.1 * i as f64).collect();
        for b in [None, Some(&bearings[..])] {
            let obj = Objective { robot: &robot, start, kf: &kf, model: &model, params: &params, bearings: b };
            let (mut ga, mut gf) = (vec![0.0; u.len()], vec![0.0; u.len()]);
            obj.gradient(&u, &mut ga);
            fd_gradient(&obj, &u, &mut gf);
            let scale = gf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 1e-3, "the test point has a real gradient");
            for j in 0..u.len() {
                assert!((ga[j] - gf[j]).abs() < 1e-6 * (1.0 + scale), "bearings {}: input {j}: {} vs {}", b.is_some(), ga[j], gf[j]);
            }
        }
    }
}
