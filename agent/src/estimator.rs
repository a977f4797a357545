//! One shape for every distributed estimator an agent can run side by side
//! on the same readings: take what arrived, fuse, say what to send.

use protocol::agent_to_agent::{Pair, Payload};
use protocol::orchestrator_to_agent::{AgentSpec, EstimatorKind};
use protocol::{Step, TargetId};

use crate::dbf::{BuildError, LifoDbf, StepError};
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
    #[error("estimator {0:?} is not available in this build")]
    NotAvailable(EstimatorKind),
}

pub fn build(kind: EstimatorKind, spec: &AgentSpec, grid: &Grid) -> Result<Box<dyn Estimator>, EstimatorError> {
    Ok(match kind {
        EstimatorKind::Fifo => return Err(EstimatorError::NotAvailable(kind)),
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
