//! One shape for every distributed estimator an agent can run side by side
//! on the same readings: take what arrived, fuse, say what to send.

use protocol::agent_to_agent::{Pair, Payload};
use protocol::orchestrator_to_agent::{AgentSpec, EstimatorKind};
use protocol::{Step, TargetId};

use crate::dbf::{BuildError, FifoDbf, Incoming, LifoDbf, StepError};
use crate::filter::grid::Grid;
use crate::filter::pdf::Pdf;

pub trait Estimator {
    fn kind(&self) -> EstimatorKind;
    /// Step `k`: `own` is this robot's pair of step `k`, `received` the
    /// payloads of this estimator's kind that arrived over up links.
    /// Returns, per target, whether the filter diverged (and kept its PDF).
    fn step(&mut self, k: Step, own: &Pair, received: &[&Payload]) -> Result<Vec<bool>, StepError>;
    /// What to send to the neighbours at the end of the step.
    fn payload(&self) -> Payload;
    fn posterior(&self, target: TargetId) -> Option<&Pdf>;
    /// Pairs held in the communication buffer.
    fn cb_pairs(&self) -> usize;
    /// How many steps the stored PDF lags behind step `k`.
    fn stored_lag(&self, k: Step) -> Step;
    /// Pairs lost (never fused) so far.
    fn lost_pairs(&self) -> u64;
}

/// Why an estimator could not be built from a spec.
#[derive(Debug, thiserror::Error)]
pub enum EstimatorError {
    #[error(transparent)]
    Build(#[from] BuildError),
}

/// The estimator `kind` for the agent of `spec`. LIFO needs nothing for a
/// restart (`spec.first_step > 1`): it starts from the prior and takes what
/// arrives. FIFO is told, so that it can catch up with what the others say
/// its previous incarnation had fused.
pub fn build(kind: EstimatorKind, spec: &AgentSpec, grid: &Grid) -> Result<Box<dyn Estimator>, EstimatorError> {
    Ok(match kind {
        EstimatorKind::Fifo => {
            let mut fifo = FifoDbf::new(
                spec.agent,
                grid.clone(),
                spec.sensors.clone(),
                spec.targets.clone(),
                spec.fifo,
                spec.first_step,
            )?;
            // Steps while no process of this robot ran: nobody will ever
            // have its pairs of them, so it says so with empty ones.
            if spec.first_step > 1 {
                fifo.fill_own_gap(spec.previous_last_step + 1..=spec.first_step - 1)?;
            }
            Box::new(Fifo(fifo))
        }
        EstimatorKind::Lifo => Box::new(Lifo(LifoDbf::new(
            spec.agent,
            grid.clone(),
            spec.sensors.clone(),
            spec.targets.clone(),
        )?)),
    })
}

struct Lifo(LifoDbf);

impl Estimator for Lifo {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::Lifo
    }

    fn step(&mut self, k: Step, own: &Pair, received: &[&Payload]) -> Result<Vec<bool>, StepError> {
        let cbs: Vec<&[Pair]> = received.iter().map(|p| p.pairs()).collect();
        Ok(self.0.step(k, own.clone(), &cbs)?.diverged)
    }

    fn payload(&self) -> Payload {
        Payload::Lifo(self.0.outgoing())
    }

    fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.0.posterior(target)
    }

    fn cb_pairs(&self) -> usize {
        self.0.buffer().len()
    }

    fn stored_lag(&self, k: Step) -> Step {
        k.saturating_sub(self.0.stored_time())
    }

    fn lost_pairs(&self) -> u64 {
        self.0.lost_pairs()
    }
}

struct Fifo(FifoDbf);

impl Estimator for Fifo {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::Fifo
    }

    /// Payloads of another kind are skipped (the runtime passes only FIFO
    /// ones).
    fn step(&mut self, k: Step, own: &Pair, received: &[&Payload]) -> Result<Vec<bool>, StepError> {
        let incoming: Vec<Incoming<'_>> = received
            .iter()
            .filter_map(|p| match p {
                Payload::Fifo { pairs, track_list } => Some(Incoming { pairs, track_list }),
                Payload::Lifo(_) => None,
            })
            .collect();
        Ok(self.0.step(k, own.clone(), &incoming)?.diverged)
    }

    fn payload(&self) -> Payload {
        self.0.payload()
    }

    fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.0.posterior(target)
    }

    fn cb_pairs(&self) -> usize {
        self.0.buffer().len()
    }

    fn stored_lag(&self, k: Step) -> Step {
        k.saturating_sub(self.0.stored_time())
    }

    fn lost_pairs(&self) -> u64 {
        self.0.lost_pairs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::orchestrator_to_agent::{ClockMode, FifoOptions, TargetModel, TransportLimits};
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
            limits: TransportLimits { max_message_bytes: 1 << 20, subscriber_buffer: 4 },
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
            let from_peer = peer.payload();
            let lifo_stray = Payload::Lifo(vec![pair(1, 1)]);
            let received: Vec<&Payload> =
                if k > 1 { vec![&from_peer, &lifo_stray] } else { vec![] };
            assert_eq!(fifo.step(k, &pair(0, k), &received).expect("runs"), vec![false]);
            peer.step(k, &pair(1, k), &[]).expect("runs");
        }
        let rows = match fifo.payload() {
            Payload::Fifo { track_list, .. } => track_list.len(),
            Payload::Lifo(_) => 0,
        };
        assert_eq!(rows, 2, "one TL row per robot");
        assert_eq!(fifo.stored_lag(3), 1, "time 2 is complete, time 3 is not");
        assert_eq!(fifo.lost_pairs(), 0);
        assert!(fifo.cb_pairs() >= 2);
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
