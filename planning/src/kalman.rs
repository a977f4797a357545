//! Kalman filter with intermittent measurements (Eq. 4.3, after Sinopoli
//! et al.): the update is applied only when a measurement arrived.

use nalgebra::{Matrix2, Vector2};

/// Linear target and sensor model: `x' = A x + Bu + w`, `z = C x + v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KfModel {
    pub a: Matrix2<f64>,
    /// `B u`, constant over the run.
    pub bu: Vector2<f64>,
    pub q: Matrix2<f64>,
    pub c: Matrix2<f64>,
    pub r: Matrix2<f64>,
}

/// Gaussian belief over the target position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kf {
    pub mean: Vector2<f64>,
    pub cov: Matrix2<f64>,
}

impl KfModel {
    /// Eq. 4.3b.
    pub fn predict_cov(&self, p: &Matrix2<f64>) -> Matrix2<f64> {
        self.a * p * self.a.transpose() + self.q
    }

    /// Eq. 4.3c-e with a (possibly fractional) arrival weight `gamma`:
    /// the gain and the updated covariance. `None` if the innovation
    /// covariance is singular.
    pub fn gain(&self, p: &Matrix2<f64>) -> Option<Matrix2<f64>> {
        let s = self.c * p * self.c.transpose() + self.r;
        s.try_inverse().map(|si| p * self.c.transpose() * si)
    }

    /// Posterior covariance `P - gamma K C P`.
    pub fn update_cov(&self, p: &Matrix2<f64>, gamma: f64) -> Matrix2<f64> {
        match self.gain(p) {
            Some(k) => p - k * self.c * p * gamma,
            None => *p,
        }
    }
}

impl Kf {
    /// Time update (Eq. 4.3a-b).
    pub fn predict(&mut self, m: &KfModel) {
        self.mean = m.a * self.mean + m.bu;
        self.cov = m.predict_cov(&self.cov);
    }

    /// Measurement update (Eq. 4.3c-e); `gamma = z.is_some()`. A singular
    /// innovation covariance or a non-finite reading leaves the belief as is.
    pub fn update(&mut self, m: &KfModel, z: Option<Vector2<f64>>) {
        let Some(z) = z.filter(|z| z.iter().all(|v| v.is_finite())) else {
            return;
        };
        let Some(k) = m.gain(&self.cov) else {
            return;
        };
        self.mean += k * (z - m.c * self.mean);
        let p = self.cov - k * m.c * self.cov;
        // Symmetrise: rounding would otherwise let P drift off symmetric.
        self.cov = (p + p.transpose()) * 0.5;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> KfModel {
        KfModel {
            a: Matrix2::new(1.0, 0.1, 0.0, 1.0),
            bu: Vector2::new(0.3, -0.2),
            q: Matrix2::identity() * 0.01,
            c: Matrix2::identity(),
            r: Matrix2::new(1.0, 0.2, 0.2, 0.5),
        }
    }

    /// With gamma = 1 every step the filter is the textbook KF, written out
    /// independently here with the Joseph form of the covariance update.
    #[test]
    fn always_measured_equals_standard_kf() {
        let m = model();
        let mut kf = Kf { mean: Vector2::new(1.0, 2.0), cov: Matrix2::identity() * 4.0 };
        let (mut x, mut p) = (kf.mean, kf.cov);
        for k in 0..20 {
            let z = Vector2::new(0.5 * k as f64, (k as f64).sin());
            kf.predict(&m);
            kf.update(&m, Some(z));
            x = m.a * x + m.bu;
            p = m.a * p * m.a.transpose() + m.q;
            let s = m.c * p * m.c.transpose() + m.r;
            let gain = p * m.c.transpose() * s.try_inverse().unwrap();
            x += gain * (z - m.c * x);
            let ikc = Matrix2::identity() - gain * m.c;
            p = ikc * p * ikc.transpose() + gain * m.r * gain.transpose();
            assert!((kf.mean - x).norm() < 1e-9 && (kf.cov - p).norm() < 1e-9, "step {k}");
        }
    }

    #[test]
    fn without_measurements_covariance_grows_as_apa_plus_q() {
        let m = model();
        let mut kf = Kf { mean: Vector2::zeros(), cov: Matrix2::identity() };
        let mut p = kf.cov;
        for _ in 0..10 {
            kf.predict(&m);
            kf.update(&m, None);
            p = m.a * p * m.a.transpose() + m.q;
            assert!((kf.cov - p).norm() < 1e-12);
        }
        assert!(kf.cov.trace() > 2.0);
        kf.update(&m, Some(Vector2::new(f64::NAN, 0.0)));
        assert!((kf.cov - p).norm() < 1e-12, "a NaN reading is ignored");
    }
}
