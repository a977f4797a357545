//! Sequential quadratic programming over an input sequence (single
//! shooting), shared by both planners. Each iteration solves one convex QP
//! with Clarabel: a curvature model of the Lagrangian (differenced from
//! the gradient, or damped BFGS), the state constraints linearised, the
//! input box, and an l-infinity trust region. While the iterate violates a
//! constraint the linearised ones are elastic (slacks with an l1 penalty)
//! so the QP is always feasible; the same l1 penalty forms the merit
//! function that accepts or rejects steps.

use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector};


use super::hessian::{self, bfgs, HessianModel};
use super::problem::Problem;
use super::qp::{self, QpError, Rows};

/// Constraint violation accepted as solver tolerance.
pub const FEASIBILITY_TOL: f64 = 1e-6;

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SqpOptions {
    pub max_iterations: u32,
    /// Converged when the model predicts less merit reduction than
    /// `tolerance * (1 + |f|)` or the step is shorter than `tolerance`.
    pub tolerance: f64,
    /// Also converged when an accepted step lowers the merit by less than
    /// `objective_tolerance * (1 + |f|)`: the MPC re-plans next step, so
    /// digits beyond this buy nothing.
    pub objective_tolerance: f64,
    pub qp_max_iter: u32,
    /// Wall-clock budget; checked between iterations and passed to Clarabel.
    pub time_limit: Option<Duration>,
    pub hessian: HessianModel,
}

impl Default for SqpOptions {
    fn default() -> Self {
        Self { max_iterations: 30, tolerance: 1e-6, objective_tolerance: 1e-5, qp_max_iter: 100, time_limit: None, hessian: HessianModel::Differenced }
    }
}

/// How a solve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum SqpStatus {
    Converged,
    MaxIterations,
    TimeLimit,
    /// A QP subproblem failed; the iterate before it is returned.
    QpFailed(QpError),
    /// The objective, its gradient or a constraint was not finite at the start.
    NonFinite,
}

/// Result of a solve: the best accepted iterate.
#[derive(Clone, Debug)]
pub struct SqpResult {
    pub inputs: Vec<f64>,
    pub objective: f64,
    /// Objective at the (clamped) starting point.
    pub start_objective: f64,
    /// Largest `c_i(u)` at the returned point (<= 0 when feasible).
    pub max_violation: f64,
    pub iterations: u32,
    pub status: SqpStatus,
}

fn violation(c: &[f64]) -> f64 {
    c.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
}

fn l1_violation(c: &[f64]) -> f64 {
    c.iter().map(|v| v.max(0.0)).sum()
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Minimises `problem` over `lower <= u <= upper` from `start`.
pub fn solve(
    problem: &impl Problem,
    lower: &[f64],
    upper: &[f64],
    start: &[f64],
    opts: &SqpOptions,
) -> SqpResult {
    let t0 = Instant::now();
    let n = start.len();
    let mut x: Vec<f64> = (0..n)
        .map(|j| if start[j].is_finite() { start[j] } else { 0.0 }.clamp(lower[j], upper[j]))
        .collect();
    let mut f = problem.objective(&x);
    let mut c = Vec::new();
    problem.constraints(&x, &mut c);
    let m = c.len();
    let mut result = SqpResult {
        inputs: x.clone(),
        objective: f,
        start_objective: f,
        max_violation: violation(&c),
        iterations: 0,
        status: SqpStatus::MaxIterations,
    };
    let mut g = vec![0.0; n];
    problem.gradient(&x, &mut g);
    if !f.is_finite() || !finite(&c) || !finite(&g) {
        result.status = SqpStatus::NonFinite;
        return result;
    }
    let mut jac = problem.jacobian(&x, m);
    let width: Vec<f64> = (0..n).map(|j| (upper[j] - lower[j]).max(1e-9)).collect();
    let mut radius: Vec<f64> = width.iter().map(|w| 0.5 * w).collect();
    let mut b = match opts.hessian {
        HessianModel::Bfgs => DMatrix::<f64>::identity(n, n),
        HessianModel::Differenced => hessian::differenced(problem, &x, &g, &jac, &vec![0.0; m]),
    };
    let mut scaled = false;
    // The l1 penalty only has to exceed the multipliers; a large one makes
    // the merit reject good steps along curved constraints (Maratos). At a
    // solution `g = -J' lambda`, so `|g| / |J|` is the multipliers' scale:
    // starting there saves the iterations spent raising it from far below.
    let jmax = jac.amax();
    let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut rho = if m > 0 && jmax > 0.0 { (gmax / jmax).max(1e-3) } else { 1e-3 };
    let mut c_new = Vec::with_capacity(m);
    let mut g_new = vec![0.0; n];

    for it in 0..opts.max_iterations {
        result.iterations = it + 1;
        let remaining = match opts.time_limit {
            Some(limit) => {
                let used = t0.elapsed();
                if used >= limit {
                    result.status = SqpStatus::TimeLimit;
                    return result;
                }
                (limit - used).as_secs_f64()
            }
            None => f64::INFINITY,
        };
        // Only constraints that could become active inside the trust region.
        let active: Vec<usize> = (0..m)
            .filter(|&i| c[i] + (0..n).map(|j| jac[(i, j)].abs() * radius[j]).sum::<f64>() > -1e-9)
            .collect();
        // From a feasible point the linearisation is feasible (d = 0), so
        // the constraints can be hard: no slacks, a third smaller QP.
        // Elastic slacks only while a constraint is violated.
        let elastic = c.iter().any(|&v| v > 0.0);
        let slacks = if elastic { active.len() } else { 0 };
        let nv = n + slacks;
        let mut q = g.clone();
        q.extend(std::iter::repeat_n(rho, slacks));
        let mut rows = Rows::default();
        for j in 0..n {
            rows.push(&[(j, 1.0)], (upper[j] - x[j]).min(radius[j]));
            rows.push(&[(j, -1.0)], -((lower[j] - x[j]).max(-radius[j])));
        }
        for (k, &i) in active.iter().enumerate() {
            // Structural zeros (later inputs do not move earlier states) stay out of the KKT system.
            let mut e: Vec<(usize, f64)> = (0..n).map(|j| (j, jac[(i, j)])).filter(|e| e.1 != 0.0).collect();
            if elastic {
                e.push((n + k, -1.0));
            }
            rows.push(&e, -c[i]);
            if elastic {
                rows.push(&[(n + k, -1.0)], 0.0);
            }
        }
        let (z, duals) = match qp::solve(&b, &q, rows, opts.qp_max_iter, remaining) {
            Ok(sol) => (sol.z, sol.duals),
            Err(QpError::Status(clarabel::solver::SolverStatus::MaxTime)) => {
                result.status = SqpStatus::TimeLimit;
                return result;
            }
            Err(e) => {
                result.status = SqpStatus::QpFailed(e);
                return result;
            }
        };
        debug_assert_eq!(z.len(), nv);
        let d = DVector::from_column_slice(&z[..n]);
        let slack: f64 = z[n..].iter().map(|t| t.max(0.0)).sum();
        let gd: f64 = (0..n).map(|j| g[j] * d[j]).sum();
        let model = gd + 0.5 * d.dot(&(&b * &d));
        let merit = f + rho * l1_violation(&c);
        let pred = -model + rho * (l1_violation(&c) - slack);
        let step = d.amax();
        if pred <= opts.tolerance * (1.0 + f.abs()) || step <= opts.tolerance {
            result.status = SqpStatus::Converged;
            return result;
        }
        // Multipliers of the linearised constraints (rows after the box).
        let mut lambda = vec![0.0; m];
        for (k, &i) in active.iter().enumerate() {
            let row = if elastic { 2 * n + 2 * k } else { 2 * n + k };
            lambda[i] = duals.get(row).copied().unwrap_or(0.0).max(0.0);
        }
        let x_new: Vec<f64> = (0..n).map(|j| (x[j] + d[j]).clamp(lower[j], upper[j])).collect();
        let f_new = problem.objective(&x_new);
        c_new.clear();
        problem.constraints(&x_new, &mut c_new);
        let merit_new = f_new + rho * l1_violation(&c_new);
        let ratio = if merit_new.is_finite() && finite(&c_new) { (merit - merit_new) / pred } else { -1.0 };
        if ratio > 0.1 {
            problem.gradient(&x_new, &mut g_new);
            if !finite(&g_new) {
                // Stay at the last good point but stop: the model is unusable here.
                result.status = SqpStatus::Converged;
                return result;
            }
            let jac_new = problem.jacobian(&x_new, m);
            // BFGS on the Lagrangian so that constraint curvature is seen.
            let lam = DVector::from_column_slice(&lambda);
            let s = DVector::from_iterator(n, (0..n).map(|j| x_new[j] - x[j]));
            let y = DVector::from_column_slice(&g_new) - DVector::from_column_slice(&g)
                + (jac_new.transpose() - jac.transpose()) * &lam;
            let sy = s.dot(&y);
            match opts.hessian {
                HessianModel::Bfgs => {
                    if !scaled && sy > 1e-12 {
                        // Nocedal-Wright initial scaling of the identity.
                        b = DMatrix::identity(n, n) * (y.dot(&y) / sy).clamp(1e-6, 1e6);
                        scaled = true;
                    }
                    bfgs(&mut b, &s, &y);
                }
                HessianModel::Differenced => b = hessian::differenced(problem, &x_new, &g_new, &jac_new, &lambda),
            }
            let grow = ratio > 0.5;
            for j in 0..n {
                if grow && d[j].abs() >= 0.9 * radius[j] {
                    radius[j] = (2.0 * radius[j]).min(width[j]);
                }
            }
            x = x_new;
            f = f_new;
            std::mem::swap(&mut c, &mut c_new);
            std::mem::swap(&mut g, &mut g_new);
            jac = jac_new;
            if m > 0 {
                // A saturated multiplier (= rho) means the QP preferred to
                // pay the penalty: raise it decisively.
                let top = lam.amax();
                rho = if elastic && top >= 0.99 * rho { 10.0 * rho } else { rho.max(2.0 * top) };
            }
            result.inputs.clone_from(&x);
            result.objective = f;
            result.max_violation = violation(&c);
            if merit - merit_new <= opts.objective_tolerance * (1.0 + f.abs()) && result.max_violation <= FEASIBILITY_TOL {
                result.status = SqpStatus::Converged;
                return result;
            }
        } else {
            for r in radius.iter_mut() {
                *r *= 0.25;
            }
            if radius.iter().zip(&width).all(|(r, w)| *r <= opts.tolerance * w) {
                result.status = SqpStatus::Converged;
                return result;
            }
        }
    }
    result.status = SqpStatus::MaxIterations;
    result
}

#[cfg(test)]
#[path = "sqp_tests.rs"]
mod tests;
