//! The raw rollout together with its Jacobian with respect to the whole
//! input sequence (forward sensitivities of the Euler steps), and the
//! Jacobian of the state constraints built from it. Both planners chain
//! their analytic gradients through this instead of differencing.

use nalgebra::DMatrix;

use super::kinematics::{Model, Robot, RobotState};

/// Component and sign of each state constraint of one step, in the order
/// of `state_constraints`.
const ROWS: [(usize, f64); 6] = [(X, -1.0), (X, 1.0), (Y, -1.0), (Y, 1.0), (V, -1.0), (V, 1.0)];

/// State components in the order of the sensitivity rows.
pub const X: usize = 0;
pub const Y: usize = 1;
pub const THETA: usize = 2;
pub const V: usize = 3;

/// States k+1..k+H and `d state_k / d u`, one row of length `2H` per
/// state component.
pub struct Rollout {
    pub states: Vec<RobotState>,
    /// Row `4 k + c` holds the derivative of component `c` of state `k`.
    pub jac: Vec<f64>,
    pub n: usize,
}

impl Rollout {
    /// Derivative row of component `c` of state `k`.
    pub fn row(&self, k: usize, c: usize) -> &[f64] {
        let i = (4 * k + c) * self.n;
        &self.jac[i..i + self.n]
    }

    /// Adds `w * d state_k[c] / du` to `g`.
    pub fn accumulate(&self, k: usize, c: usize, w: f64, g: &mut [f64]) {
        if w != 0.0 {
            for (gj, dj) in g.iter_mut().zip(self.row(k, c)) {
                *gj += w * dj;
            }
        }
    }
}

impl Robot {
    /// `rollout_raw` and its input Jacobian. Only inputs 0..=k move state
    /// k, so the recursion touches the first `2 (k + 1)` columns only.
    pub fn rollout_sensitivity(&self, s: &RobotState, inputs: &[f64]) -> Rollout {
        let h = inputs.len() / 2;
        let n = inputs.len();
        let dt = self.dt;
        let mut states = Vec::with_capacity(h);
        let mut jac = vec![0.0; 4 * h * n];
        let mut cur = *s;
        for k in 0..h {
            let u = [inputs[2 * k], inputs[2 * k + 1]];
            let next = self.step_raw(&cur, u);
            let (sin, cos) = cur.theta.sin_cos();
            let (prev, row) = jac.split_at_mut(4 * k * n);
            let row = &mut row[..4 * n];
            if k > 0 {
                let p = &prev[4 * (k - 1) * n..];
                let (px, py, pt, pv) = (&p[..n], &p[n..2 * n], &p[2 * n..3 * n], &p[3 * n..4 * n]);
                // Columns beyond 2k are zero in the previous rows.
                for j in 0..2 * k {
                    match self.model {
                        Model::Unicycle => {
                            row[j] = px[j] + dt * (cos * pv[j] - cur.v * sin * pt[j]);
                            row[n + j] = py[j] + dt * (sin * pv[j] + cur.v * cos * pt[j]);
                            row[2 * n + j] = pt[j];
                            row[3 * n + j] = pv[j];
                        }
                        Model::SimpleUnicycle => {
                            row[j] = px[j] - dt * u[0] * sin * pt[j];
                            row[n + j] = py[j] + dt * u[0] * cos * pt[j];
                            row[2 * n + j] = pt[j];
                        }
                    }
                }
            }
            let (a, b) = (2 * k, 2 * k + 1);
            match self.model {
                Model::Unicycle => {
                    row[2 * n + a] = dt;
                    row[3 * n + b] = dt;
                }
                Model::SimpleUnicycle => {
                    row[a] = dt * cos;
                    row[n + a] = dt * sin;
                    row[2 * n + b] = dt;
                    row[3 * n + a] = 1.0;
                }
            }
            states.push(next);
            cur = next;
        }
        Rollout { states, jac, n }
    }

    /// Adds `J' lambda` of `state_constraints` on this rollout to `g`
    /// without forming `J`.
    pub fn add_constraint_adjoint(&self, r: &Rollout, lambda: &[f64], g: &mut [f64]) {
        let per = if self.model == Model::Unicycle { 6 } else { 4 };
        for k in 0..r.states.len() {
            for (i, &(c, sign)) in ROWS[..per].iter().enumerate() {
                if let Some(&l) = lambda.get(per * k + i) {
                    r.accumulate(k, c, sign * l, g);
                }
            }
        }
    }

    /// Jacobian (m x n) of `state_constraints` on this rollout: each
    /// constraint is plus or minus one state component.
    pub fn state_constraint_jacobian(&self, r: &Rollout) -> DMatrix<f64> {
        let per = if self.model == Model::Unicycle { 6 } else { 4 };
        let mut jac = DMatrix::zeros(per * r.states.len(), r.n);
        for k in 0..r.states.len() {
            for (i, &(c, sign)) in ROWS[..per].iter().enumerate() {
                // Inputs after step k do not move state k.
                for (j, d) in r.row(k, c)[..2 * (k + 1)].iter().enumerate() {
                    jac[(per * k + i, j)] = sign * d;
                }
            }
        }
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Field, Limits};

    fn robot(model: Model) -> Robot {
        Robot { model, limits: Limits::default(), dt: 0.5, field: Field { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0 } }
    }

    /// Every sensitivity row and the constraint Jacobian against central
    /// differences of the plain rollout, for both models.
    #[test]
    fn sensitivities_match_finite_differences() {
        let inputs = [0.3, -0.5, -0.7, 0.9, 0.1, 0.4, 0.6, -1.2];
        let s = RobotState { x: 3.0, y: 4.0, theta: 0.8, v: 1.3 };
        for model in [Model::Unicycle, Model::SimpleUnicycle] {
            let r = robot(model);
            let ro = r.rollout_sensitivity(&s, &inputs);
            let mut raw = Vec::new();
            r.rollout_raw(&s, &inputs, &mut raw);
            assert_eq!(raw, ro.states);
            let cj = r.state_constraint_jacobian(&ro);
            for j in 0..inputs.len() {
                let h = 1e-6;
                let (mut up, mut dn) = (inputs, inputs);
                up[j] += h;
                dn[j] -= h;
                let (mut a, mut b) = (Vec::new(), Vec::new());
                r.rollout_raw(&s, &up, &mut a);
                r.rollout_raw(&s, &dn, &mut b);
                for k in 0..a.len() {
                    let fd = [a[k].x - b[k].x, a[k].y - b[k].y, a[k].theta - b[k].theta, a[k].v - b[k].v].map(|d| d / (2.0 * h));
                    for c in 0..4 {
                        assert!((ro.row(k, c)[j] - fd[c]).abs() < 1e-7, "{model:?} state {k} comp {c} input {j}");
                    }
                }
                let lambda: Vec<f64> = (0..cj.nrows()).map(|i| 0.1 * i as f64 - 0.7).collect();
                let mut jl = vec![0.0; inputs.len()];
                r.add_constraint_adjoint(&ro, &lambda, &mut jl);
                let want = cj.transpose() * nalgebra::DVector::from_column_slice(&lambda);
                assert!((jl[j] - want[j]).abs() < 1e-12, "{model:?} adjoint input {j}");
                let (mut ca, mut cb) = (Vec::new(), Vec::new());
                r.state_constraints(&a, &mut ca);
                r.state_constraints(&b, &mut cb);
                for i in 0..ca.len() {
                    assert!((cj[(i, j)] - (ca[i] - cb[i]) / (2.0 * h)).abs() < 1e-7, "{model:?} row {i} input {j}");
                }
            }
        }
    }
}
