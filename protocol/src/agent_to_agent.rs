//! What robots send each other at the end of a step: one message per step on
//! the sender's own service, carrying one payload per estimator it runs.

use serde::{Deserialize, Serialize};

use crate::orchestrator_to_agent::EstimatorKind;
use crate::sensor::Reading;
use crate::{AgentId, Header, Pose, Step, TargetId};

/// A state-measurement pair: where robot `agent` was at step `step` and what
/// it read of each target then.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    pub agent: AgentId,
    pub step: Step,
    pub pose: Pose,
    pub readings: Vec<TargetReading>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetReading {
    pub target: TargetId,
    pub reading: Reading,
}

/// The communication buffer of one estimator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Payload {
    /// LIFO: at most one pair per robot, the latest the sender knows.
    Lifo(Vec<Pair>),
}

impl Payload {
    pub fn kind(&self) -> EstimatorKind {
        match self {
            Payload::Lifo(_) => EstimatorKind::Lifo,
        }
    }

    pub fn pairs(&self) -> &[Pair] {
        match self {
            Payload::Lifo(pairs) => pairs,
        }
    }
}

/// One robot's message of one step (`header.step` is the step at whose end
/// it was sent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentMessage {
    pub header: Header,
    pub payloads: Vec<Payload>,
}

impl crate::Message for AgentMessage {}
