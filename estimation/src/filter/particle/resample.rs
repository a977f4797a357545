//! Resampling (the second loop of Algorithm 1) and the roughening that
//! keeps a static target's particle set from collapsing.
//!
//! Algorithm 1 resamples every step. Resampling only when the effective
//! sample size falls below half the particles (Liu and Chen's rule) keeps
//! the diversity that an unneeded resampling throws away: late in a run
//! one step's readings barely move the weights, and the set then goes many
//! steps without losing a particle.
//!
//! Resampling copies particles; a static target never moves them apart
//! again, so repeated resampling wears the set down to a few points
//! (particle deprivation, dissertation 3.4.6 after its [158]). Each
//! resampled particle therefore gets a Gaussian jitter, the regularised
//! particle filter's kernel (Musso, Oudjane and Le Gland 2001), of
//! covariance `h^2 S + f^2 diag(dx^2, dy^2)`, where
//! - `S` is the weighted covariance of the set before resampling, so the
//!   jitter follows the posterior's shape and shrinks with it (a bearing
//!   posterior is a long thin wedge; a fixed isotropic jitter would either
//!   smear it sideways or be too small along it);
//! - `h = N^(-1/6)` is the bandwidth that minimises the mean integrated
//!   squared error of a Gaussian kernel density estimate in 2-D from N
//!   samples (Silverman's rule, `(4 / (N (d + 2)))^(1/(d + 4))` with
//!   `d = 2`); 0.25 for 4000 particles, so the jitter inflates the set's
//!   covariance by `h^2` = 6 % per resampling. The readings take most of
//!   it back: after 50 steps of ring6-static-hetero the set's spread is
//!   ~1.2x the grid posterior's (`no_collapse_on_a_static_target...` in
//!   the tests);
//! - `f = 0.1` of a cell (`dx`, `dy` the cell size) is a floor for when
//!   one particle holds nearly all the weight and `S` is ~0: the copies
//!   then still spread over a tenth of a cell, below the resolution of the
//!   histogram every estimate is read from, and the next readings can tell
//!   them apart.
//!
//! A jittered particle that lands outside the field is reflected back in:
//! the jitter is an artefact of the estimator, not a move of the target,
//! so it must not drop mass the way prediction does.

use rand::rngs::StdRng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use protocol::Vec2;

use super::set::ParticleSet;
use crate::filter::grid::Grid;

/// Resample when the effective sample size falls below this fraction of
/// the particle count.
pub const RESAMPLE_BELOW: f64 = 0.5;

/// The jitter floor, in cells: see the module documentation.
pub const ROUGHEN_FLOOR_CELLS: f64 = 0.1;

/// The kernel bandwidth factor `h = N^(-1/6)` for `n` particles.
pub fn bandwidth(n: usize) -> f64 {
    (n.max(1) as f64).powf(-1.0 / 6.0)
}

/// Resamples and roughens `set` if its effective sample size is below
/// [`RESAMPLE_BELOW`] of its size. Returns whether it did.
pub(super) fn maybe_resample(set: &mut ParticleSet, grid: &Grid, rng: &mut StdRng) -> bool {
    let n = set.len();
    let low = set.ess() < RESAMPLE_BELOW * n as f64; // false for NaN
    if !low || n == 0 {
        return false;
    }
    let kernel = Kernel::new(set, grid);
    let mut positions = systematic(&set.positions, &set.weights, n, rng);
    for p in &mut positions {
        let (u, v): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
        let (jx, jy) = kernel.correlate(u, v);
        *p = reflect_into(grid, Vec2::new(p.x + jx, p.y + jy));
    }
    set.weights = vec![1.0 / n as f64; n];
    set.positions = positions;
    true
}

/// Systematic resampling: `n` draws of `items` at `(u + j) / n` of the
/// cumulative weight, one uniform `u` for all. Its variance is lower than
/// that of independent draws and it costs one pass. An item of weight 0 is
/// never drawn; with no positive weight at all, nothing is.
pub(super) fn systematic<T: Copy>(
    items: &[T],
    weights: &[f64],
    n: usize,
    rng: &mut StdRng,
) -> Vec<T> {
    let u0: f64 = rng.random::<f64>();
    by_strata(items, weights, n, |_| u0)
}

/// Stratified sampling: like [`systematic`], but each of the `n` strata
/// of the cumulative weight draws its own uniform. For the prior: the
/// cells are in row-major order, so one common offset puts every draw at
/// the same place within its stratum, and with fewer particles than cells
/// the draws fall on a lattice of columns (4,000 particles on 100 x 100
/// cells left 60 columns empty). Independent offsets break that lattice
/// and keep the stratification.
pub(super) fn stratified<T: Copy>(
    items: &[T],
    weights: &[f64],
    n: usize,
    rng: &mut StdRng,
) -> Vec<T> {
    by_strata(items, weights, n, |_| rng.random::<f64>())
}

/// Draw `j` of `n` at `(offset(j) + j) / n` of the cumulative weight, each
/// offset in `[0, 1)`, so the draws are in increasing order and one pass
/// over the items finds them all.
fn by_strata<T: Copy>(
    items: &[T],
    weights: &[f64],
    n: usize,
    mut offset: impl FnMut(usize) -> f64,
) -> Vec<T> {
    let Some(last) = weights.iter().take(items.len()).rposition(|&w| w > 0.0) else {
        return Vec::new();
    };
    let total: f64 = weights[..=last].iter().sum();
    let spacing = total / n as f64;
    let mut out = Vec::with_capacity(n);
    let (mut i, mut cumulative) = (0, weights[0]);
    for j in 0..n {
        let u = (offset(j) + j as f64) * spacing;
        // Stop at the first item whose cumulative weight passes `u`; the
        // bound on `last` covers rounding of the total at the far end.
        while cumulative <= u && i < last {
            i += 1;
            cumulative += weights[i];
        }
        out.push(items[i]);
    }
    out
}

/// The roughening kernel's lower Cholesky factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Kernel {
    l11: f64,
    l21: f64,
    l22: f64,
}

impl Kernel {
    /// `h^2 S + f^2 diag(dx^2, dy^2)` for the weighted set before
    /// resampling. The floor makes it positive definite whatever `S`
    /// rounds to.
    pub(super) fn new(set: &ParticleSet, grid: &Grid) -> Kernel {
        let h2 = bandwidth(set.len()).powi(2);
        let [sxx, sxy, _, syy] = set.covariance();
        let fx = ROUGHEN_FLOOR_CELLS * grid.dx();
        let fy = ROUGHEN_FLOOR_CELLS * grid.dy();
        let a = h2 * sxx.max(0.0) + fx * fx;
        let b = h2 * sxy;
        let c = h2 * syy.max(0.0) + fy * fy;
        let l11 = a.sqrt();
        let l21 = b / l11;
        let l22 = (c - l21 * l21).max(0.0).sqrt();
        Kernel { l11, l21, l22 }
    }

    /// Maps two independent standard normals to a draw of the kernel.
    pub(super) fn correlate(&self, u: f64, v: f64) -> (f64, f64) {
        (self.l11 * u, self.l21 * u + self.l22 * v)
    }

    /// The kernel's covariance `L L'`, row-major.
    #[cfg(test)]
    pub(super) fn covariance(&self) -> [f64; 4] {
        let xy = self.l11 * self.l21;
        [self.l11 * self.l11, xy, xy, self.l21 * self.l21 + self.l22 * self.l22]
    }
}

/// Reflects `p` at the field's edges (once, then clamps, for a jitter
/// wider than the field).
pub(super) fn reflect_into(grid: &Grid, p: Vec2) -> Vec2 {
    let s = grid.spec();
    Vec2::new(reflect(p.x, s.x_min, s.x_max), reflect(p.y, s.y_min, s.y_max))
}

fn reflect(v: f64, lo: f64, hi: f64) -> f64 {
    let r = if v < lo {
        2.0 * lo - v
    } else if v > hi {
        2.0 * hi - v
    } else {
        v
    };
    r.clamp(lo, hi)
}
