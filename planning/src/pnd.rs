//! Probability of no detection over the horizon (Eq. 4.9) in closed form
//! (Eq. 4.17b, appendix A.2) for a Gaussian-mixture belief and the binary
//! sensor `P(z=1|x) = peak * exp(-0.5 d' S^-1 d)` (Eq. 2.5 with a peak).
//!
//! Expanding `prod_i (1 - P(z_i=1|x))` gives a signed sum over subsets T of
//! the horizon of `prod_{i in T} P(z_i=1|x)`. Written as a normalised
//! Gaussian the sensor is `c N(x; p_i, S)` with `c = peak 2 pi sqrt|S|`, and
//! each term integrates against a mixture component in closed form (the
//! exponential-family sums of A.2). The Gaussian integral used here is the
//! same quantity in moment form: for component N(mu, Sigma), Lambda =
//! Sigma^-1, W = S^-1 and |T| = t,
//! `peak^t sqrt(|Lambda| / |M|) exp(0.5 (h' M^-1 h - k))` with
//! `M = Lambda + t W`, `h = Lambda mu + W sum p_i`,
//! `k = mu' Lambda mu + sum p_i' W p_i`.

use nalgebra::{Matrix2, Vector2};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::gmm::Gmm;

/// Binary detector: detection probability `peak` at zero offset, falling
/// off as a Gaussian of covariance `cov`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinarySensor {
    pub peak: f64,
    pub cov: Matrix2<f64>,
}

/// Longest horizon accepted: the subset sum has `2^H` terms.
pub const MAX_HORIZON: usize = 16;

impl BinarySensor {
    /// `P(z = 1 | x)` for a sensor at `pos`.
    pub fn detect(&self, pos: &Vector2<f64>, x: &Vector2<f64>) -> f64 {
        match self.cov.try_inverse() {
            Some(w) => {
                let d = x - pos;
                self.peak * (-0.5 * (d.transpose() * w * d)[0]).exp()
            }
            None => 0.0,
        }
    }
}

/// Closed-form `P(no detection at any of positions)`. NaN when the sensor
/// or a component covariance is not positive definite, or the horizon
/// exceeds `MAX_HORIZON`.
pub fn non_detection(gmm: &Gmm, sensor: &BinarySensor, positions: &[Vector2<f64>]) -> f64 {
    evaluate(gmm, sensor, positions, None)
}

/// `non_detection` and its gradient by each position (written to `grad`,
/// one entry per position). Each subset term is `c exp(e)` with
/// `de/dp_i = W (M^-1 h - p_i)` for the positions `i` in the subset.
pub fn non_detection_grad(gmm: &Gmm, sensor: &BinarySensor, positions: &[Vector2<f64>], grad: &mut [Vector2<f64>]) -> f64 {
    evaluate(gmm, sensor, positions, Some(grad))
}

fn evaluate(gmm: &Gmm, sensor: &BinarySensor, positions: &[Vector2<f64>], mut grad: Option<&mut [Vector2<f64>]>) -> f64 {
    let h = positions.len();
    if let Some(g) = grad.as_deref_mut() {
        g.iter_mut().for_each(|v| *v = Vector2::zeros());
    }
    let Some(w) = sensor.cov.try_inverse() else { return f64::NAN };
    if h > MAX_HORIZON || !(sensor.cov.determinant() > 0.0) {
        return f64::NAN;
    }
    // Per subset (bitmask): count, sum of positions, sum of p' W p, built
    // incrementally from the subset without its lowest element.
    let n = 1usize << h;
    let mut count = vec![0u32; n];
    let mut sum = vec![Vector2::zeros(); n];
    let mut quad = vec![0.0; n];
    let wp: Vec<Vector2<f64>> = positions.iter().map(|p| w * p).collect();
    for mask in 1..n {
        let i = mask.trailing_zeros() as usize;
        let rest = mask & (mask - 1);
        count[mask] = count[rest] + 1;
        sum[mask] = sum[rest] + wp[i];
        quad[mask] = quad[rest] + positions[i].dot(&wp[i]);
    }
    // Gradient accumulators: sum of coef * M^-1 h and of coef per position.
    let (mut gv, mut gs) = (vec![Vector2::zeros(); h], vec![0.0; h]);
    let mut total = 0.0;
    for c in &gmm.components {
        let Some(lambda) = c.cov.try_inverse() else { return f64::NAN };
        let det_l = lambda.determinant();
        if !(det_l > 0.0) {
            return f64::NAN;
        }
        let lmu = lambda * c.mean;
        let mlm = c.mean.dot(&lmu);
        // M and its inverse depend on the subset only through its size.
        let per_t: Vec<(Matrix2<f64>, f64)> = (0..=h)
            .map(|t| {
                let m = lambda + w * t as f64;
                let inv = m.try_inverse().unwrap_or_else(Matrix2::zeros);
                (inv, (det_l / m.determinant()).sqrt() * sensor.peak.powi(t as i32))
            })
            .collect();
        let mut acc = 0.0;
        for mask in 0..n {
            let t = count[mask] as usize;
            let (inv, scale) = &per_t[t];
            let hv = lmu + sum[mask];
            let mh = inv * hv;
            let expo = 0.5 * (hv.dot(&mh) - mlm - quad[mask]);
            let term = scale * expo.min(0.0).exp();
            let signed = if t % 2 == 0 { term } else { -term };
            acc += signed;
            if grad.is_some() && expo < 0.0 {
                let coef = c.weight * signed;
                let mut bits = mask;
                while bits != 0 {
                    let i = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    gv[i] += mh * coef;
                    gs[i] += coef;
                }
            }
        }
        total += c.weight * acc;
    }
    if let Some(g) = grad {
        for i in 0..h {
            g[i] = w * (gv[i] - positions[i] * gs[i]);
        }
    }
    total
}

/// Monte Carlo estimate of the same probability from `samples` draws of
/// the mixture.
pub fn non_detection_monte_carlo<R: Rng + ?Sized>(
    gmm: &Gmm,
    sensor: &BinarySensor,
    positions: &[Vector2<f64>],
    samples: usize,
    rng: &mut R,
) -> f64 {
    let chol: Vec<_> = gmm.components.iter().map(|c| c.cov.cholesky().map(|ch| ch.l())).collect();
    let mut acc = 0.0;
    for _ in 0..samples {
        let u: f64 = rand::RngExt::random(rng);
        let mut k = gmm.components.len().saturating_sub(1);
        let mut cum = 0.0;
        for (j, c) in gmm.components.iter().enumerate() {
            cum += c.weight;
            if u < cum {
                k = j;
                break;
            }
        }
        let (Some(c), Some(Some(l))) = (gmm.components.get(k), chol.get(k)) else { return f64::NAN };
        let z = Vector2::new(StandardNormal.sample(rng), StandardNormal.sample(rng));
        let x = c.mean + l * z;
        acc += positions.iter().map(|p| 1.0 - sensor.detect(p, &x)).product::<f64>();
    }
    acc / samples as f64
}

#[cfg(test)]
#[path = "pnd_tests.rs"]
mod tests;
