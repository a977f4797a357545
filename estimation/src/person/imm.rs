//! The interacting multiple model filter of section 2.2.5 over UKFs
//! (IMM-UKF, section 5.3.2): mixing by the mode transition matrix, one
//! UKF step per model, mode probabilities from the innovations'
//! likelihoods, and the combined estimate of Eq. 2.10. One model is a
//! single-model UKF (its mixing is the identity).

use nalgebra::{DMatrix, DVector};

use super::models::{self, Kind, Noise};
use super::ukf::{symmetrise, Ukf, UtParams};

/// Settings of one IMM-UKF.
#[derive(Clone, Debug, PartialEq)]
pub struct ImmParams {
    /// Filter period, s (the sensor's: 0.05 at 20 Hz).
    pub t: f64,
    /// The models, in order.
    pub kinds: Vec<Kind>,
    /// Whether the state carries the three mismatch states.
    pub augmented: bool,
    /// Per model.
    pub noise: Vec<Noise>,
    /// Probability of staying in a mode from one filter step to the next.
    pub stay: f64,
    /// Measurement noise covariance (2 x 2, m^2).
    pub r: [f64; 4],
    pub ut: UtParams,
    /// Initial standard deviation of the velocity, m/s.
    pub init_speed_sd: f64,
    /// Initial standard deviation of the turn rate, rad/s.
    pub init_turn_sd: f64,
    /// Initial standard deviation of each mismatch state.
    pub init_mismatch_sd: f64,
    /// Floor on a mode probability, so a model can always come back.
    pub floor: f64,
}

impl ImmParams {
    pub fn dim(&self) -> usize {
        if self.augmented { 8 } else { 5 }
    }

    fn r(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &self.r)
    }
}

/// One model's filter.
#[derive(Clone, Debug)]
pub struct Mode {
    pub kind: Kind,
    pub ukf: Ukf,
    q: DMatrix<f64>,
}

/// An IMM-UKF on a person's position readings.
#[derive(Clone, Debug)]
pub struct Imm {
    pub params: ImmParams,
    pub modes: Vec<Mode>,
    /// Mode probabilities `mu_j`.
    pub mu: Vec<f64>,
    /// `p_ij`, row `i` to column `j`.
    trans: DMatrix<f64>,
}

/// The combined estimate: Eq. 2.10 and the spread of the modes.
pub fn combine(xs: &[&DVector<f64>], ps: &[&DMatrix<f64>], w: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
    let n = xs[0].len();
    let mut x = DVector::zeros(n);
    for (xi, wi) in xs.iter().zip(w) {
        x += *xi * *wi;
    }
    let mut p = DMatrix::zeros(n, n);
    for ((xi, pi), wi) in xs.iter().zip(ps).zip(w) {
        let d = *xi - &x;
        p += (*pi + &d * d.transpose()) * *wi;
    }
    symmetrise(&mut p);
    (x, p)
}

impl Imm {
    /// Starts at the first reading `z`: position there with the sensor's
    /// covariance, at rest with a wide velocity, turn rate and mismatch.
    pub fn new(params: ImmParams, z: [f64; 2]) -> Self {
        let n = params.dim();
        let mut x = DVector::zeros(n);
        x[models::PX] = z[0];
        x[models::PY] = z[1];
        let mut p = DMatrix::zeros(n, n);
        let r = params.r();
        p[(models::PX, models::PX)] = r[(0, 0)];
        p[(models::PX, models::PY)] = r[(0, 1)];
        p[(models::PY, models::PX)] = r[(1, 0)];
        p[(models::PY, models::PY)] = r[(1, 1)];
        p[(models::VX, models::VX)] = params.init_speed_sd.powi(2);
        p[(models::VY, models::VY)] = params.init_speed_sd.powi(2);
        p[(models::OMEGA, models::OMEGA)] = params.init_turn_sd.powi(2);
        for i in 5..n {
            p[(i, i)] = params.init_mismatch_sd.powi(2);
        }
        let m = params.kinds.len();
        let modes = params
            .kinds
            .iter()
            .zip(&params.noise)
            .map(|(&kind, noise)| Mode { kind, ukf: Ukf::new(x.clone(), p.clone(), params.ut), q: models::process_noise(n, noise, params.t) })
            .collect();
        let off = if m > 1 { (1.0 - params.stay) / (m as f64 - 1.0) } else { 0.0 };
        let trans = DMatrix::from_fn(m, m, |i, j| if i == j { if m > 1 { params.stay } else { 1.0 } } else { off });
        Self { params, modes, mu: vec![1.0 / m as f64; m], trans }
    }

    /// One filter period: mix, predict, update with `z`, new mode probabilities.
    pub fn step(&mut self, z: [f64; 2]) {
        self.step_many(&[z]);
    }

    /// One filter period without a reading: mix and predict; the mode
    /// probabilities become the predicted ones (`c_j`).
    pub fn predict_only(&mut self) {
        self.step_many(&[]);
    }

    /// One filter period with every reading of it (several robots' of the
    /// same sample): mix, predict, update with each reading in the given
    /// order; a mode's likelihood is the product of its readings' (the
    /// readings' noises are independent). None: [`Imm::predict_only`].
    pub fn step_many(&mut self, zs: &[[f64; 2]]) {
        let m = self.modes.len();
        // Mixing (interaction): c_j = sum_i p_ij mu_i, mu_{i|j} = p_ij mu_i / c_j.
        let c: Vec<f64> = (0..m).map(|j| (0..m).map(|i| self.trans[(i, j)] * self.mu[i]).sum()).collect();
        if m > 1 {
            let xs: Vec<DVector<f64>> = self.modes.iter().map(|f| f.ukf.x.clone()).collect();
            let ps: Vec<DMatrix<f64>> = self.modes.iter().map(|f| f.ukf.p.clone()).collect();
            for j in 0..m {
                let w: Vec<f64> = (0..m).map(|i| self.trans[(i, j)] * self.mu[i] / c[j].max(1e-300)).collect();
                let (x0, p0) = combine(&xs.iter().collect::<Vec<_>>(), &ps.iter().collect::<Vec<_>>(), &w);
                self.modes[j].ukf.x = x0;
                self.modes[j].ukf.p = p0;
            }
        }
        let (t, aug) = (self.params.t, self.params.augmented);
        let r = self.params.r();
        let mut ll = vec![0.0; m];
        for (j, mode) in self.modes.iter_mut().enumerate() {
            let kind = mode.kind;
            if aug {
                mode.ukf.predict(|x| models::step_augmented(kind, x, t), &mode.q);
            } else {
                mode.ukf.predict(|x| models::step(kind, x, t), &mode.q);
            }
            let mut lls = zs.iter().map(|z| mode.ukf.update(&DVector::from_row_slice(z), models::measure, &r).log_likelihood);
            if let Some(first) = lls.next() {
                ll[j] = lls.fold(first, |a, b| a + b);
            }
        }
        if m > 1 {
            let top = ll.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let mut mu: Vec<f64> = (0..m).map(|j| if top.is_finite() { (ll[j] - top).exp() * c[j] } else { c[j] }).collect();
            let s: f64 = mu.iter().sum();
            if !(s > 0.0) || !s.is_finite() {
                mu = c.clone();
            } else {
                mu.iter_mut().for_each(|v| *v /= s);
            }
            let floor = self.params.floor;
            mu.iter_mut().for_each(|v| *v = v.max(floor));
            let s: f64 = mu.iter().sum();
            mu.iter_mut().for_each(|v| *v /= s);
            self.mu = mu;
        }
    }

    /// The combined estimate (Eq. 2.10).
    pub fn estimate(&self) -> (DVector<f64>, DMatrix<f64>) {
        let xs: Vec<&DVector<f64>> = self.modes.iter().map(|f| &f.ukf.x).collect();
        let ps: Vec<&DMatrix<f64>> = self.modes.iter().map(|f| &f.ukf.p).collect();
        combine(&xs, &ps, &self.mu)
    }

    /// Probability of the mode of `kind` (0 if the IMM has none).
    pub fn probability(&self, kind: Kind) -> f64 {
        self.modes.iter().zip(&self.mu).filter(|(f, _)| f.kind == kind).map(|(_, p)| p).sum()
    }
}
