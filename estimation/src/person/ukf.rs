//! The unscented Kalman filter of section 2.2.2 with the unscented
//! transform of Eq. 2.7.
//!
//! With the dissertation's `alpha = 1e-3`, `kappa = 0`, `beta = 2` and
//! `L = 5`, `lambda = alpha^2 (L + kappa) - L` is `-L + 5e-6`: the centre
//! weight `W0 = lambda / (L + lambda)` is about `-1e6` and the others about
//! `+1e5`. Sums of such weights cancel, so everything is f64, every sum is
//! taken over differences from the centre point (`sum W = 1` makes that an
//! exact rewrite with far less cancellation), covariances are symmetrised
//! after every step, and the matrix square root falls back from Cholesky
//! to Cholesky with jitter and then to an eigen-decomposition with the
//! negative eigenvalues clamped to zero.

use nalgebra::{DMatrix, DVector};

/// Parameters of the unscented transform (Eq. 2.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UtParams {
    pub alpha: f64,
    pub beta: f64,
    pub kappa: f64,
}

impl Default for UtParams {
    /// Section 5.4.1.
    fn default() -> Self {
        Self { alpha: 1e-3, beta: 2.0, kappa: 0.0 }
    }
}

/// The weights of the `2L + 1` sigma points and the spread `L + lambda`.
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    pub mean: Vec<f64>,
    pub cov: Vec<f64>,
    /// `L + lambda`: the sigma points are `x +- columns of sqrt((L + lambda) P)`.
    pub spread: f64,
}

impl UtParams {
    /// Eq. 2.7 for dimension `l`.
    pub fn weights(&self, l: usize) -> Weights {
        let lf = l as f64;
        let lambda = self.alpha * self.alpha * (lf + self.kappa) - lf;
        let spread = lf + lambda;
        let w = 1.0 / (2.0 * spread);
        let mut mean = vec![w; 2 * l + 1];
        let mut cov = vec![w; 2 * l + 1];
        mean[0] = lambda / spread;
        cov[0] = lambda / spread + 1.0 - self.alpha * self.alpha + self.beta;
        Weights { mean, cov, spread }
    }
}

/// `(A + A') / 2`.
pub fn symmetrise(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}

/// How a square root was obtained (for the tests and for counting).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Root {
    Cholesky,
    /// Cholesky after adding this many rounds of growing jitter.
    Jitter(u32),
    /// Eigen-decomposition with negative eigenvalues clamped.
    Eigen,
}

/// A matrix `S` with `S S' = P` (as near as `P` allows): the Cholesky
/// factor, or the factor of `P + eps I` for a small growing `eps`, or
/// `V sqrt(max(D, 0))` from the eigen-decomposition.
pub fn sqrt_psd(p: &DMatrix<f64>) -> (DMatrix<f64>, Root) {
    let mut p = p.clone();
    symmetrise(&mut p);
    if let Some(c) = p.clone().cholesky() {
        return (c.l(), Root::Cholesky);
    }
    let n = p.nrows();
    let scale = (0..n).map(|i| p[(i, i)].abs()).fold(0.0f64, f64::max).max(1e-300);
    let mut eps = 1e-12 * scale;
    for round in 1..=6 {
        let q = &p + DMatrix::identity(n, n) * eps;
        if let Some(c) = q.cholesky() {
            return (c.l(), Root::Jitter(round));
        }
        eps *= 100.0;
    }
    let e = p.symmetric_eigen();
    let mut s = e.eigenvectors.clone();
    for j in 0..n {
        let d = e.eigenvalues[j].max(0.0).sqrt();
        for i in 0..n {
            s[(i, j)] *= d;
        }
    }
    (s, Root::Eigen)
}

/// The `2L + 1` sigma points of `N(x, P)`, as columns.
pub fn sigma_points(x: &DVector<f64>, p: &DMatrix<f64>, w: &Weights) -> DMatrix<f64> {
    let l = x.len();
    let (s, _) = sqrt_psd(&(p * w.spread));
    let mut pts = DMatrix::zeros(l, 2 * l + 1);
    pts.set_column(0, x);
    for j in 0..l {
        let c = s.column(j);
        pts.set_column(1 + j, &(x + c));
        pts.set_column(1 + l + j, &(x - c));
    }
    pts
}

/// Mean and covariance of transformed sigma points (columns of `y`),
/// summed over differences from the centre point.
pub fn moments(y: &DMatrix<f64>, w: &Weights) -> (DVector<f64>, DMatrix<f64>) {
    let y0 = y.column(0).into_owned();
    let mut dm = DVector::zeros(y.nrows());
    for i in 1..y.ncols() {
        dm += (y.column(i) - &y0) * w.mean[i];
    }
    let mean = &y0 + &dm;
    let mut cov = DMatrix::zeros(y.nrows(), y.nrows());
    for i in 0..y.ncols() {
        // y_i - mean = (y_i - y0) - dm, exact for the centre too.
        let d = (y.column(i) - &y0) - &dm;
        cov += &d * d.transpose() * w.cov[i];
    }
    symmetrise(&mut cov);
    (mean, cov)
}

/// Cross-covariance of two sets of transformed points about their means.
fn cross(x: &DMatrix<f64>, xm: &DVector<f64>, z: &DMatrix<f64>, zm: &DVector<f64>, w: &Weights) -> DMatrix<f64> {
    let (x0, z0) = (x.column(0).into_owned(), z.column(0).into_owned());
    let (dx, dz) = (xm - &x0, zm - &z0);
    let mut c = DMatrix::zeros(x.nrows(), z.nrows());
    for i in 0..x.ncols() {
        let a = (x.column(i) - &x0) - &dx;
        let b = (z.column(i) - &z0) - &dz;
        c += a * b.transpose() * w.cov[i];
    }
    c
}

/// A Gaussian belief filtered by the unscented transform.
#[derive(Clone, Debug)]
pub struct Ukf {
    pub x: DVector<f64>,
    pub p: DMatrix<f64>,
    pub params: UtParams,
}

/// What an update learned: the innovation's log-likelihood (the IMM's
/// `L_j`, as a log so that unlikely models do not underflow).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update {
    pub log_likelihood: f64,
}

/// `ln N(v; 0, S)`.
pub fn log_gauss(v: &DVector<f64>, s: &DMatrix<f64>) -> f64 {
    let n = v.len() as f64;
    let (root, _) = sqrt_psd(s);
    // S = R R'; v' S^-1 v = |R^-1 v|^2, ln det S = 2 sum ln |R_ii| for a triangular R.
    let (quad, logdet) = match s.clone().cholesky() {
        Some(c) => {
            let y = c.l().solve_lower_triangular(v).unwrap_or_else(|| v.clone());
            (y.norm_squared(), 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>())
        }
        None => {
            let pinv = (&root * root.transpose()).pseudo_inverse(1e-12).unwrap_or_else(|_| DMatrix::identity(v.len(), v.len()));
            let det = (&root * root.transpose()).determinant().max(1e-300);
            ((v.transpose() * pinv * v)[(0, 0)], det.ln())
        }
    };
    -0.5 * (quad + logdet + n * (2.0 * std::f64::consts::PI).ln())
}

impl Ukf {
    pub fn new(x: DVector<f64>, p: DMatrix<f64>, params: UtParams) -> Self {
        Self { x, p, params }
    }

    /// Prediction through `f` with additive process noise `q`.
    pub fn predict(&mut self, f: impl Fn(&DVector<f64>) -> DVector<f64>, q: &DMatrix<f64>) {
        let w = self.params.weights(self.x.len());
        let pts = sigma_points(&self.x, &self.p, &w);
        let mut y = DMatrix::zeros(self.x.len(), pts.ncols());
        for i in 0..pts.ncols() {
            y.set_column(i, &f(&pts.column(i).into_owned()));
        }
        let (m, mut p) = moments(&y, &w);
        p += q;
        symmetrise(&mut p);
        self.x = m;
        self.p = p;
    }

    /// Update with measurement `z = h(x) + v`, `v ~ N(0, r)`; the sigma
    /// points are redrawn from the predicted belief.
    pub fn update(&mut self, z: &DVector<f64>, h: impl Fn(&DVector<f64>) -> DVector<f64>, r: &DMatrix<f64>) -> Update {
        let w = self.params.weights(self.x.len());
        let pts = sigma_points(&self.x, &self.p, &w);
        let mut zs = DMatrix::zeros(z.len(), pts.ncols());
        for i in 0..pts.ncols() {
            zs.set_column(i, &h(&pts.column(i).into_owned()));
        }
        let (zm, mut s) = moments(&zs, &w);
        s += r;
        symmetrise(&mut s);
        let (xm, _) = moments(&pts, &w);
        let pxz = cross(&pts, &xm, &zs, &zm, &w);
        let innov = z - &zm;
        let ll = log_gauss(&innov, &s);
        // K = Pxz S^-1 through a solve, not an inverse.
        let k = match s.clone().cholesky() {
            Some(c) => c.solve(&pxz.transpose()).transpose(),
            None => &pxz * s.clone().pseudo_inverse(1e-12).unwrap_or_else(|_| DMatrix::zeros(z.len(), z.len())),
        };
        self.x = xm + &k * innov;
        self.p = &self.p - &k * &s * k.transpose();
        symmetrise(&mut self.p);
        Update { log_likelihood: ll }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn eq_2_7_weights_at_the_dissertations_parameters() {
        let w = UtParams::default().weights(5);
        assert!((w.mean[0] + 999_999.0).abs() < 1.0, "{}", w.mean[0]);
        assert!((w.mean.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!((w.cov[0] - w.mean[0] - 3.0 + 1e-6).abs() < 1e-6);
        assert!((w.spread - 5e-6).abs() < 1e-15);
    }

    #[test]
    fn sqrt_falls_back_on_indefinite_and_singular_matrices() {
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let (s, how) = sqrt_psd(&p);
        assert_ne!(how, Root::Cholesky);
        assert!((&s * s.transpose() - &p).amax() < 1e-6);
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let (s, how) = sqrt_psd(&p);
        assert_eq!(how, Root::Eigen);
        assert!((&s * s.transpose() - DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0])).amax() < 1e-12);
    }

    fn normal(rng: &mut StdRng) -> f64 {
        StandardNormal.sample(rng)
    }

    /// The Kalman filter of section 2.2.1, the reference.
    fn kf(x: &mut DVector<f64>, p: &mut DMatrix<f64>, a: &DMatrix<f64>, q: &DMatrix<f64>, c: &DMatrix<f64>, r: &DMatrix<f64>, z: &DVector<f64>) {
        *x = a * &*x;
        *p = a * &*p * a.transpose() + q;
        let s = c * &*p * c.transpose() + r;
        let k = &*p * c.transpose() * s.try_inverse().unwrap();
        *x = &*x + &k * (z - c * &*x);
        *p = &*p - &k * c * &*p;
    }

    /// On a linear model the unscented transform is exact: the UKF is the
    /// Kalman filter, at Eq. 2.7's extreme weights too.
    #[test]
    fn ukf_equals_the_kalman_filter_on_a_linear_model() {
        for seed in 0..40u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let t: f64 = rng.random_range(0.02..0.5);
            // Constant velocity in the plane (px, vx, py, vy).
            let a = DMatrix::from_row_slice(4, 4, &[1.0, t, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, t, 0.0, 0.0, 0.0, 1.0]);
            let g = DMatrix::from_row_slice(4, 2, &[t * t / 2.0, 0.0, t, 0.0, 0.0, t * t / 2.0, 0.0, t]);
            let qa: f64 = rng.random_range(0.01..2.0);
            let q = &g * g.transpose() * qa;
            let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
            let rv: f64 = rng.random_range(0.01..3.0);
            let r = DMatrix::from_row_slice(2, 2, &[rv, 0.1 * rv, 0.1 * rv, 0.7 * rv]);
            let x0 = DVector::from_fn(4, |_, _| 10.0 * normal(&mut rng));
            let p0 = DMatrix::from_diagonal(&DVector::from_fn(4, |_, _| rng.random_range(0.5..20.0)));
            let (mut xk, mut pk) = (x0.clone(), p0.clone());
            let params = if seed % 2 == 0 { UtParams::default() } else { UtParams { alpha: 0.5, beta: 2.0, kappa: 1.0 } };
            let mut ukf = Ukf::new(x0.clone(), p0, params);
            let mut truth = x0.clone();
            for _ in 0..300 {
                truth = &a * &truth + &g * DVector::from_fn(2, |_, _| qa.sqrt() * normal(&mut rng));
                let z = &c * &truth + DVector::from_fn(2, |_, _| rv.sqrt() * normal(&mut rng));
                kf(&mut xk, &mut pk, &a, &q, &c, &r, &z);
                ukf.predict(|x| &a * x, &q);
                ukf.update(&z, |x| &c * x, &r);
                let scale = 1.0 + xk.amax();
                assert!((&ukf.x - &xk).amax() < 1e-7 * scale, "seed {seed}: {} vs {}", ukf.x, xk);
                assert!((&ukf.p - &pk).amax() < 1e-7 * (1.0 + pk.amax()), "seed {seed}: {} vs {}", ukf.p, pk);
            }
        }
    }

    #[test]
    fn log_likelihood_is_the_gaussian_density() {
        let s: DMatrix<f64> = DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.0]);
        let v = DVector::from_row_slice(&[0.5, -0.2]);
        let inv = s.clone().try_inverse().unwrap();
        let want = -0.5 * ((v.transpose() * inv * &v)[(0, 0)] + s.determinant().ln() as f64 + 2.0 * (2.0 * std::f64::consts::PI).ln());
        assert!((log_gauss(&v, &s) - want).abs() < 1e-12);
    }
}
