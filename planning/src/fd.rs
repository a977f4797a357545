//! Central differences: the default derivatives of a `Problem`, and the
//! reference its analytic derivatives are tested against.

use nalgebra::DMatrix;

use super::sqp::Problem;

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
