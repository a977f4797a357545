//! One target's filter state inside a LIFO filter, and the readings of a
//! set of held pairs that one Bayes-filter step fuses (the step itself is
//! [`predict_update`](crate::filter::bayes::predict_update), shared by every
//! filter of the project).

use protocol::model::TargetModel;
use protocol::sensor::SensorSpec;
use protocol::TargetId;

use super::intake::Fusable;
use crate::filter::{BayesFilter, Grid, Observation, Pdf, PredictError};

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Track<F: BayesFilter> {
    /// Section 3.3.2: prediction is the identity, so one belief that
    /// absorbs every newly arrived pair is enough.
    Static { filter: F, belief: F::Belief },
    /// Algorithm 3: `stored` is the belief of the history's stored time,
    /// with every robot's pairs up to that time; `estimate` is `stored`
    /// carried forward to the current step with the pairs held since.
    Moving { filter: F, stored: F::Belief, estimate: F::Belief },
}

impl<F: BayesFilter> Track<F> {
    pub(crate) fn new(
        grid: &Grid,
        model: &TargetModel,
        target: TargetId,
        params: &F::Params,
    ) -> Result<Track<F>, PredictError> {
        let filter = F::new(grid, model, target, params)?;
        let prior = filter.prior(grid, &Pdf::uniform(grid));
        Ok(if filter.is_static() {
            Track::Static { filter, belief: prior }
        } else {
            Track::Moving { filter, stored: prior.clone(), estimate: prior }
        })
    }

    pub(crate) fn is_moving(&self) -> bool {
        matches!(self, Track::Moving { .. })
    }

    pub(crate) fn set_prior(&mut self, grid: &Grid, prior: &Pdf) {
        match self {
            Track::Static { filter, belief } => *belief = filter.prior(grid, prior),
            Track::Moving { filter, stored, estimate } => {
                *stored = filter.prior(grid, prior);
                *estimate = stored.clone();
            }
        }
    }

    /// The belief after the last step.
    pub(crate) fn belief(&self) -> &F::Belief {
        match self {
            Track::Static { belief, .. } => belief,
            Track::Moving { estimate, .. } => estimate,
        }
    }

    pub(crate) fn posterior(&self) -> &Pdf {
        F::pdf(self.belief())
    }
}

/// The readings of `target` among `pairs`, each with its sender's sensor.
pub(crate) fn observations<'a, 'p>(
    pairs: impl IntoIterator<Item = &'p Fusable>,
    target: TargetId,
    sensors: &'a [SensorSpec],
) -> Vec<Observation<'a>> {
    pairs
        .into_iter()
        .filter_map(|f| f.observation(target, sensors.get(usize::from(f.agent))?))
        .collect()
}
