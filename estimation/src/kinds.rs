//! Every estimator kind, built from an agent's spec: LIFO and FIFO on the
//! grid or the particle filter (adapted here to [`Estimator`]), and CbDF.

use protocol::agent_to_agent::{Pair, Payload, TrackRow};
use protocol::model::EstimatorKind;
use protocol::orchestrator_to_agent::AgentSpec;
use protocol::planning::Prior;
use protocol::{AgentId, Step, TargetId};

use crate::consensus::{Cbdf, CbdfError};
use crate::dbf::{BuildError, FifoDbf, Incoming, LifoDbf, StepError};
use crate::estimator::Estimator;
use crate::filter::grid::Grid;
use crate::filter::prior::mixture_weights;
use crate::filter::pdf::Pdf;

use crate::filter::{BayesFilter, GridFilter, ParticleFilter, ParticleParams, DEFAULT_PARTICLES};

/// Why an estimator could not be built from a spec.
#[derive(Debug, thiserror::Error)]
pub enum EstimatorError {
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error("consensus: {0}")]
    Cbdf(#[from] CbdfError),
}

/// The random streams of the particle-filter estimators, mixed with the run
/// seed and the agent id ([`ParticleParams::new`]). Arbitrary 64-bit
/// constants, one per kind, so that an agent's LIFO-PF and FIFO-PF (and its
/// sensor) never draw the same noise.
const LIFO_PF_STREAM: u64 = 0x3C6E_F372_FE94_F82B;
const FIFO_PF_STREAM: u64 = 0xA54F_F53A_5F1D_36F1;

/// The estimator `kind` for the agent of `spec`. LIFO needs nothing for a
/// restart (`spec.first_step > 1`): it starts from the prior and takes what
/// arrives. FIFO is told, so that it can catch up with what the others say
/// its previous incarnation had fused.
///
/// The particle-filter kinds run [`DEFAULT_PARTICLES`] particles per
/// target until the scenario says how many.
pub fn build(kind: EstimatorKind, spec: &AgentSpec, grid: &Grid) -> Result<Box<dyn Estimator>, EstimatorError> {
    let particles = |stream| ParticleParams::new(DEFAULT_PARTICLES, spec.seed, spec.agent, stream);
    Ok(match kind {
        EstimatorKind::Cbdf => Box::new(Cbdf::new(spec, grid)?),
        EstimatorKind::Lifo => Box::new(Lifo { dbf: lifo::<GridFilter>(spec, grid, &())?, kind }),
        EstimatorKind::Fifo => Box::new(Fifo { dbf: fifo::<GridFilter>(spec, grid, &())?, kind }),
        EstimatorKind::LifoPf => {
            Box::new(Lifo { dbf: lifo::<ParticleFilter>(spec, grid, &particles(LIFO_PF_STREAM))?, kind })
        }
        EstimatorKind::FifoPf => {
            Box::new(Fifo { dbf: fifo::<ParticleFilter>(spec, grid, &particles(FIFO_PF_STREAM))?, kind })
        }
    })
}

fn lifo<F: BayesFilter>(spec: &AgentSpec, grid: &Grid, params: &F::Params) -> Result<LifoDbf<F>, BuildError> {
    let mut lifo = LifoDbf::with_filter(spec.agent, grid.clone(), spec.sensors.clone(), spec.targets.clone(), params)?;
    for_each_prior(spec, grid, |t, w| lifo.set_prior(t, w))?;
    Ok(lifo)
}

/// Calls `set` with the prior's weights for every target, unless the prior
/// is the uniform one the filters start from.
fn for_each_prior(
    spec: &AgentSpec,
    grid: &Grid,
    mut set: impl FnMut(TargetId, Vec<f64>) -> Result<(), BuildError>,
) -> Result<(), BuildError> {
    let Prior::Mixture(components) = &spec.prior else { return Ok(()) };
    let weights = mixture_weights(grid, components);
    (0..spec.targets.len()).try_for_each(|t| set(TargetId::try_from(t).unwrap_or(TargetId::MAX), weights.clone()))
}

fn fifo<F: BayesFilter>(spec: &AgentSpec, grid: &Grid, params: &F::Params) -> Result<FifoDbf<F>, BuildError> {
    let mut fifo = FifoDbf::with_filter(
        spec.agent,
        grid.clone(),
        spec.sensors.clone(),
        spec.targets.clone(),
        spec.fifo,
        spec.first_step,
        params,
    )?;
    for_each_prior(spec, grid, |t, w| fifo.set_prior(t, w))?;
    // Steps while no process of this robot ran: nobody will ever have its
    // pairs of them, so it says so with empty ones.
    if spec.first_step > 1 {
        fifo.fill_own_gap(spec.previous_last_step + 1..=spec.first_step - 1)?;
    }
    Ok(fifo)
}

/// LIFO-DBF on either Bayes filter; `kind` says which, and so which
/// payload variant it speaks.
struct Lifo<F: BayesFilter> {
    dbf: LifoDbf<F>,
    kind: EstimatorKind,
}

impl<F: BayesFilter> Estimator for Lifo<F> {
    fn kind(&self) -> EstimatorKind {
        self.kind
    }

    fn step(&mut self, k: Step, own: &Pair, received: &[&Payload]) -> Result<Vec<bool>, StepError> {
        let cbs: Vec<&[Pair]> = received.iter().map(|p| p.pairs()).collect();
        Ok(self.dbf.step(k, own.clone(), &cbs)?.diverged)
    }

    fn payload(&self) -> Option<Payload> {
        let pairs = self.dbf.outgoing();
        Some(match self.kind {
            EstimatorKind::LifoPf => Payload::LifoPf(pairs),
            _ => Payload::Lifo(pairs),
        })
    }

    fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.dbf.posterior(target)
    }

    fn cb_pairs(&self) -> usize {
        self.dbf.buffer().len()
    }

    fn stored_lag(&self, k: Step) -> Step {
        k.saturating_sub(self.dbf.stored_time())
    }

    fn lost_pairs(&self) -> u64 {
        self.dbf.lost_pairs()
    }
}

/// FIFO-DBF on either Bayes filter; `kind` says which, and so which
/// payload variant it speaks.
struct Fifo<F: BayesFilter> {
    dbf: FifoDbf<F>,
    kind: EstimatorKind,
}

impl<F: BayesFilter> Estimator for Fifo<F> {
    fn kind(&self) -> EstimatorKind {
        self.kind
    }

    fn set_gone(&mut self, gone: &[(AgentId, Step)]) {
        self.dbf.set_gone(gone);
    }

    /// Payloads without a track list (LIFO ones) are skipped; the runtime
    /// passes only this kind's.
    fn step(&mut self, k: Step, own: &Pair, received: &[&Payload]) -> Result<Vec<bool>, StepError> {
        let incoming: Vec<Incoming<'_>> = received
            .iter()
            .filter_map(|p| Some(Incoming { pairs: p.pairs(), track_list: p.track_list()? }))
            .collect();
        Ok(self.dbf.step(k, own.clone(), &incoming)?.diverged)
    }

    fn payload(&self) -> Option<Payload> {
        let (pairs, track_list): (Vec<Pair>, Vec<TrackRow>) = self.dbf.outgoing();
        Some(match self.kind {
            EstimatorKind::FifoPf => Payload::FifoPf { pairs, track_list },
            _ => Payload::Fifo { pairs, track_list },
        })
    }

    fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.dbf.posterior(target)
    }

    fn cb_pairs(&self) -> usize {
        self.dbf.buffer().len()
    }

    fn stored_lag(&self, k: Step) -> Step {
        k.saturating_sub(self.dbf.stored_time())
    }

    fn lost_pairs(&self) -> u64 {
        self.dbf.lost_pairs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::model::{FifoOptions, TargetModel};
    use protocol::orchestrator_to_agent::{ClockMode, TransportLimits};
    use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
    use protocol::{GridSpec, Pose, SwarmId};

    fn spec(agent: u16, fifo: FifoOptions, first_step: Step) -> AgentSpec {
        AgentSpec {
            swarm: SwarmId(1),
            agent,
            seed: 3,
            steps: 10,
            grid: GridSpec { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0, nx: 10, ny: 10 },
            sensors: vec![
                SensorSpec {
                    model: SensorModel::Range { sigma: 1.0 },
                    domain: SensorDomain::default(),
                };
                2
            ],
            targets: vec![TargetModel::STATIC],
            estimators: EstimatorKind::ALL.to_vec(),
            fifo,
            clock: ClockMode::Lockstep,
            first_step,
            previous_last_step: 0,
            cbdf_rounds: 10,
            limits: TransportLimits { max_message_bytes: 1 << 20, subscriber_buffer: 4 },
        prior: protocol::planning::Prior::Uniform,
        mission: None,
        teamwork: None,
        }
    }

    fn pair(agent: u16, step: Step) -> Pair {
        Pair { agent, step, pose: Pose::default(), readings: vec![] }
    }

    #[test]
    fn builds_both_kinds_and_fifo_speaks_fifo() {
        let s = spec(0, FifoOptions::default(), 1);
        let grid = Grid::new(s.grid).expect("valid grid");
        let mut peer = build(EstimatorKind::Fifo, &spec(1, FifoOptions::default(), 1), &grid)
            .expect("builds");
        let mut fifo = build(EstimatorKind::Fifo, &s, &grid).expect("builds");
        let lifo = build(EstimatorKind::Lifo, &s, &grid).expect("builds");
        assert_eq!((fifo.kind(), lifo.kind()), (EstimatorKind::Fifo, EstimatorKind::Lifo));
        for k in 1..=3 {
            let from_peer = peer.payload().expect("FIFO sends its buffer");
            let lifo_stray = Payload::Lifo(vec![pair(1, 1)]);
            let received: Vec<&Payload> =
                if k > 1 { vec![&from_peer, &lifo_stray] } else { vec![] };
            assert_eq!(fifo.step(k, &pair(0, k), &received).expect("runs"), vec![false]);
            peer.step(k, &pair(1, k), &[]).expect("runs");
        }
        let rows = fifo.payload().and_then(|p| p.track_list().map(<[TrackRow]>::len)).unwrap_or(0);
        assert_eq!(rows, 2, "one TL row per robot");
        assert_eq!(fifo.stored_lag(3), 1, "time 2 is complete, time 3 is not");
        assert_eq!(fifo.lost_pairs(), 0);
        assert!(fifo.cb_pairs() >= 2);
    }

    /// Every kind builds; each speaks its own payload variant, so that the
    /// runtime's routing by `Payload::kind` hands it only its own kind's.
    #[test]
    fn every_kind_builds_and_speaks_its_own_payload() {
        let s = spec(0, FifoOptions::default(), 1);
        let grid = Grid::new(s.grid).expect("valid grid");
        let cbdf = build(EstimatorKind::Cbdf, &s, &grid).expect("builds");
        assert_eq!((cbdf.kind(), cbdf.rounds()), (EstimatorKind::Cbdf, 10));
        assert!(cbdf.payload().is_none(), "CbDF talks in rounds only");
        assert_eq!(cbdf.share(3).map(|p| p.kind()), Some(EstimatorKind::Cbdf));
        for kind in EstimatorKind::ALL.into_iter().filter(|&k| k != EstimatorKind::Cbdf) {
            let mut peer = build(kind, &spec(1, FifoOptions::default(), 1), &grid).expect("builds");
            let mut est = build(kind, &s, &grid).expect("builds");
            assert_eq!(est.kind(), kind);
            assert_eq!(est.rounds(), 0, "the DBFs have no rounds");
            for k in 1..=3 {
                let from_peer = peer.payload().expect("a DBF sends its buffer");
                assert_eq!(from_peer.kind(), kind);
                let received: Vec<&Payload> = if k > 1 { vec![&from_peer] } else { vec![] };
                assert_eq!(est.step(k, &pair(0, k), &received).expect("runs"), vec![false]);
                peer.step(k, &pair(1, k), &[]).expect("runs");
            }
            let payload = est.payload().expect("a DBF sends its buffer");
            assert_eq!(payload.kind(), kind);
            assert_eq!(payload.track_list().is_some(), kind.is_fifo());
            let pdf = est.posterior(0).expect("one target");
            assert!((pdf.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(est.cb_pairs() >= 2, "own and peer's pairs, {kind:?}");
            assert_eq!(est.lost_pairs(), 0);
        }
    }

    /// The particle estimators' noise is a function of the spec: the same
    /// spec gives the same PDFs bit for bit, another seed other ones.
    #[test]
    fn particle_estimators_are_seeded_by_the_spec() {
        let run = |seed: u64, kind: EstimatorKind| {
            let mut s = spec(0, FifoOptions::default(), 1);
            s.seed = seed;
            let grid = Grid::new(s.grid).expect("valid grid");
            let mut est = build(kind, &s, &grid).expect("builds");
            let mut own = pair(0, 1);
            own.readings = vec![protocol::agent_to_agent::TargetReading {
                target: 0,
                reading: protocol::sensor::Reading::Scalar(3.0),
            }];
            est.step(1, &own, &[]).expect("runs");
            est.posterior(0).expect("one target").clone()
        };
        for kind in [EstimatorKind::LifoPf, EstimatorKind::FifoPf] {
            assert_eq!(run(3, kind), run(3, kind));
            assert_ne!(run(3, kind), run(4, kind));
        }
        assert_ne!(run(3, EstimatorKind::LifoPf), run(3, EstimatorKind::FifoPf), "own streams");
    }

    #[test]
    fn fifo_options_are_checked() {
        let s = spec(0, FifoOptions { trimming: true, window: Some(0) }, 1);
        let grid = Grid::new(s.grid).expect("valid grid");
        assert!(matches!(
            build(EstimatorKind::Fifo, &s, &grid),
            Err(EstimatorError::Build(BuildError::ZeroWindow))
        ));
    }
}
