//! Why a DBF (LIFO or FIFO) or its buffer could not be built or could not
//! run a step.

use protocol::{AgentId, Step, TargetId};

use crate::filter::{PdfError, PredictError};
use crate::sensor::SensorError;

/// A pair named a robot the swarm does not have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("pair of agent {agent} in a swarm of {n} robots")]
pub struct BufferError {
    pub agent: AgentId,
    pub n: usize,
}

/// [`LifoDbf::new`](super::LifoDbf::new), [`FifoDbf::new`](super::FifoDbf::new)
/// and their prior setters refused their inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// There are no sensors, hence no robots.
    #[error("a swarm needs at least one robot")]
    NoAgents,
    /// The own id is not one of the robots.
    #[error("own id {own} in a swarm of {n} robots")]
    OwnOutOfRange { own: AgentId, n: usize },
    /// More robots than an [`AgentId`] can name.
    #[error("{0} robots do not fit in an agent id")]
    TooManyAgents(usize),
    /// More targets than a [`TargetId`] can name.
    #[error("{0} targets do not fit in a target id")]
    TooManyTargets(usize),
    /// A robot's sensor spec is unusable.
    #[error("sensor of agent {agent}: {source}")]
    Sensor { agent: usize, source: SensorError },
    /// A target's motion model is unusable.
    #[error("model of target {target}: {source}")]
    Target { target: usize, source: PredictError },
    /// A prior for a target that does not exist.
    #[error("no target {0}")]
    NoSuchTarget(TargetId),
    /// A prior that does not fit the grid.
    #[error("prior of target {target}: {source}")]
    Prior { target: TargetId, source: PdfError },
    /// Priors can only be set before the first step.
    #[error("a prior cannot be set after step {0}")]
    AlreadyRunning(Step),
    /// A FIFO window of 0 steps would drop even the own pair of the step.
    #[error("a FIFO window must be at least one step")]
    ZeroWindow,
    /// Steps start at 1; a restarted agent's first step is later.
    #[error("first step 0: steps start at 1")]
    FirstStep,
}

/// [`LifoDbf::step`](super::LifoDbf::step) or
/// [`FifoDbf::step`](super::FifoDbf::step) refused to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StepError {
    /// Steps must increase (they may skip, never repeat or go back).
    #[error("step {step} after step {last}")]
    NotIncreasing { step: Step, last: Step },
    /// The own pair is not this robot's pair of this step.
    #[error("own pair of agent {agent} step {pair_step}, expected agent {own} step {step}")]
    OwnPair { own: AgentId, step: Step, agent: AgentId, pair_step: Step },
}
