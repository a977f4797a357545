//! LIFO-DBF (DBF.md 3, 6): one robot's filter over what its LIFO buffer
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
use super::history::History;
use super::intake::Fusable;
use super::lifo::LifoBuffer;
use super::replay::{observations, predict_update, Track};
use crate::filter::{BayesFilter, Grid, GridFilter, Pdf};
use crate::sensor::validate;

/// Pairs that will never be part of this robot's estimate. LIFO loses
/// pairs under switching topologies; that is a result to show (DBF.md 3).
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
        let n = sensors.len();
        if n == 0 {
            return Err(BuildError::NoAgents);
        }
        if n > usize::from(AgentId::MAX) {
            return Err(BuildError::TooManyAgents(n));
        }
        if targets.len() > usize::from(TargetId::MAX) + 1 {
            return Err(BuildError::TooManyTargets(targets.len()));
        }
        if usize::from(own) >= n {
            return Err(BuildError::OwnOutOfRange { own, n });
        }
        for (agent, s) in sensors.iter().enumerate() {
            validate(s).map_err(|source| BuildError::Sensor { agent, source })?;
        }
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

    /// Algorithm 3 as DBF.md 3 restates it.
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
mod tests {
    use super::*;
    use protocol::agent_to_agent::TargetReading;
    use protocol::sensor::{Reading, SensorDomain, SensorModel};
    use protocol::{GridSpec, Pose, Vec2};

    fn grid() -> Grid {
        Grid::new(GridSpec { x_min: 0.0, x_max: 20.0, y_min: 0.0, y_max: 20.0, nx: 20, ny: 20 })
            .expect("valid grid")
    }

    fn range(sigma: f64, max_range: Option<f64>) -> SensorSpec {
        SensorSpec {
            model: SensorModel::Range { sigma },
            domain: SensorDomain { max_range, fov: None, p_detect: 1.0 },
        }
    }

    fn pair(agent: AgentId, step: Step, at: (f64, f64), readings: &[(TargetId, Reading)]) -> Pair {
        Pair {
            agent,
            step,
            pose: Pose { x: at.0, y: at.1, theta: 0.0 },
            readings: readings
                .iter()
                .map(|&(target, reading)| TargetReading { target, reading })
                .collect(),
        }
    }

    const MOVING: TargetModel = TargetModel { drift: Vec2::new(0.5, 0.0), sigma: 0.4 };

    #[test]
    fn counts_overwritten_and_late_pairs() {
        // Robot 0 of 3 hears nothing for six steps, so its stored PDF is
        // forced along to k - N = 3; then stale news arrives.
        let sensors = vec![range(1.0, None); 3];
        let mut f = LifoDbf::new(0, grid(), sensors, vec![MOVING]).expect("valid");
        for k in 1..=6 {
            f.step(k, pair(0, k, (1.0, 1.0), &[]), &[]).expect("runs");
        }
        assert_eq!(f.stored_time(), 3);
        let cb = [pair(1, 2, (5.0, 5.0), &[]), pair(2, 5, (9.0, 9.0), &[])];
        let out = f.step(7, pair(0, 7, (1.0, 1.0), &[]), &[&cb]).expect("runs");
        assert_eq!(out.fresh_pairs, 3);
        // Robot 1: its step 1 was overwritten on the way, step 2 came after
        // the stored time had passed it. Robot 2: steps 1-4 overwritten.
        assert_eq!(f.losses(), Losses { overwritten: 1 + 4, late: 1 });
        assert_eq!(f.stored_time(), 4);
        let cb = [pair(1, 6, (5.0, 5.0), &[])];
        f.step(8, pair(0, 8, (1.0, 1.0), &[]), &[&cb]).expect("runs");
        assert_eq!(f.losses(), Losses { overwritten: 5 + 3, late: 1 });
        assert_eq!(f.lost_pairs(), 9);
    }

    #[test]
    fn static_targets_lose_nothing_to_lateness() {
        let sensors = vec![range(1.0, None); 3];
        let mut f = LifoDbf::new(0, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
        for k in 1..=6 {
            f.step(k, pair(0, k, (1.0, 1.0), &[]), &[]).expect("runs");
        }
        let cb = [pair(1, 1, (5.0, 5.0), &[(0, Reading::Scalar(3.0))])];
        f.step(7, pair(0, 7, (1.0, 1.0), &[]), &[&cb]).expect("runs");
        assert_eq!(f.losses(), Losses::default());
        let p = f.posterior(0).expect("one target");
        assert!(
            p.as_slice().iter().any(|&m| (m - p.as_slice()[0]).abs() > 1e-6),
            "reading was fused"
        );
    }

    #[test]
    fn each_target_uses_only_its_readings() {
        let sensors = vec![range(1.5, None), range(0.8, None)];
        let models = vec![TargetModel::STATIC, MOVING, TargetModel::STATIC];
        let mut all = LifoDbf::new(0, grid(), sensors.clone(), models.clone()).expect("valid");
        let mut only_first =
            LifoDbf::new(0, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
        let mut peer_cb: Vec<Pair> = Vec::new();
        for k in 1..=5 {
            let z = f64::from(k);
            let own_readings = [(0, Reading::Scalar(4.0 + z)), (1, Reading::Scalar(9.0 - z))];
            let own = pair(0, k, (2.0 + z, 3.0), &own_readings);
            let own_first = pair(0, k, (2.0 + z, 3.0), &own_readings[..1]);
            let peer_first: Vec<Pair> = peer_cb
                .iter()
                .map(|p| Pair { readings: p.readings[..1].to_vec(), ..p.clone() })
                .collect();
            all.step(k, own, &[&peer_cb]).expect("runs");
            only_first.step(k, own_first, &[&peer_first]).expect("runs");
            peer_cb = vec![pair(
                1,
                k,
                (15.0, 12.0 - z),
                &[(0, Reading::Scalar(7.0)), (1, Reading::Scalar(5.0))],
            )];
        }
        assert_eq!(all.posterior(0), only_first.posterior(0));
        assert_ne!(all.posterior(1), all.posterior(0));
        assert_eq!(all.posteriors().count(), 3);
        // Nobody read target 2: it keeps its prior.
        assert_eq!(all.posterior(2), Some(&Pdf::uniform(&grid())));
    }

    #[test]
    fn divergence_is_flagged_and_the_pdf_kept() {
        // Two sensors that see only 1 m around robots 18 m apart both
        // detect at the same step: no cell explains both.
        let sensors = vec![range(0.5, Some(1.0)), range(0.5, Some(1.0))];
        let mut f = LifoDbf::new(0, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
        f.step(1, pair(0, 1, (1.0, 1.0), &[]), &[]).expect("runs");
        let before = f.posterior(0).cloned();
        let cb = [pair(1, 1, (19.0, 19.0), &[(0, Reading::Scalar(0.5))])];
        let out =
            f.step(2, pair(0, 2, (1.0, 1.0), &[(0, Reading::Scalar(0.5))]), &[&cb]).expect("runs");
        assert_eq!(out.diverged, vec![true]);
        assert_eq!(f.posterior(0).cloned(), before);
        assert!(f.posterior(0).is_some_and(|p| p.as_slice().iter().all(|m| m.is_finite())));
    }

    #[test]
    fn refuses_bad_steps_and_bad_buffers() {
        let sensors = vec![range(1.0, None); 2];
        let mut f = LifoDbf::new(1, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
        assert!(matches!(
            f.step(1, pair(0, 1, (0.0, 0.0), &[]), &[]),
            Err(StepError::OwnPair { .. })
        ));
        assert!(matches!(
            f.step(1, pair(1, 2, (0.0, 0.0), &[]), &[]),
            Err(StepError::OwnPair { .. })
        ));
        f.step(2, pair(1, 2, (0.0, 0.0), &[]), &[]).expect("steps may skip");
        assert_eq!(
            f.step(2, pair(1, 2, (0.0, 0.0), &[]), &[]),
            Err(StepError::NotIncreasing { step: 2, last: 2 })
        );
        let from_future = [pair(0, 3, (0.0, 0.0), &[])];
        let unknown = [pair(5, 1, (0.0, 0.0), &[])];
        let fine = [pair(0, 2, (0.0, 0.0), &[(0, Reading::Planar(Vec2::new(1.0, 1.0)))])];
        let out =
            f.step(3, pair(1, 3, (0.0, 0.0), &[]), &[&from_future, &unknown, &fine]).expect("runs");
        assert_eq!(out.rejected_buffers, 2);
        assert_eq!(f.buffer().len(), 2);
        assert_eq!(f.rejected_readings(), 1, "a planar reading from a range sensor");
    }

    #[test]
    fn refuses_bad_construction() {
        let g = grid();
        assert_eq!(LifoDbf::new(0, g.clone(), vec![], vec![]).err(), Some(BuildError::NoAgents));
        assert!(matches!(
            LifoDbf::new(2, g.clone(), vec![range(1.0, None); 2], vec![]),
            Err(BuildError::OwnOutOfRange { own: 2, n: 2 })
        ));
        assert!(matches!(
            LifoDbf::new(0, g.clone(), vec![range(0.0, None)], vec![]),
            Err(BuildError::Sensor { agent: 0, .. })
        ));
        let bad_model = TargetModel { drift: Vec2::new(0.0, 0.0), sigma: -1.0 };
        assert!(matches!(
            LifoDbf::new(0, g.clone(), vec![range(1.0, None)], vec![bad_model]),
            Err(BuildError::Target { target: 0, .. })
        ));
        let mut f = LifoDbf::new(0, g, vec![range(1.0, None)], vec![MOVING]).expect("valid");
        assert!(matches!(f.set_prior(0, vec![0.0; 400]), Err(BuildError::Prior { .. })));
        assert_eq!(f.set_prior(1, vec![1.0; 400]), Err(BuildError::NoSuchTarget(1)));
        f.set_prior(0, vec![1.0; 400]).expect("valid prior");
        f.step(1, pair(0, 1, (0.0, 0.0), &[]), &[]).expect("runs");
        assert_eq!(f.set_prior(0, vec![1.0; 400]), Err(BuildError::AlreadyRunning(1)));
    }
}
