//! Weighted EM for a 2-D Gaussian mixture (Eq. 4.7): particles with equal
//! weights or grid-cell centres with their mass. Deterministic: the
//! initial means are picked by weighted farthest-point selection.

use nalgebra::{Matrix2, Vector2};

/// One Gaussian of the mixture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Component {
    pub weight: f64,
    pub mean: Vector2<f64>,
    pub cov: Matrix2<f64>,
}

/// A mixture whose weights sum to one.
#[derive(Clone, Debug, PartialEq)]
pub struct Gmm {
    pub components: Vec<Component>,
}

/// EM settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    pub max_iterations: usize,
    /// Stop when the weighted mean log-likelihood changes less than this.
    pub tolerance: f64,
    /// Added to every covariance's diagonal so none goes singular (for a
    /// grid, about the cell area / 12 keeps a cell's own spread).
    pub cov_floor: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self { max_iterations: 100, tolerance: 1e-6, cov_floor: 1e-3 }
    }
}

/// Why no mixture could be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("no points with positive finite weight")]
    NoMass,
    #[error("a point or weight is not finite")]
    NonFinite,
    #[error("zero components requested")]
    ZeroComponents,
}

/// Density of N(mean, cov) at x; 0 for a non-positive-definite cov.
pub fn gaussian(x: &Vector2<f64>, mean: &Vector2<f64>, cov: &Matrix2<f64>) -> f64 {
    let det = cov.determinant();
    match cov.try_inverse() {
        Some(inv) if det > 0.0 => {
            let d = x - mean;
            (-0.5 * (d.transpose() * inv * d)[0]).exp() / (2.0 * std::f64::consts::PI * det.sqrt())
        }
        _ => 0.0,
    }
}

impl Gmm {
    pub fn density(&self, x: &Vector2<f64>) -> f64 {
        self.components.iter().map(|c| c.weight * gaussian(x, &c.mean, &c.cov)).sum()
    }
}

/// Points with positive finite weight, or why there are none.
fn clean(points: &[(Vector2<f64>, f64)]) -> Result<Vec<(Vector2<f64>, f64)>, FitError> {
    if points.iter().any(|(p, w)| !p.x.is_finite() || !p.y.is_finite() || !w.is_finite()) {
        return Err(FitError::NonFinite);
    }
    let kept: Vec<_> = points.iter().copied().filter(|(_, w)| *w > 0.0).collect();
    if kept.is_empty() {
        Err(FitError::NoMass)
    } else {
        Ok(kept)
    }
}

/// Weighted mean and covariance (population, weights normalised).
pub fn mean_cov(points: &[(Vector2<f64>, f64)]) -> (Vector2<f64>, Matrix2<f64>) {
    let total: f64 = points.iter().map(|(_, w)| w.max(0.0)).sum();
    if !(total > 0.0) {
        return (Vector2::zeros(), Matrix2::zeros());
    }
    let mean = points.iter().map(|(p, w)| p * w.max(0.0)).sum::<Vector2<f64>>() / total;
    let cov = points
        .iter()
        .map(|(p, w)| (p - mean) * (p - mean).transpose() * w.max(0.0))
        .sum::<Matrix2<f64>>()
        / total;
    (mean, cov)
}

/// Weighted farthest-point initial means: the heaviest point, then each
/// time the point maximising weight x squared distance to the chosen ones.
fn initial_means(pts: &[(Vector2<f64>, f64)], n: usize) -> Vec<Vector2<f64>> {
    let mut best = 0;
    for (i, (_, w)) in pts.iter().enumerate() {
        if *w > pts[best].1 {
            best = i;
        }
    }
    let mut means = vec![pts[best].0];
    let mut d2: Vec<f64> = pts.iter().map(|(p, _)| (p - means[0]).norm_squared()).collect();
    while means.len() < n {
        let (mut idx, mut score) = (0, -1.0);
        for (i, (_, w)) in pts.iter().enumerate() {
            if w * d2[i] > score {
                (idx, score) = (i, w * d2[i]);
            }
        }
        means.push(pts[idx].0);
        for (i, (p, _)) in pts.iter().enumerate() {
            d2[i] = d2[i].min((p - pts[idx].0).norm_squared());
        }
    }
    means
}

/// Fits `n` components (fewer if there are fewer distinct points) by EM.
pub fn fit(points: &[(Vector2<f64>, f64)], n: usize, opts: &FitOptions) -> Result<Gmm, FitError> {
    fit_scored(points, n, opts).map(|(g, _)| g)
}

/// The fit and its weighted mean log-likelihood.
fn fit_scored(points: &[(Vector2<f64>, f64)], n: usize, opts: &FitOptions) -> Result<(Gmm, f64), FitError> {
    if n == 0 {
        return Err(FitError::ZeroComponents);
    }
    let pts = clean(points)?;
    let total: f64 = pts.iter().map(|(_, w)| w).sum();
    let pts: Vec<_> = pts.into_iter().map(|(p, w)| (p, w / total)).collect();
    let n = n.min(pts.len());
    let floor = Matrix2::identity() * opts.cov_floor.max(1e-12);
    let (_, cov0) = mean_cov(&pts);
    let mut comps: Vec<Component> = initial_means(&pts, n)
        .into_iter()
        .map(|mean| Component { weight: 1.0 / n as f64, mean, cov: cov0 / n as f64 + floor })
        .collect();
    let mut resp = vec![0.0; pts.len() * n];
    let mut last = f64::NEG_INFINITY;
    let mut ll = last;
    for _ in 0..opts.max_iterations.max(1) {
        // E step, with responsibilities times the point's weight.
        ll = 0.0;
        for (i, (p, w)) in pts.iter().enumerate() {
            let row = &mut resp[i * n..(i + 1) * n];
            let mut sum = 0.0;
            for (k, c) in comps.iter().enumerate() {
                row[k] = c.weight * gaussian(p, &c.mean, &c.cov);
                sum += row[k];
            }
            if sum > 0.0 && sum.is_finite() {
                ll += w * sum.ln();
                row.iter_mut().for_each(|r| *r *= w / sum);
            } else {
                // Far from every component: give it to all equally so no
                // mass is lost.
                ll += w * f64::MIN_POSITIVE.ln();
                row.iter_mut().for_each(|r| *r = w / n as f64);
            }
        }
        // M step.
        for (k, c) in comps.iter_mut().enumerate() {
            let nk: f64 = (0..pts.len()).map(|i| resp[i * n + k]).sum();
            if !(nk > 1e-300) {
                c.weight = 0.0;
                continue;
            }
            let mean = (0..pts.len()).map(|i| pts[i].0 * resp[i * n + k]).sum::<Vector2<f64>>() / nk;
            let cov = (0..pts.len())
                .map(|i| {
                    let d = pts[i].0 - mean;
                    d * d.transpose() * resp[i * n + k]
                })
                .sum::<Matrix2<f64>>()
                / nk;
            *c = Component { weight: nk, mean, cov: (cov + cov.transpose()) * 0.5 + floor };
        }
        comps.retain(|c| c.weight > 0.0);
        if (ll - last).abs() < opts.tolerance {
            break;
        }
        last = ll;
    }
    let sum: f64 = comps.iter().map(|c| c.weight).sum();
    comps.iter_mut().for_each(|c| c.weight /= sum);
    Ok((Gmm { components: comps }, ll))
}

/// Fits 1..=max_n components and keeps the lowest BIC,
/// `-2 N_eff L + k ln N_eff` with `L` the weighted mean log-likelihood,
/// `k = 6n - 1` parameters and `N_eff = (sum w)^2 / sum w^2` the effective
/// sample size (the particle count for equal weights).
pub fn fit_auto(points: &[(Vector2<f64>, f64)], max_n: usize) -> Result<Gmm, FitError> {
    fit_auto_with(points, max_n, &FitOptions::default())
}

/// `fit_auto` with explicit EM options.
pub fn fit_auto_with(points: &[(Vector2<f64>, f64)], max_n: usize, opts: &FitOptions) -> Result<Gmm, FitError> {
    let pts = clean(points)?;
    let (s1, s2) = pts.iter().fold((0.0, 0.0), |(a, b), (_, w)| (a + w, b + w * w));
    let n_eff = (s1 * s1 / s2).max(1.0);
    let mut best: Option<(f64, Gmm)> = None;
    for n in 1..=max_n.max(1) {
        let (g, ll) = fit_scored(&pts, n, opts)?;
        let k = (6 * g.components.len() - 1) as f64;
        let bic = -2.0 * n_eff * ll + k * n_eff.ln();
        if best.as_ref().is_none_or(|(b, _)| bic < *b) {
            best = Some((bic, g));
        }
    }
    best.map(|(_, g)| g).ok_or(FitError::ZeroComponents)
}

#[cfg(test)]
#[path = "gmm_tests.rs"]
mod tests;
