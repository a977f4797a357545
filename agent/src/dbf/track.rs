//! One target's filter state inside a LIFO filter, and the one Bayes-filter
//! step (predict, then update with the pairs of one time) that moving
//! targets repeat.

use protocol::orchestrator_to_agent::TargetModel;
use protocol::sensor::SensorSpec;
use protocol::TargetId;

use super::intake::Fusable;
use crate::filter::{update, Grid, Observation, Pdf, PredictError, Predictor};

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Track {
    /// Section 3.3.2: prediction is the identity, so one PDF that absorbs
    /// every newly arrived pair is enough.
    Static { pdf: Pdf },
    /// Algorithm 3: `stored` is the PDF of the history's stored time, with
    /// every robot's pairs up to that time; `estimate` is `stored` carried
    /// forward to the current step with the pairs held since.
    Moving { predictor: Predictor, stored: Pdf, estimate: Pdf },
}

impl Track {
    pub(crate) fn new(grid: &Grid, model: &TargetModel) -> Result<Track, PredictError> {
        let predictor = Predictor::new(grid, model)?;
        let prior = Pdf::uniform(grid);
        Ok(if predictor.is_identity() {
            Track::Static { pdf: prior }
        } else {
            Track::Moving { predictor, stored: prior.clone(), estimate: prior }
        })
    }

    pub(crate) fn is_moving(&self) -> bool {
        matches!(self, Track::Moving { .. })
    }

    pub(crate) fn set_prior(&mut self, prior: Pdf) {
        match self {
            Track::Static { pdf } => *pdf = prior,
            Track::Moving { stored, estimate, .. } => {
                *stored = prior.clone();
                *estimate = prior;
            }
        }
    }

    pub(crate) fn posterior(&self) -> &Pdf {
        match self {
            Track::Static { pdf } => pdf,
            Track::Moving { estimate, .. } => estimate,
        }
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

/// Predicts `pdf` one step, then updates it with `obs`. Returns whether
/// either stage diverged; a diverged stage leaves the PDF as it was, so
/// the result is always a valid PDF.
pub(crate) fn predict_update(
    predictor: &Predictor,
    pdf: &mut Pdf,
    grid: &Grid,
    obs: &[Observation<'_>],
) -> bool {
    let predicted = predictor.predict(pdf).is_ok();
    let updated = update(pdf, grid, obs).is_ok();
    !(predicted && updated)
}
