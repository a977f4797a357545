//! The Gaussian pieces every sensor model is built from: a 1-D normal log
//! density and a 2x2 covariance with its inverse and Cholesky factor.
//!
//! Written out by hand because the matrices are 2x2: a linear-algebra crate
//! would cost more to read than these few lines.

use std::f64::consts::TAU;

/// `ln N(e; 0, sigma^2)`, normalised over the real line.
pub(crate) fn normal_ln_pdf(e: f64, sigma: f64) -> f64 {
    let u = e / sigma;
    -0.5 * u * u - sigma.ln() - 0.5 * TAU.ln()
}

/// A symmetric positive-definite 2x2 covariance, row-major `[a, b, b, c]`.
///
/// Only built by [`Cov2::new`], which refuses anything that is not positive
/// definite, so its density and sampler never see a negative determinant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cov2 {
    a: f64,
    b: f64,
    c: f64,
    det: f64,
}

impl Cov2 {
    /// `None` unless `m` is finite, symmetric (to a relative 1e-9, the
    /// rounding a config file's decimal digits can introduce) and positive
    /// definite. The symmetric part is used.
    pub(crate) fn new(m: [f64; 4]) -> Option<Cov2> {
        if !m.iter().all(|v| v.is_finite()) {
            return None;
        }
        let [a, b1, b2, c] = m;
        let scale = a.abs().max(c.abs());
        // Written so that NaN fails: comparisons with NaN are false.
        let symmetric = (b1 - b2).abs() <= 1e-9 * scale;
        if !symmetric {
            return None;
        }
        let b = 0.5 * (b1 + b2);
        let det = a * c - b * b;
        let positive_definite = a > 0.0 && det > 0.0;
        if !positive_definite {
            return None;
        }
        Some(Cov2 { a, b, c, det })
    }

    /// The determinant.
    pub(crate) fn det(&self) -> f64 {
        self.det
    }

    /// The quadratic form `d' S^-1 d`.
    pub(crate) fn mahalanobis2(&self, dx: f64, dy: f64) -> f64 {
        (self.c * dx * dx - 2.0 * self.b * dx * dy + self.a * dy * dy) / self.det
    }

    /// `ln N(d; 0, S)`, normalised over the plane.
    pub(crate) fn ln_pdf(&self, dx: f64, dy: f64) -> f64 {
        -0.5 * self.mahalanobis2(dx, dy) - TAU.ln() - 0.5 * self.det.ln()
    }

    /// Maps two independent standard normals to a draw of `N(0, S)` through
    /// the lower Cholesky factor `L` (`S = L L'`).
    pub(crate) fn correlate(&self, u: f64, v: f64) -> (f64, f64) {
        let l11 = self.a.sqrt();
        let l21 = self.b / l11;
        let l22 = (self.det / self.a).sqrt();
        (l11 * u, l21 * u + l22 * v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_non_positive_definite() {
        assert!(Cov2::new([1.0, 0.0, 0.0, 1.0]).is_some());
        assert!(Cov2::new([1.0, 2.0, 2.0, 1.0]).is_none());
        assert!(Cov2::new([-1.0, 0.0, 0.0, -1.0]).is_none());
        assert!(Cov2::new([1.0, 0.5, 0.2, 1.0]).is_none());
        assert!(Cov2::new([f64::NAN, 0.0, 0.0, 1.0]).is_none());
        assert!(Cov2::new([0.0, 0.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn cholesky_reproduces_covariance() {
        let s = Cov2::new([2.0, 0.6, 0.6, 0.5]).expect("positive definite");
        // Columns of L are the images of the unit vectors.
        let (l11, l21) = s.correlate(1.0, 0.0);
        let (l12, l22) = s.correlate(0.0, 1.0);
        assert_eq!(l12, 0.0);
        assert!((l11 * l11 - 2.0).abs() < 1e-14);
        assert!((l11 * l21 - 0.6).abs() < 1e-14);
        assert!((l21 * l21 + l22 * l22 - 0.5).abs() < 1e-14);
    }

    #[test]
    fn density_integrates_to_one() {
        // Midpoint rule over +-8 sigma; error far below the tolerance.
        let s = Cov2::new([1.0, 0.3, 0.3, 0.25]).expect("positive definite");
        let h = 0.02;
        let mut total = 0.0;
        for i in -400..400 {
            for j in -400..400 {
                let x = (f64::from(i) + 0.5) * h;
                let y = (f64::from(j) + 0.5) * h * 0.5;
                total += s.ln_pdf(x, y).exp() * h * h * 0.5;
            }
        }
        assert!((total - 1.0).abs() < 1e-6, "{total}");
    }
}
