//! What the orchestrator tells an agent: once at launch ([`AgentSpec`],
//! written to the agent's stdin) and then once per step ([`Command`]).

use serde::{Deserialize, Serialize};

use crate::model::{EstimatorKind, FifoOptions, TargetModel};
use crate::planning::{Mission, Prior};
use crate::sensor::SensorSpec;
use crate::{AgentId, GridSpec, Header, Pose, Step, SwarmId, Vec2};

/// Capacities the transport must be built with; all processes of a run use
/// the same values because an iceoryx2 service's creator fixes them and an
/// opener that asks for more is refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TransportLimits {
    /// Upper bound on one encoded message, bytes.
    pub max_message_bytes: u32,
    /// Samples a subscriber can hold before the oldest is overwritten.
    pub subscriber_buffer: u32,
}

/// How the clock runs, which decides which messages an agent accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClockMode {
    /// Step `k` uses exactly the messages sent at step `k - 1`.
    Lockstep,
    /// Steps at a fixed rate; a late message is used at the first step it
    /// reaches.
    Realtime,
}

/// Everything an agent needs to know before its first step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSpec {
    pub swarm: SwarmId,
    pub agent: AgentId,
    /// Seeds the agent's own RNG together with `agent`.
    pub seed: u64,
    pub steps: Step,
    pub grid: GridSpec,
    /// The sensor of every robot, indexed by agent id (the agent's own
    /// included): a robot fuses others' readings with their models.
    pub sensors: Vec<SensorSpec>,
    /// One model per target, indexed by target id.
    pub targets: Vec<TargetModel>,
    pub estimators: Vec<EstimatorKind>,
    pub fifo: FifoOptions,
    pub clock: ClockMode,
    /// The first step this process takes: 1, or later for an agent
    /// restarted mid-run (it starts from its prior and catches up).
    pub first_step: Step,
    /// For a restarted agent: the last step its previous process reported
    /// (0 if none). The steps between it and `first_step` are ones at which
    /// no incarnation measured anything; FIFO files empty pairs for them so
    /// that the other robots' stored PDFs can move past them.
    pub previous_last_step: Step,
    /// CbDF: rounds of PDF exchange per step.
    pub cbdf_rounds: u32,
    pub limits: TransportLimits,
    /// The filters' initial belief about every target.
    pub prior: Prior,
    /// `Some`: this robot moves itself by its planner; `None`: it follows
    /// the orchestrator's script.
    pub mission: Option<Mission>,
    /// `Some`: this robot works with a simulated person (issue 16).
    pub teamwork: Option<crate::teamwork::TeamworkSpec>,
}

impl AgentSpec {
    pub fn n_agents(&self) -> usize {
        self.sensors.len()
    }
}

/// One step's instructions, on the agent's own command service.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Command {
    Tick(Tick),
    /// Finish cleanly: close ports and exit 0.
    Shutdown(Header),
}

/// Start step `header.step`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tick {
    pub header: Header,
    /// The agent's true pose for this step's sensing.
    pub pose: Pose,
    /// True target positions, indexed by target id; only the sensor model
    /// reads them.
    pub truth: Vec<Vec2>,
    /// Senders whose link to this agent was up at the previous step: their
    /// messages of that step are accepted, all others dropped.
    pub links_in: Vec<AgentId>,
    /// Agents this agent's message of this step will reach.
    pub links_out: Vec<AgentId>,
    /// Live agents whose links to this agent are up at this step: the
    /// neighbours a consensus round hears from.
    pub links_in_now: Vec<AgentId>,
    /// Send the full PDFs back in this step's report (for `pdf/`).
    pub want_pdf: bool,
    /// Where every obstacle is at this step, indexed like
    /// `Mission::obstacles` (empty for a scenario without obstacles).
    pub obstacles: Vec<Vec2>,
    /// Robots whose process is gone at this step, by id, each with the
    /// last step it reported: they make no pairs now, so a FIFO filter
    /// stops waiting for theirs (a restarted robot leaves this list).
    pub gone: Vec<Gone>,
    /// True positions of every person at the step's sensor samples
    /// (`people[p][j]`, in time order, the last at the step itself);
    /// only the sensor model reads them.
    pub people: Vec<Vec<Vec2>>,
    /// A task run's step (issue 16); boxed to keep `Command` small.
    pub teamwork: Option<Box<crate::teamwork::TeamworkTick>>,
}

/// A robot with no process, and the last step it reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Gone {
    pub agent: AgentId,
    pub last_step: Step,
}

impl crate::Message for Command {}
impl crate::Message for AgentSpec {}
