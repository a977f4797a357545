//! `swarm ctl` to a running orchestrator, over the run's control socket:
//! one [`ControlRequest`] per connection, answered by one [`ControlReply`].
//! Frames are the codec's bytes behind a little-endian `u32` length.
//!
//! [`Action`] is also what a scenario schedules, so a live command and a
//! scheduled one mean exactly the same.

use serde::{Deserialize, Serialize};

use crate::{AgentId, Step};

/// Something done to a running swarm. Links are directed `from -> to`;
/// `oneway: false` means both directions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Action {
    LinkDown { a: AgentId, b: AgentId, oneway: bool },
    LinkUp { a: AgentId, b: AgentId, oneway: bool },
    /// Every link to and from `agent` down.
    Isolate { agent: AgentId },
    /// Only links inside a group stay up; robots in no group are isolated.
    Partition { groups: Vec<Vec<AgentId>> },
    /// Undo every link-down, isolation and partition (loss stays).
    Heal,
    /// Drop each message on the link `a -> b` (both ways unless `oneway`),
    /// or on every link when `link` is `None`, with probability `p`.
    Loss { p: f64, link: Option<(AgentId, AgentId)>, oneway: bool },
    /// SIGKILL the agent's process.
    Kill { agent: AgentId },
    /// Start a new process for an agent that is gone.
    Restart { agent: AgentId },
    Pause,
    Resume,
    /// Change nothing; reply with [`Status`].
    Status,
}

impl Action {
    /// The name used in `swarm ctl`, configs and `events.jsonl`.
    pub fn name(&self) -> &'static str {
        match self {
            Action::LinkDown { .. } => "link-down",
            Action::LinkUp { .. } => "link-up",
            Action::Isolate { .. } => "isolate",
            Action::Partition { .. } => "partition",
            Action::Heal => "heal",
            Action::Loss { .. } => "loss",
            Action::Kill { .. } => "kill",
            Action::Restart { .. } => "restart",
            Action::Pause => "pause",
            Action::Resume => "resume",
            Action::Status => "status",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlRequest {
    pub action: Action,
}

/// Where a running swarm is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// The last step started (0 before the first).
    pub step: Step,
    pub steps: Step,
    pub paused: bool,
    pub live: Vec<AgentId>,
    /// Directed links up at `step`.
    pub links_up: Vec<(AgentId, AgentId)>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ControlReply {
    /// Accepted; it takes effect at step `effective_step`.
    Accepted { effective_step: Step },
    /// Refused, with the reason; the run goes on unchanged.
    Refused { reason: String },
    Status(Status),
}

impl crate::Message for ControlRequest {}
impl crate::Message for ControlReply {}

/// Largest control frame accepted (a partition of thousands of robots fits).
pub const MAX_FRAME: u32 = 1 << 20;
