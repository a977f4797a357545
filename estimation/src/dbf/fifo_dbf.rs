//! FIFO-DBF (Algorithm 5 with the track lists of Algorithms 6-7, ALGORITHMS.md section 4
//! and 6): one robot's filter over what its FIFO buffer brings, one PDF per
//! target, for switching directed topologies.
//!
//! Each step: add the own pair, merge the received CBs and TLs, then run
//! the Bayes filter from the stored PDF (time `t_s`, with every robot's
//! pairs of every time `<= t_s`) through the current step with the pairs
//! held for each time, moving the stored PDF on over the contiguous times
//! that are complete. Then the own TL row, trimming, and the payload.
//! Static targets run the same algorithm; their prediction is the identity.
//!
//! The Bayes filter is a type parameter ([`BayesFilter`]): the grid filter
//! by default, the particle filter for FIFO-PF, which stores a particle set
//! where the grid stores a PDF. The replay cache works for both
//! (`chain.rs`).

use std::ops::RangeInclusive;

use protocol::agent_to_agent::{Pair, Payload, TrackRow};
use protocol::model::{FifoOptions, TargetModel};
use protocol::sensor::SensorSpec;
use protocol::{AgentId, Pose, Step, TargetId};

use super::chain::{Chain, Plan};
use super::error::{BuildError, StepError};
use super::team::check_team;
use super::fifo::FifoBuffer;
pub use super::fifo_outcome::{FifoLosses, FifoOutcome, Incoming};
use super::intake::Fusable;
use super::replay::observations;
use crate::filter::bayes::predict_update;
use super::track_list::TrackList;
use crate::filter::{BayesFilter, Grid, GridFilter, Pdf};

/// How many of the latest times keep their PDFs between steps by default
/// ([`FifoDbf::set_replay_depth`]): enough for the times that still take
/// arrivals in a well-connected swarm, few enough that a 100x100 grid costs
/// under a megabyte per target (about two for FIFO-PF's 4000 particles and
/// their histogram).
pub const DEFAULT_REPLAY_DEPTH: usize = 12;

/// The FIFO distributed Bayesian filter of one robot, on the grid filter
/// unless `F` says otherwise.
#[derive(Debug, Clone)]
pub struct FifoDbf<F: BayesFilter = GridFilter> {
    own: AgentId,
    grid: Grid,
    /// Every robot's sensor, indexed by agent id.
    sensors: Vec<SensorSpec>,
    options: FifoOptions,
    /// 1, or later for a restarted agent, which may skip ahead to what the
    /// others say its previous incarnation had fused ([`FifoDbf::step`]).
    first_step: Step,
    buffer: FifoBuffer,
    track_list: TrackList,
    /// One Bayes filter per target.
    filters: Vec<F>,
    /// `P_sto` per target, of time `stored_time`.
    stored: Vec<F::Belief>,
    stored_time: Step,
    /// Whether the stored PDF has moved on from the prior. A restarted
    /// agent's skip keeps the prior, so it may skip again.
    advanced: bool,
    /// The final `P_tmp` per target: the estimates.
    estimate: Vec<F::Belief>,
    chain: Chain<F::Belief>,
    last_step: Step,
    losses: FifoLosses,
    rejected_readings: u64,
    /// Robots with no process, each with the last step it reported
    /// ([`FifoDbf::set_gone`]).
    gone: Vec<(AgentId, Step)>,
}

impl FifoDbf {
    /// A grid filter for robot `own` with uniform priors. `sensors` holds
    /// every robot's sensor (its length is the swarm size), `targets` one
    /// model per target; `first_step` is 1, or later for an agent restarted
    /// mid-run.
    pub fn new(
        own: AgentId,
        grid: Grid,
        sensors: Vec<SensorSpec>,
        targets: Vec<TargetModel>,
        options: FifoOptions,
        first_step: Step,
    ) -> Result<FifoDbf, BuildError> {
        FifoDbf::with_filter(own, grid, sensors, targets, options, first_step, &())
    }

    /// The payload of the grid filter, [`Payload::Fifo`].
    pub fn payload(&self) -> Payload {
        let (pairs, track_list) = self.outgoing();
        Payload::Fifo { pairs, track_list }
    }
}

impl<F: BayesFilter> FifoDbf<F> {
    /// [`FifoDbf::new`] on the Bayes filter `F`, built per target with
    /// `params`.
    pub fn with_filter(
        own: AgentId,
        grid: Grid,
        sensors: Vec<SensorSpec>,
        targets: Vec<TargetModel>,
        options: FifoOptions,
        first_step: Step,
        params: &F::Params,
    ) -> Result<FifoDbf<F>, BuildError> {
        let n = check_team(own, &sensors, targets.len())?;
        if options.window == Some(0) {
            return Err(BuildError::ZeroWindow);
        }
        if first_step == 0 {
            return Err(BuildError::FirstStep);
        }
        let filters = targets
            .iter()
            .enumerate()
            .map(|(target, m)| {
                // `targets.len()` fits a target id: checked above.
                F::new(&grid, m, target as TargetId, params)
                    .map_err(|source| BuildError::Target { target, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let uniform = Pdf::uniform(&grid);
        let prior: Vec<F::Belief> = filters.iter().map(|f| f.prior(&grid, &uniform)).collect();
        Ok(FifoDbf {
            own,
            grid,
            sensors,
            options,
            first_step,
            buffer: FifoBuffer::new(n),
            track_list: TrackList::new(n, own),
            filters,
            stored: prior.clone(),
            stored_time: 0,
            advanced: false,
            estimate: prior,
            chain: Chain::new(DEFAULT_REPLAY_DEPTH),
            last_step: 0,
            losses: FifoLosses::default(),
            rejected_readings: 0,
            gone: Vec::new(),
        })
    }

    /// Replaces the uniform prior of `target`. Only before the first step.
    pub fn set_prior(&mut self, target: TargetId, weights: Vec<f64>) -> Result<(), BuildError> {
        if self.last_step > 0 {
            return Err(BuildError::AlreadyRunning(self.last_step));
        }
        let prior = Pdf::from_weights(&self.grid, weights)
            .map_err(|source| BuildError::Prior { target, source })?;
        let t = usize::from(target);
        let (Some(filter), Some(stored), Some(estimate)) =
            (self.filters.get(t), self.stored.get_mut(t), self.estimate.get_mut(t))
        else {
            return Err(BuildError::NoSuchTarget(target));
        };
        *stored = filter.prior(&self.grid, &prior);
        *estimate = stored.clone();
        Ok(())
    }

    /// Files an empty own pair for every time in `times` before the first
    /// step: steps at which no incarnation of this robot measured anything
    /// (it was down). Without them no robot could ever complete those
    /// times, and every stored PDF in the swarm would stop at the first.
    /// Only before the first step; times at or after it are left to the
    /// steps. Returns how many pairs were filed.
    pub fn fill_own_gap(&mut self, times: RangeInclusive<Step>) -> Result<usize, BuildError> {
        if self.last_step > 0 {
            return Err(BuildError::AlreadyRunning(self.last_step));
        }
        let (from, to) = ((*times.start()).max(1), (*times.end()).min(self.first_step - 1));
        let pairs: Vec<Pair> = (from..=to).map(|t| empty_pair(self.own, t)).collect();
        Ok(self.buffer.merge(&pairs).map_or(0, |new| new.len()))
    }

    /// Robots whose process is gone, each with the last step it reported,
    /// as the orchestrator says at the coming step. They make no pairs, so
    /// the step files an empty pair for each of them at every later time
    /// (as a restarted robot does for its own downtime, so that both give
    /// the same pair), and their track-list rows follow the own row
    /// ([`TrackList::vouch_for`]), so they no longer hold trimming back. A
    /// robot that comes back leaves the list, files its own pairs and skips
    /// to what its rows say.
    pub fn set_gone(&mut self, gone: &[(AgentId, Step)]) {
        self.gone = gone.iter().copied().filter(|&(j, _)| j != self.own && usize::from(j) < self.sensors.len()).collect();
    }

    /// How many of the latest times keep their PDFs between steps, so that
    /// a step recomputes only from the earliest time that got a new pair.
    /// 0 recomputes everything from the stored PDF every step (Algorithm 5
    /// literally); the estimates are the same bit for bit either way.
    pub fn set_replay_depth(&mut self, depth: usize) {
        self.chain.set_depth(depth);
    }

    pub fn replay_depth(&self) -> usize {
        self.chain.depth()
    }

    /// Runs step `k`: `own` is this robot's pair of step `k`, `received`
    /// the FIFO payloads that arrived (sent at the end of step `k - 1`).
    ///
    /// A step after a gap (the process skipped steps, or started later than
    /// its first step) first files an empty own pair for each skipped step:
    /// the robot measured nothing then, and without those pairs no robot
    /// could ever complete those times.
    ///
    /// A restarted agent (first step > 1) has lost what its previous
    /// incarnation fused, while the others have trimmed the pairs they know
    /// it had fused. So when a received TL says this robot had fused
    /// everything before `T` (its row has `T > t_s + 1`), it takes that as
    /// true: while its stored PDF is still the prior it sets `t_s = T - 1`
    /// keeping the prior (the pairs before `T` are lost to this process,
    /// counted in [`FifoLosses::restart`]); once it has advanced, it moves
    /// the stored PDF on to `T - 1` fusing what it holds, as the window
    /// does. Everything from `T` on is caught up from the others' CBs.
    pub fn step(
        &mut self,
        k: Step,
        own: Pair,
        received: &[Incoming<'_>],
    ) -> Result<FifoOutcome, StepError> {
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
        let n = self.sensors.len();
        let mut outcome = FifoOutcome {
            diverged: vec![false; self.filters.len()],
            fresh_pairs: 0,
            rejected_buffers: 0,
            trimmed: 0,
            windowed: 0,
        };
        // Times after the stored time whose pairs changed: where the run
        // must start recomputing.
        let mut dirty = k;
        // The first step may come after `first_step` too (the process was
        // not ready in time for it).
        let gap = if self.last_step > 0 { self.last_step + 1..k } else { self.first_step.min(k)..k };
        for t in gap.chain(std::iter::once(k)) {
            let pair = if t == k {
                own.clone()
            } else {
                Pair { agent: self.own, step: t, pose: own.pose, readings: Vec::new() }
            };
            self.count_refused(&pair);
            if self.buffer.insert_own(pair).unwrap_or(false) {
                outcome.fresh_pairs += 1;
                dirty = dirty.min(t);
            }
        }
        self.last_step = k;
        for (j, last) in self.gone.clone() {
            let from = last.max(self.stored_time) + 1;
            let silent: Vec<Pair> = (from..=k).filter(|&t| !self.buffer.has(j, t)).map(|t| empty_pair(j, t)).collect();
            if let Ok(new) = self.buffer.merge(&silent) {
                dirty = new.into_iter().fold(dirty, Step::min);
            }
        }
        let mut told_fused = 0;
        for cb in received {
            if !self.plausible(cb, k) {
                outcome.rejected_buffers += 1;
                continue;
            }
            for p in cb.pairs {
                if !self.buffer.has(p.agent, p.step) {
                    self.count_refused(p);
                }
            }
            let (Ok(new), Ok(())) =
                (self.buffer.merge(cb.pairs), self.track_list.merge(cb.track_list))
            else {
                outcome.rejected_buffers += 1; // unreachable: checked by `plausible`
                continue;
            };
            outcome.fresh_pairs += new.len();
            let later = new.into_iter().filter(|&t| t > self.stored_time);
            dirty = later.fold(dirty, Step::min);
            told_fused = told_fused.max(cb.track_list[usize::from(self.own)].time);
        }
        let mut catch_up = 0;
        if self.first_step > 1 && told_fused > self.stored_time + 1 {
            if self.advanced {
                catch_up = told_fused - 1;
            } else {
                let skipped = u64::from(told_fused - 1 - self.stored_time);
                self.losses.restart += skipped * n as u64;
                self.stored_time = told_fused - 1;
                self.chain.clear();
                dirty = self.stored_time + 1;
            }
        }
        outcome.diverged = self.fuse(k, dirty, catch_up);
        if let Some(w) = self.options.window {
            outcome.windowed = self.buffer.remove_through(k.saturating_sub(w));
        }
        self.track_list.set_own(self.stored_time, &self.buffer);
        for &(j, _) in &self.gone {
            self.track_list.vouch_for(j);
        }
        if self.options.trimming {
            outcome.trimmed =
                self.buffer.remove_through(self.track_list.trim_bound(self.stored_time));
        }
        Ok(outcome)
    }

    /// Whether a received payload can be from a robot of this swarm that
    /// sent it at the end of an earlier step.
    fn plausible(&self, cb: &Incoming<'_>, k: Step) -> bool {
        let n = self.sensors.len();
        let pairs_ok =
            cb.pairs.iter().all(|p| usize::from(p.agent) < n && p.step >= 1 && p.step < k);
        let rows_ok = cb.track_list.len() == n
            && cb.track_list.iter().all(|r| r.time <= k && r.has.len() == TrackRow::bitmap_len(n));
        pairs_ok && rows_ok
    }

    /// Counts the readings of a pair new to the CB that its sender's sensor
    /// cannot have produced (they are never fused).
    fn count_refused(&mut self, pair: &Pair) {
        if let Some(spec) = self.sensors.get(usize::from(pair.agent)) {
            self.rejected_readings += Fusable::from_pair(pair, spec, self.filters.len()).1;
        }
    }

    /// Algorithm 5 from the stored PDF through `k`, moving the stored PDF
    /// over the contiguous complete times and over every time up to the
    /// window's bound or `catch_up`, whichever is later.
    fn fuse(&mut self, k: Step, dirty: Step, catch_up: Step) -> Vec<bool> {
        let n = self.sensors.len();
        let window_through = self.options.window.map_or(0, |w| k.saturating_sub(w));
        let forced_through = window_through.max(catch_up);
        let mut advance_to = self.stored_time;
        while advance_to < k
            && (advance_to < forced_through || self.buffer.complete(advance_to + 1))
        {
            advance_to += 1;
            let missing = (n - self.buffer.count_at(advance_to)) as u64;
            if advance_to <= window_through {
                self.losses.windowed += missing;
            } else {
                self.losses.restart += missing;
            }
        }
        let plan = Plan { stored_time: self.stored_time, advance_to, k, dirty };
        let Self { buffer, sensors, filters, grid, chain, stored, .. } = self;
        let n_targets = filters.len();
        let (estimate, diverged) = chain.run(plan, stored, |xi, beliefs| {
            let held: Vec<Fusable> = buffer
                .at(xi)
                .filter_map(|p| {
                    Some(Fusable::from_pair(p, sensors.get(usize::from(p.agent))?, n_targets).0)
                })
                .collect();
            beliefs
                .iter_mut()
                .zip(filters.iter())
                .enumerate()
                .map(|(t, (belief, filter))| {
                    let obs = observations(&held, t as TargetId, sensors);
                    predict_update(filter, belief, grid, xi, &obs)
                })
                .collect()
        });
        self.advanced |= advance_to > self.stored_time;
        self.stored_time = advance_to;
        filters.iter().for_each(|f| f.forget_through(advance_to));
        self.estimate = estimate;
        diverged
    }

    /// The estimate of `target` after the last step (the prior before any).
    pub fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.estimate.get(usize::from(target)).map(F::pdf)
    }

    /// All estimates, in target order.
    pub fn posteriors(&self) -> impl Iterator<Item = &Pdf> {
        self.estimate.iter().map(F::pdf)
    }

    /// The belief behind [`posterior`](Self::posterior): the PDF itself for
    /// the grid filter, the particle set for the particle filter.
    pub fn belief(&self, target: TargetId) -> Option<&F::Belief> {
        self.estimate.get(usize::from(target))
    }

    /// The stored PDF `P_sto` of `target`, of time [`stored_time`](Self::stored_time).
    pub fn stored(&self, target: TargetId) -> Option<&Pdf> {
        self.stored.get(usize::from(target)).map(F::pdf)
    }

    /// `t_s`: every robot's pairs of every time up to it are in the stored
    /// PDF (except what the window or a restart skipped).
    pub fn stored_time(&self) -> Step {
        self.stored_time
    }

    /// The CB and TL to send at the end of the step.
    pub fn outgoing(&self) -> (Vec<Pair>, Vec<TrackRow>) {
        (self.buffer.pairs(), self.track_list.to_rows())
    }

    pub fn buffer(&self) -> &FifoBuffer {
        &self.buffer
    }

    pub fn track_list(&self) -> &TrackList {
        &self.track_list
    }

    pub fn options(&self) -> FifoOptions {
        self.options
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
        self.filters.len()
    }

    /// The last step run (0 before the first).
    pub fn last_step(&self) -> Step {
        self.last_step
    }

    pub fn losses(&self) -> FifoLosses {
        self.losses
    }

    /// Pairs that will never be in the stored PDF ([`FifoLosses::total`]).
    pub fn lost_pairs(&self) -> u64 {
        self.losses.total()
    }

    /// Readings refused so far: unknown target, a shape the sender's sensor
    /// cannot produce, or a repeat of a target within one pair.
    pub fn rejected_readings(&self) -> u64 {
        self.rejected_readings
    }
}

/// The pair of a robot that made no measurement at `step` (it had no
/// process): the same bytes whoever files it.
fn empty_pair(agent: AgentId, step: Step) -> Pair {
    Pair { agent, step, pose: Pose::default(), readings: vec![] }
}

#[cfg(test)]
#[path = "fifo_dbf_tests.rs"]
mod tests;
