//! What the SQP solves: a problem over an input sequence in a box, with
//! its derivatives, by central differences unless the problem knows
//! better (the differences are also the reference its analytic
//! derivatives are tested against).

use nalgebra::{DMatrix, DVector};


/// A problem over `u` in a box: objective `f(u)` and constraints `c(u) <= 0`.
pub trait Problem {
    fn objective(&self, u: &[f64]) -> f64;
    /// Appends `c(u)`; the length must not depend on `u`.
    fn constraints(&self, u: &[f64], c: &mut Vec<f64>);
    /// Central finite differences unless a problem knows better.
    fn gradient(&self, u: &[f64], g: &mut [f64]) {
        fd_gradient(self, u, g);
    }
    /// Jacobian (m x n) of `constraints`; central differences unless a
    /// problem knows better.
    fn jacobian(&self, u: &[f64], m: usize) -> DMatrix<f64> {
        fd_jacobian(self, u, m)
    }
    /// `g = grad f + J' lambda`, the gradient of the Lagrangian.
    fn lagrangian_gradient(&self, u: &[f64], lambda: &[f64], g: &mut [f64]) {
        self.gradient(u, g);
        if lambda.iter().any(|&l| l != 0.0) {
            let jl = self.jacobian(u, lambda.len()).transpose() * DVector::from_column_slice(lambda);
            for (gj, v) in g.iter_mut().zip(jl.iter()) {
                *gj += v;
            }
        }
    }
}

/// Central-difference gradient of the objective (also the reference the
/// analytic gradients are tested against).
pub fn fd_gradient<P: Problem + ?Sized>(p: &P, u: &[f64], g: &mut [f64]) {
    let mut x = u.to_vec();
    for j in 0..u.len() {
        let h = 1e-6 * (1.0 + u[j].abs());
        x[j] = u[j] + h;
        let fp = p.objective(&x);
        x[j] = u[j] - h;
        let fm = p.objective(&x);
        x[j] = u[j];
        g[j] = (fp - fm) / (2.0 * h);
    }
}

/// Central-difference Jacobian of the constraints (m x n).
pub fn fd_jacobian<P: Problem + ?Sized>(p: &P, u: &[f64], m: usize) -> DMatrix<f64> {
    let n = u.len();
    let mut jac = DMatrix::zeros(m, n);
    let (mut cp, mut cm) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let mut x = u.to_vec();
    for j in 0..n {
        let h = 1e-6 * (1.0 + u[j].abs());
        x[j] = u[j] + h;
        cp.clear();
        p.constraints(&x, &mut cp);
        x[j] = u[j] - h;
        cm.clear();
        p.constraints(&x, &mut cm);
        x[j] = u[j];
        for i in 0..m.min(cp.len()).min(cm.len()) {
            jac[(i, j)] = (cp[i] - cm[i]) / (2.0 * h);
        }
    }
    jac
}
