//! What an agent tells the orchestrator: that it is connected, and what it
//! measured and believes after each step.

use serde::{Deserialize, Serialize};

use crate::agent_to_agent::TargetReading;
use crate::model::EstimatorKind;
use crate::{Header, Pose, TargetId, Vec2};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Upward {
    /// Every port is open; the agent waits for step 1.
    Ready { header: Header, pid: u32 },
    Report(Report),
}

impl crate::Message for Upward {}

/// What arrived on the agent's subscriptions during one step and what
/// became of it. Dropped messages never reach a filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Inbox {
    /// Decoded, valid, over a link that was up: given to the estimators.
    pub accepted: u32,
    /// Valid, but the link from its sender was down.
    pub link_down: u32,
    /// Bytes that did not decode (garbage, wrong version, trailing bytes).
    pub undecodable: u32,
    /// Well-formed but from another swarm.
    pub foreign_swarm: u32,
    /// Sender id not the owner of the service it came on.
    pub wrong_sender: u32,
    /// A step other than the one expected.
    pub wrong_step: u32,
    /// Failed validation (NaN, id out of range, oversized, ...).
    pub invalid: u32,
    /// Neighbours whose message of the step before had still not come when
    /// the agent's bounded wait for it ended (a transport that does not
    /// order peers before ticks, Zenoh: `agent::peer_wait`); 0 over shared
    /// memory, where nothing waits. Not part of [`Inbox::rejected`]: these
    /// messages never arrived at all (protocol v9).
    pub never_came: u32,
}

impl Inbox {
    pub fn rejected(&self) -> u32 {
        self.undecodable + self.foreign_swarm + self.wrong_sender + self.wrong_step + self.invalid
    }
}

/// One estimator's belief about one target after the step (ALGORITHMS.md section 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub estimator: EstimatorKind,
    pub target: TargetId,
    pub map: Vec2,
    pub mean: Vec2,
    /// Posterior covariance, 2x2 row-major.
    pub cov: [f64; 4],
    pub entropy: f64,
    /// Mass of the cell that holds the true target position.
    pub true_cell_mass: f64,
    /// The filter found no cell consistent with the evidence and kept its
    /// previous PDF.
    pub diverged: bool,
    pub cb_pairs: u32,
    pub cb_bytes: u32,
    /// Steps the estimate's stored PDF lags behind this step (LIFO/FIFO).
    pub stored_lag: u32,
    /// Pairs this estimator lost or dropped so far (LIFO overwrites, a FIFO
    /// window).
    pub lost_pairs: u32,
    pub sent_bytes: u32,
    pub recv_bytes: u32,
    /// The full PDF, row-major `(ny, nx)`, when the tick asked for it.
    pub pdf: Option<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub header: Header,
    /// The pose the agent sensed from.
    pub pose: Pose,
    /// The agent's own readings of this step.
    pub readings: Vec<TargetReading>,
    pub estimates: Vec<Estimate>,
    pub inbox: Inbox,
    /// What the planner chose, for a robot with a mission.
    pub plan: Option<crate::planning::PlanReport>,
    /// What the robot read of and believes about people.
    pub people: Vec<crate::people::PersonReport>,
    /// A task run's robot: what it did (issue 16).
    /// Boxed to keep `Upward` small.
    pub teamwork: Option<Box<crate::teamwork::TeamworkReport>>,
}
