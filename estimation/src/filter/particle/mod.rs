//! The SIR particle filter (dissertation Algorithm 1, section 2.2.3) as a
//! [`BayesFilter`], so that the LIFO and FIFO DBFs can run it in place of
//! the grid filter on the same buffers and the same fusion schedule
//! (section 3.4.6: "We use both methods to implement the Bayesian filter").
//!
//! - Prediction: every particle moves by the target model,
//!   `x + drift + N(0, sigma^2 I)`. A particle that leaves the field gets
//!   weight 0, as the grid's prediction drops the mass that leaves
//!   (ALGORITHMS.md section 2); if none is left, that is [`Divergence::MassLeftField`].
//! - Update: each weight is multiplied by the product of the readings'
//!   likelihoods at the particle (not at a cell centre), in log space with
//!   the terms sorted, so the result does not depend on the order of the
//!   readings; then normalised. All weights zero is
//!   [`Divergence::NoConsistentCell`].
//! - Resampling: systematic, when the effective sample size falls below
//!   N/2, with a roughening jitter ([`resample`] says which and why).
//! - The PDF every estimate and record is made from is the histogram of
//!   the weights on the run's grid, so MAP, entropy, `pdf/` and the metrics
//!   work unchanged.
//!
//! Randomness comes from [`step_rng`](rng): a pure function of (seed,
//! agent, estimator, target, time, phase).

mod resample;
mod rng;
mod set;

#[cfg(test)]
mod tests;

use std::num::NonZeroUsize;

use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use protocol::model::TargetModel;
use protocol::{AgentId, Step, TargetId, Vec2};

use super::bayes::BayesFilter;
use super::error::{Divergence, PredictError};
use super::grid::Grid;
use super::pdf::Pdf;
use super::update::Observation;
use crate::sensor::log_likelihood;
use resample::maybe_resample;
use rng::{step_rng, Phase};

pub use resample::{bandwidth, RESAMPLE_BELOW, ROUGHEN_FLOOR_CELLS};
pub use set::ParticleSet;

/// Particles per target until the scenario sets the count. On the 100 m x
/// 100 m field of the shipped configs this is 0.4 particles per 1 m cell
/// at the uniform prior; after the first step's six readings of
/// ring6-static-hetero the effective sample is still 85-110 particles
/// (measured), enough for the roughened resampling to rebuild the set
/// from. A step costs about 0.4 of the grid filter's on 10^4 cells
/// (`agent/benches/particle.rs`).
pub const DEFAULT_PARTICLES: NonZeroUsize = match NonZeroUsize::new(4000) {
    Some(n) => n,
    None => unreachable!(),
};

/// What one robot's particle-filter estimator needs beyond the grid and the
/// target models: how many particles, and the key of its random stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParticleParams {
    pub count: NonZeroUsize,
    /// From [`ParticleParams::new`]; every target and time draws its own
    /// generator from it.
    pub key: u64,
}

impl ParticleParams {
    /// The parameters of the estimator told apart by `stream` (a 64-bit
    /// constant per estimator kind) of robot `agent` in the run seeded with
    /// `seed`.
    pub fn new(count: NonZeroUsize, seed: u64, agent: AgentId, stream: u64) -> ParticleParams {
        ParticleParams { count, key: rng::stream_key(seed, agent, stream) }
    }
}

/// The particle filter of one target.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleFilter {
    model: TargetModel,
    target: TargetId,
    count: NonZeroUsize,
    key: u64,
}

impl ParticleFilter {
    pub fn count(&self) -> usize {
        self.count.get()
    }

    /// Checks the belief against the grid and the particle count.
    fn fits(&self, set: &ParticleSet, grid: &Grid) -> Result<(), Divergence> {
        let cells = set.histogram.len();
        if cells != grid.cells() {
            return Err(Divergence::GridMismatch { pdf: cells, grid: grid.cells() });
        }
        Ok(())
    }

    fn rng(&self, time: Step, phase: Phase) -> rand::rngs::StdRng {
        step_rng(self.key, self.target, time, phase)
    }
}

impl BayesFilter for ParticleFilter {
    type Belief = ParticleSet;
    type Params = ParticleParams;

    fn new(
        _grid: &Grid,
        model: &TargetModel,
        target: TargetId,
        params: &ParticleParams,
    ) -> Result<Self, PredictError> {
        if !model.drift.is_finite() {
            return Err(PredictError::Drift);
        }
        if !(model.sigma >= 0.0 && model.sigma.is_finite()) {
            return Err(PredictError::Sigma(model.sigma));
        }
        Ok(ParticleFilter { model: *model, target, count: params.count, key: params.key })
    }

    fn is_static(&self) -> bool {
        self.model.is_static()
    }

    /// Systematic sampling of cells by their prior mass, then a uniform
    /// position inside each drawn cell. For the uniform prior this spreads
    /// the particles evenly over the field (one every `cells / N` cells in
    /// index order), with less clumping than independent draws.
    fn prior(&self, grid: &Grid, pdf: &Pdf) -> ParticleSet {
        let mut rng = self.rng(0, Phase::Prior);
        let n = self.count();
        // A prior of another grid is a caller bug; the uniform one stands in.
        let uniform;
        let masses = if pdf.len() == grid.cells() {
            pdf.as_slice()
        } else {
            uniform = Pdf::uniform(grid);
            uniform.as_slice()
        };
        let centres = resample::stratified(grid.centers(), masses, n, &mut rng);
        let (dx, dy) = (grid.dx(), grid.dy());
        let positions = centres
            .into_iter()
            .map(|c| {
                let (u, v): (f64, f64) = (rng.random(), rng.random());
                resample::reflect_into(grid, Vec2::new(c.x + (u - 0.5) * dx, c.y + (v - 0.5) * dy))
            })
            .collect();
        ParticleSet::equal(grid, positions)
    }

    fn predict(&self, set: &mut ParticleSet, grid: &Grid, time: Step) -> Result<(), Divergence> {
        self.fits(set, grid)?;
        if self.is_static() {
            return Ok(());
        }
        let mut rng = self.rng(time, Phase::Predict);
        let TargetModel { drift, sigma } = self.model;
        let mut positions = set.positions.clone();
        let mut weights = set.weights.clone();
        let mut dropped = false;
        for (p, w) in positions.iter_mut().zip(weights.iter_mut()) {
            let (u, v): (f64, f64) = if sigma > 0.0 {
                (StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng))
            } else {
                (0.0, 0.0)
            };
            *p = Vec2::new(p.x + drift.x + sigma * u, p.y + drift.y + sigma * v);
            if *w > 0.0 && grid.cell_of(*p).is_none() {
                *w = 0.0;
                dropped = true;
            }
        }
        if dropped {
            let total: f64 = weights.iter().sum();
            if !(total > 0.0 && total.is_finite()) {
                return Err(Divergence::MassLeftField);
            }
            weights.iter_mut().for_each(|w| *w /= total);
        }
        set.positions = positions;
        set.weights = weights;
        if dropped {
            maybe_resample(set, grid, &mut self.rng(time, Phase::PredictResample));
        }
        set.rebuild_histogram(grid);
        Ok(())
    }

    fn update(
        &self,
        set: &mut ParticleSet,
        grid: &Grid,
        time: Step,
        obs: &[Observation<'_>],
    ) -> Result<(), Divergence> {
        self.fits(set, grid)?;
        if obs.is_empty() {
            return Ok(());
        }
        let log_post = log_posterior(set, obs);
        let max = log_post.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if max == f64::NEG_INFINITY {
            return Err(Divergence::NoConsistentCell);
        }
        // Shifting by the maximum puts the best particle at exp(0) = 1, so
        // the total is at least 1 and cannot underflow.
        let mut weights: Vec<f64> = log_post.iter().map(|l| (l - max).exp()).collect();
        let total: f64 = weights.iter().sum();
        if !(total >= 1.0 && total.is_finite()) {
            return Err(Divergence::NoConsistentCell);
        }
        weights.iter_mut().for_each(|w| *w /= total);
        set.weights = weights;
        maybe_resample(set, grid, &mut self.rng(time, Phase::UpdateResample));
        set.rebuild_histogram(grid);
        Ok(())
    }

    fn pdf(set: &ParticleSet) -> &Pdf {
        set.histogram()
    }
}

/// `ln w + sum_j ln L_j(x)` per particle; `-inf` for a dead particle or an
/// impossible reading. The terms are sorted before they are summed, so the
/// result is bit-for-bit independent of the order of `obs`.
fn log_posterior(set: &ParticleSet, obs: &[Observation<'_>]) -> Vec<f64> {
    let mut terms = Vec::with_capacity(obs.len());
    set.positions
        .iter()
        .zip(&set.weights)
        .map(|(&x, &w)| {
            let alive = w > 0.0; // false for NaN too
            if !alive {
                return f64::NEG_INFINITY;
            }
            terms.clear();
            for o in obs {
                let l = log_likelihood(o.spec, o.pose, &o.reading, x);
                if l == f64::NEG_INFINITY {
                    return f64::NEG_INFINITY;
                }
                terms.push(l);
            }
            terms.sort_unstable_by(f64::total_cmp);
            terms.iter().sum::<f64>() + w.ln()
        })
        .collect()
}
