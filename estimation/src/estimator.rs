//! One shape for every estimator an agent can run side by side on the
//! same readings: take what arrived, fuse, say what to send, and, for those
//! that talk in rounds, share and mix. [`crate::kinds`] builds each kind.

use protocol::agent_to_agent::{Pair, Payload};
use protocol::model::EstimatorKind;
use protocol::{AgentId, Step, TargetId};

use crate::dbf::StepError;
use crate::filter::pdf::Pdf;
use crate::filter::PdfError;

/// Every estimator an agent runs has this shape. A step is `step` (fuse
/// what arrived with the own pair), then, for estimators that talk in
/// rounds (CbDF), `rounds()` rounds of `share` and `mix`; the DBFs have
/// none, and send their buffer once, at the end of the step (`payload`).
pub trait Estimator {
    fn kind(&self) -> EstimatorKind;
    /// Step `k`: `own` is this robot's pair of step `k`, `received` the
    /// payloads of this estimator's kind that arrived over up links.
    /// Returns, per target, whether the filter diverged (and kept its PDF).
    fn step(&mut self, k: Step, own: &Pair, received: &[&Payload]) -> Result<Vec<bool>, StepError>;
    /// What to send to the neighbours at the end of the step; `None` for
    /// an estimator that only talks in rounds.
    fn payload(&self) -> Option<Payload>;
    fn posterior(&self, target: TargetId) -> Option<&Pdf>;
    /// Pairs held in the communication buffer.
    fn cb_pairs(&self) -> usize {
        0
    }
    /// How many steps the stored PDF lags behind step `k`.
    fn stored_lag(&self, _k: Step) -> Step {
        0
    }
    /// Pairs lost (never fused) so far.
    fn lost_pairs(&self) -> u64 {
        0
    }
    /// Robots with no process at the coming step, each with the last step
    /// it reported (the orchestrator knows): an estimator that waits for
    /// every robot's pairs stops waiting for theirs.
    fn set_gone(&mut self, _gone: &[(AgentId, Step)]) {}
    /// Rounds of exchange after `step`, within the same step.
    fn rounds(&self) -> u32 {
        0
    }
    /// What to send in round `round` (1-based).
    fn share(&self, _round: u32) -> Option<Payload> {
        None
    }
    /// Round `round`: fuses what the neighbours sent in it, in the order
    /// given (by sender id, for determinism).
    fn mix(&mut self, _round: u32, _received: &[&Payload]) -> Result<(), PdfError> {
        Ok(())
    }
}
