//! The SQP's curvature models: damped BFGS updates, or the Hessian of the
//! Lagrangian by forward differences of its gradient (cheap once the
//! gradient is analytic), made positive definite for the convex QP.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::problem::Problem;

/// Which curvature model the SQP uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HessianModel {
    /// Damped BFGS from the identity: no extra evaluations, but it needs
    /// about as many iterations as there are inputs to learn the curvature.
    Bfgs,
    /// Differenced Lagrangian gradient (`n` extra gradient and Jacobian
    /// evaluations per accepted step): Newton steps from the first iteration.
    Differenced,
}

/// Powell-damped BFGS update, keeping `b` positive definite.
pub fn bfgs(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    let sy = s.dot(y);
    if sbs <= 1e-16 || !sbs.is_finite() || !sy.is_finite() {
        return;
    }
    let theta = if sy >= 0.2 * sbs { 1.0 } else { 0.8 * sbs / (sbs - sy) };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if sr <= 1e-16 {
        return;
    }
    *b += &r * r.transpose() / sr - &bs * bs.transpose() / sbs;
}

/// `g + J' lambda`.
fn lagrangian_gradient(g: &[f64], jac: &DMatrix<f64>, lambda: &[f64]) -> DVector<f64> {
    let mut out = DVector::from_column_slice(g);
    if lambda.iter().any(|&l| l != 0.0) {
        out += jac.transpose() * DVector::from_column_slice(lambda);
    }
    out
}

/// Differenced Hessian of `f + lambda' c` at `x` (where the gradient is
/// `g` and the Jacobian `jac`), symmetrised and convexified.
pub fn differenced(p: &(impl Problem + ?Sized), x: &[f64], g: &[f64], jac: &DMatrix<f64>, lambda: &[f64]) -> DMatrix<f64> {
    let n = x.len();
    let base = lagrangian_gradient(g, jac, lambda);
    let mut h = DMatrix::zeros(n, n);
    let mut xp = x.to_vec();
    let mut gp = vec![0.0; n];
    for j in 0..n {
        let step = 1e-5 * (1.0 + x[j].abs());
        xp[j] = x[j] + step;
        p.lagrangian_gradient(&xp, lambda, &mut gp);
        xp[j] = x[j];
        for i in 0..n {
            h[(i, j)] = (gp[i] - base[i]) / step;
        }
    }
    convexify(&((&h + h.transpose()) * 0.5))
}

/// Eigenvalues replaced by their magnitude, floored relative to the
/// largest: a saddle direction gets the curvature it has, with the sign
/// that makes the QP convex. Non-finite input gives the identity.
pub fn convexify(h: &DMatrix<f64>) -> DMatrix<f64> {
    let n = h.nrows();
    if !h.iter().all(|v| v.is_finite()) {
        return DMatrix::identity(n, n);
    }
    let eig = SymmetricEigen::new(h.clone());
    let top = eig.eigenvalues.amax();
    let floor = (1e-6 * top).max(1e-8);
    let vals = eig.eigenvalues.map(|v| v.abs().max(floor));
    &eig.eigenvectors * DMatrix::from_diagonal(&vals) * eig.eigenvectors.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Quadratic;

    /// `f = x0^2 + 3 x0 x1 - x1^2` (indefinite), `c = x0^2 + x1^2 - 1`.
    impl Problem for Quadratic {
        fn objective(&self, u: &[f64]) -> f64 {
            u[0] * u[0] + 3.0 * u[0] * u[1] - u[1] * u[1]
        }
        fn gradient(&self, u: &[f64], g: &mut [f64]) {
            g[0] = 2.0 * u[0] + 3.0 * u[1];
            g[1] = 3.0 * u[0] - 2.0 * u[1];
        }
        fn constraints(&self, u: &[f64], c: &mut Vec<f64>) {
            c.push(u[0] * u[0] + u[1] * u[1] - 1.0);
        }
    }

    #[test]
    fn differenced_hessian_is_the_convexified_lagrangian_hessian() {
        let x = [0.3, -0.4];
        let mut g = [0.0; 2];
        Quadratic.gradient(&x, &mut g);
        let jac = Quadratic.jacobian(&x, 1);
        // Lagrangian Hessian [[2 + 2l, 3], [3, -2 + 2l]] with l = 2: [[6, 3], [3, 2]], positive definite.
        let h = differenced(&Quadratic, &x, &g, &jac, &[2.0]);
        let want = DMatrix::from_row_slice(2, 2, &[6.0, 3.0, 3.0, 2.0]);
        assert!((&h - &want).amax() < 1e-4, "{h}");
        // Without the constraint: eigenvalues +-sqrt(13), flipped to +sqrt(13) both.
        let h = differenced(&Quadratic, &x, &g, &jac, &[0.0]);
        let eig = SymmetricEigen::new(h).eigenvalues;
        assert!(eig.iter().all(|v| (v - 13f64.sqrt()).abs() < 1e-4), "{eig}");
    }
}
