//! LIFO-DBF (ALGORITHMS.md sections 3 and 6): one robot's filter over what its LIFO buffer
//! brings, one PDF per target.
//!
//! Each step: merge the CBs that arrived, put the own pair in, take every
//! pair newer than the last one taken from its source, and fuse it. A
//! static target fuses it straight into its PDF. A moving target files it
//! under its time and reruns the Bayes filter from its stored PDF (of the
//! time up to which every robot's pairs are in) to the current step.
//!
//! The Bayes filter is a type parameter ([`BayesFilter`]): the grid filter
//! by default, the particle filter for LIFO-PF. The schedule above is the
//! same for both.

use protocol::agent_to_agent::Pair;
use protocol::model::TargetModel;
use protocol::sensor::SensorSpec;
use protocol::{AgentId, Step, TargetId};

use super::error::{BuildError, StepError};
use super::team::check_team;
use super::history::History;
use super::intake::Fusable;
use super::lifo::LifoBuffer;
use super::replay::{observations, Track};
use crate::filter::bayes::predict_update;
use crate::filter::{BayesFilter, Grid, GridFilter, Pdf};

/// Pairs that will never be part of this robot's estimate. LIFO loses
/// pairs under switching topologies; that is a result to show (ALGORITHMS.md section 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Losses {
    /// A newer pair of the same robot arrived first, so LIFO had already
    /// overwritten these on the way (gaps in a source's steps).
    pub overwritten: u64,
    /// Arrived after the moving targets' stored PDF had passed their time
    /// (static targets still fused them).
    pub late: u64,
}

impl Losses {
    pub fn total(&self) -> u64 {
        self.overwritten + self.late
    }
}

/// What happened in one [`LifoDbf::step`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StepOutcome {
    /// Per target: a filter stage found no consistent cell (or lost all
    /// mass) and was skipped; the PDF stayed a valid PDF.
    pub diverged: Vec<bool>,
    /// Pairs taken from the buffer this step (the own one included).
    pub fresh_pairs: usize,
    /// Received CBs dropped whole: a pair named an unknown robot, step 0,
    /// or a step not before this one.
    pub rejected_buffers: usize,
}

/// The LIFO distributed Bayesian filter of one robot, on the grid filter
/// unless `F` says otherwise.
#[derive(Debug, Clone)]
pub struct LifoDbf<F: BayesFilter = GridFilter> {
    own: AgentId,
    grid: Grid,
    /// Every robot's sensor, indexed by agent id: others' readings are
    /// scored with their own models.
    sensors: Vec<SensorSpec>,
    buffer: LifoBuffer,
    /// Per source, the step of the latest pair taken from the buffer; the
    /// LIFO entry of a source only moves forward, so this is what makes
    /// every pair fused once.
    last_taken: Vec<Step>,
    tracks: Vec<Track<F>>,
    /// Pairs after the stored time, shared by all moving targets (they see
    /// the same pairs, so they advance together).
    history: History,
    last_step: Step,
    losses: Losses,
    rejected_readings: u64,
}

impl LifoDbf {
    /// A grid filter for robot `own`, with uniform priors. `sensors` holds
    /// every robot's sensor (its length is the swarm size); `targets` one
    /// model per target.
    pub fn new(
        own: AgentId,
        grid: Grid,
        sensors: Vec<SensorSpec>,
        targets: Vec<TargetModel>,
    ) -> Result<LifoDbf, BuildError> {
        LifoDbf::with_filter(own, grid, sensors, targets, &())
    }
}

impl<F: BayesFilter> LifoDbf<F> {
    /// [`LifoDbf::new`] on the Bayes filter `F`, built per target with
    /// `params`.
    pub fn with_filter(
        own: AgentId,
        grid: Grid,
        sensors: Vec<SensorSpec>,
        targets: Vec<TargetModel>,
        params: &F::Params,
    ) -> Result<LifoDbf<F>, BuildError> {
        let n = check_team(own, &sensors, targets.len())?;
        let tracks = targets
            .iter()
            .enumerate()
            .map(|(target, m)| {
                // `targets.len()` fits a target id: checked above.
                Track::new(&grid, m, target as TargetId, params)
                    .map_err(|source| BuildError::Target { target, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LifoDbf {
            own,
            grid,
            sensors,
            buffer: LifoBuffer::new(n),
            last_taken: vec![0; n],
            tracks,
            history: History::new(n),
            last_step: 0,
            losses: Losses::default(),
            rejected_readings: 0,
        })
    }

    /// Replaces the uniform prior of `target` (a scenario's prior). Only
    /// before the first step.
    pub fn set_prior(&mut self, target: TargetId, weights: Vec<f64>) -> Result<(), BuildError> {
        if self.last_step > 0 {
            return Err(BuildError::AlreadyRunning(self.last_step));
        }
        let prior = Pdf::from_weights(&self.grid, weights)
            .map_err(|source| BuildError::Prior { target, source })?;
        let track =
            self.tracks.get_mut(usize::from(target)).ok_or(BuildError::NoSuchTarget(target))?;
        track.set_prior(&self.grid, &prior);
        Ok(())
    }

    /// Runs step `k`: `own` is this robot's pair of step `k`, `received`
    /// the pair lists of the CBs that arrived (sent at the end of step
    /// `k - 1`).
    pub fn step(
        &mut self,
        k: Step,
        own: Pair,
        received: &[&[Pair]],
    ) -> Result<StepOutcome, StepError> {
        if k <= self.last_step {
            return Err(StepError::NotIncreasing { step: k, last: self.last_step });
        }
        if own.agent != self.own || own.step != k {
            return Err(StepError::OwnPair {
                own: self.own,
                step: k,
                agent: own.agent,
                pair_step: own.step,
            });
        }
        let mut outcome = StepOutcome {
            diverged: vec![false; self.tracks.len()],
            fresh_pairs: 0,
            rejected_buffers: 0,
        };
        let n = self.sensors.len();
        for cb in received {
            let plausible =
                cb.iter().all(|p| usize::from(p.agent) < n && p.step >= 1 && p.step < k);
            if !(plausible && self.buffer.merge(cb).is_ok()) {
                outcome.rejected_buffers += 1;
            }
        }
        if self.buffer.set_own(own).is_err() {
            // `own < n` was checked at construction; keep the type honest.
            return Err(StepError::OwnPair {
                own: self.own,
                step: k,
                agent: self.own,
                pair_step: k,
            });
        }
        self.last_step = k;
        let fresh = self.take_fresh();
        outcome.fresh_pairs = fresh.len();
        self.fuse_static(k, &fresh, &mut outcome.diverged);
        if self.tracks.iter().any(Track::is_moving) {
            self.fuse_moving(k, fresh, &mut outcome.diverged);
        }
        Ok(outcome)
    }

    /// The buffer entries newer than the last pair taken from their source.
    fn take_fresh(&mut self) -> Vec<Fusable> {
        let n_targets = self.tracks.len();
        let mut fresh = Vec::new();
        for p in self.buffer.iter() {
            let j = usize::from(p.agent);
            let (Some(last), Some(spec)) = (self.last_taken.get_mut(j), self.sensors.get(j)) else {
                continue;
            };
            if p.step > *last {
                self.losses.overwritten += u64::from(p.step - *last - 1);
                *last = p.step;
                let (f, refused) = Fusable::from_pair(p, spec, n_targets);
                self.rejected_readings += refused;
                fresh.push(f);
            }
        }
        fresh
    }

    /// Section 3.3.2: multiply by the fresh pairs' likelihoods (fused at
    /// step `k`).
    fn fuse_static(&mut self, k: Step, fresh: &[Fusable], diverged: &mut [bool]) {
        for (t, track) in self.tracks.iter_mut().enumerate() {
            if let Track::Static { filter, belief } = track {
                let obs = observations(fresh, t as TargetId, &self.sensors);
                diverged[t] |= filter.update(belief, &self.grid, k, &obs).is_err();
            }
        }
    }

    /// Algorithm 3 as ALGORITHMS.md section 3 restates it.
    fn fuse_moving(&mut self, k: Step, fresh: Vec<Fusable>, diverged: &mut [bool]) {
        for f in fresh {
            if f.step <= self.history.stored_time() {
                self.losses.late += 1;
            } else {
                self.history.insert(f);
            }
        }
        // Advance while the next time is complete, and in any case keep the
        // stored PDF no more than N steps behind (Algorithm 3 holds it at
        // k - N; in a fixed connected graph completeness always comes first).
        let n = self.sensors.len() as u64;
        while self.history.stored_time() < k
            && (self.history.next_complete()
                || u64::from(self.history.stored_time()) + n < u64::from(k))
        {
            let pairs = self.history.pop_next();
            let time = self.history.stored_time();
            for (t, track) in self.tracks.iter_mut().enumerate() {
                if let Track::Moving { filter, stored, .. } = track {
                    let obs = observations(&pairs, t as TargetId, &self.sensors);
                    diverged[t] |= predict_update(filter, stored, &self.grid, time, &obs);
                }
            }
        }
        let from = self.history.stored_time() + 1;
        for (t, track) in self.tracks.iter_mut().enumerate() {
            if let Track::Moving { filter, stored, estimate } = track {
                filter.forget_through(from - 1);
                let mut tmp = stored.clone();
                for time in from..=k {
                    let obs = observations(self.history.at(time), t as TargetId, &self.sensors);
                    diverged[t] |= predict_update(filter, &mut tmp, &self.grid, time, &obs);
                }
                *estimate = tmp;
            }
        }
    }

    /// The estimate of `target` after the last step (the prior before any).
    pub fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.tracks.get(usize::from(target)).map(Track::posterior)
    }

    /// All estimates, in target order.
    pub fn posteriors(&self) -> impl Iterator<Item = &Pdf> {
        self.tracks.iter().map(Track::posterior)
    }

    /// The belief behind [`posterior`](Self::posterior): the PDF itself for
    /// the grid filter, the particle set for the particle filter.
    pub fn belief(&self, target: TargetId) -> Option<&F::Belief> {
        self.tracks.get(usize::from(target)).map(Track::belief)
    }

    /// The CB to send at the end of the step.
    pub fn outgoing(&self) -> Vec<Pair> {
        self.buffer.pairs()
    }

    pub fn buffer(&self) -> &LifoBuffer {
        &self.buffer
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    pub fn own(&self) -> AgentId {
        self.own
    }

    pub fn n_agents(&self) -> usize {
        self.sensors.len()
    }

    pub fn n_targets(&self) -> usize {
        self.tracks.len()
    }

    /// The last step run (0 before the first).
    pub fn last_step(&self) -> Step {
        self.last_step
    }

    /// The time of the moving targets' stored PDF.
    pub fn stored_time(&self) -> Step {
        self.history.stored_time()
    }

    pub fn losses(&self) -> Losses {
        self.losses
    }

    /// Pairs that will never be in the estimate ([`Losses::total`]).
    pub fn lost_pairs(&self) -> u64 {
        self.losses.total()
    }

    /// Readings refused so far: unknown target, a shape the sender's sensor
    /// cannot produce, or a repeat of a target within one pair.
    pub fn rejected_readings(&self) -> u64 {
        self.rejected_readings
    }
}

#[cfg(test)]
#[path = "lifo_dbf_tests.rs"]
mod tests;
