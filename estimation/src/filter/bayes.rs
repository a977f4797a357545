//! What the distributed filters need of a Bayes filter, so that one fusion
//! schedule (which pairs are fused into which belief at which time) drives
//! either the grid (histogram) filter or the particle filter.
//!
//! A [`BayesFilter`] is one target's filter: it holds what stays fixed over
//! a run (the target model, and for particles a random stream) and steps a
//! [`BayesFilter::Belief`], the state the DBFs store, carry forward and
//! cache. Every step is a function of the belief, the readings and the time
//! alone, with no hidden state: FIFO's replay cache and Theorem 3 rely on a
//! time recomputed from the same inputs giving the same belief bit for bit.

use std::cell::RefCell;
use std::fmt::Debug;

use protocol::model::TargetModel;
use protocol::{Step, TargetId};

use super::error::{Divergence, PredictError};
use super::grid::Grid;
use super::map_cache::{MapCache, DEFAULT_BYTES};
use super::pdf::Pdf;
use super::predict::Predictor;
use super::update::{update, update_cached, Observation};

/// One target's Bayes filter.
pub trait BayesFilter: Clone + Debug + PartialEq {
    /// What the DBFs store per target and per cached time.
    type Belief: Clone + Debug + PartialEq;
    /// What it takes to build one beyond the grid and the target model (the
    /// same for every target of one robot's estimator).
    type Params: Clone + Debug;

    /// The filter of target `target`, moving by `model`. Refuses a model
    /// that is not finite, as [`Predictor::new`] does.
    fn new(
        grid: &Grid,
        model: &TargetModel,
        target: TargetId,
        params: &Self::Params,
    ) -> Result<Self, PredictError>;

    /// Whether [`predict`](Self::predict) is the identity (a static
    /// target), so that the DBFs can skip Algorithm 3's stored belief.
    fn is_static(&self) -> bool;

    /// The belief that stands for the prior `pdf`.
    fn prior(&self, grid: &Grid, pdf: &Pdf) -> Self::Belief;

    /// Eq. 3.3: moves `belief` from `time - 1` to `time`. A divergence
    /// leaves `belief` as it was.
    fn predict(&self, belief: &mut Self::Belief, grid: &Grid, time: Step)
        -> Result<(), Divergence>;

    /// Eq. 3.4: fuses the readings `obs` (made at `time`, or fused at step
    /// `time` for a static target). The result does not depend on the order
    /// of `obs`; an empty set leaves `belief` exactly as it was, and so does
    /// a divergence.
    fn update(
        &self,
        belief: &mut Self::Belief,
        grid: &Grid,
        time: Step,
        obs: &[Observation<'_>],
    ) -> Result<(), Divergence>;

    /// The belief as a PDF on the grid, for the estimate and the record.
    fn pdf(belief: &Self::Belief) -> &Pdf;

    /// The DBF will not fuse at or before `time` again (its stored belief
    /// has passed it): what the filter keeps for such times can go.
    fn forget_through(&self, _time: Step) {}
}

/// One Bayes-filter step, the one every filter of the project takes
/// (LIFO, FIFO, CbDF's own update, the centralised filter): predicts
/// `belief` to `time`, then updates it with `obs`. Returns whether either
/// stage diverged; a diverged stage leaves the belief as it was, so the
/// result is always a valid belief.
pub fn predict_update<F: BayesFilter>(
    filter: &F,
    belief: &mut F::Belief,
    grid: &Grid,
    time: Step,
    obs: &[Observation<'_>],
) -> bool {
    let predicted = filter.predict(belief, grid, time).is_ok();
    let updated = filter.update(belief, grid, time, obs).is_ok();
    !(predicted && updated)
}

/// The grid filter of ALGORITHMS.md section 2 as a [`BayesFilter`]: the belief is the PDF
/// itself, and the steps are [`Predictor::predict`] and [`update`], so the
/// DBFs built on it compute exactly what they computed before they were
/// generic. A moving target's filter keeps the likelihood maps its
/// replays fuse again ([`MapCache`]); the cache changes no bit of a result.
#[derive(Debug)]
pub struct GridFilter {
    predictor: Predictor,
    maps: Option<RefCell<MapCache>>,
}

impl Clone for GridFilter {
    /// A clone starts with an empty cache: it is only a shortcut.
    fn clone(&self) -> Self {
        GridFilter::of(self.predictor.clone())
    }
}

impl PartialEq for GridFilter {
    fn eq(&self, other: &Self) -> bool {
        self.predictor == other.predictor
    }
}

impl GridFilter {
    fn of(predictor: Predictor) -> GridFilter {
        let maps = (!predictor.is_identity()).then(|| RefCell::new(MapCache::new(DEFAULT_BYTES)));
        GridFilter { predictor, maps }
    }

    /// The maps held for replays, and their bytes.
    pub fn cached_maps(&self) -> (usize, usize) {
        self.maps.as_ref().map_or((0, 0), |m| m.borrow().size())
    }
}

impl BayesFilter for GridFilter {
    type Belief = Pdf;
    type Params = ();

    fn new(
        grid: &Grid,
        model: &TargetModel,
        _target: TargetId,
        _params: &(),
    ) -> Result<Self, PredictError> {
        Ok(GridFilter::of(Predictor::new(grid, model)?))
    }

    fn is_static(&self) -> bool {
        self.predictor.is_identity()
    }

    fn prior(&self, _grid: &Grid, pdf: &Pdf) -> Pdf {
        pdf.clone()
    }

    fn predict(&self, belief: &mut Pdf, _grid: &Grid, _time: Step) -> Result<(), Divergence> {
        self.predictor.predict(belief)
    }

    fn update(
        &self,
        belief: &mut Pdf,
        grid: &Grid,
        time: Step,
        obs: &[Observation<'_>],
    ) -> Result<(), Divergence> {
        // A static target fuses each pair once: nothing to keep.
        match &self.maps {
            Some(maps) => update_cached(belief, grid, obs, Some((&mut maps.borrow_mut(), time))),
            None => update(belief, grid, obs),
        }
    }

    fn pdf(belief: &Pdf) -> &Pdf {
        belief
    }

    fn forget_through(&self, time: Step) {
        if let Some(maps) = &self.maps {
            maps.borrow_mut().forget_through(time);
        }
    }
}
