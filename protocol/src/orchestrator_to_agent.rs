//! What the orchestrator tells an agent: once at launch ([`AgentSpec`],
//! written to the agent's stdin) and then once per step ([`Command`]).

use serde::{Deserialize, Serialize};

use crate::planning::{Mission, Prior};
use crate::sensor::SensorSpec;
use crate::{AgentId, GridSpec, Header, Pose, Step, SwarmId, Vec2};

/// Which distributed estimator an agent runs. Every agent of a swarm runs
/// the same list, so their buffers can be matched by kind.
///
/// Variant order is the wire format (postcard is positional): new kinds go
/// at the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum EstimatorKind {
    /// Latest-In-and-Full-Out with the grid filter (DBF.md section 3).
    Lifo,
    /// Full-In-and-Full-Out with track lists and the grid filter (section 4).
    Fifo,
    /// LIFO's buffers and fusion schedule with an SIR particle filter
    /// (dissertation Algorithm 1) in place of the grid filter.
    LifoPf,
    /// FIFO's buffers, track lists and fusion schedule with an SIR particle
    /// filter in place of the grid filter.
    FifoPf,
    /// Consensus on PDFs (DBF.md section 5): each robot fuses only its own
    /// reading, then averages its PDF with its neighbours' for a number of
    /// rounds every step.
    Cbdf,
}

impl EstimatorKind {
    pub const ALL: [EstimatorKind; 5] =
        [EstimatorKind::Lifo, EstimatorKind::Fifo, EstimatorKind::LifoPf, EstimatorKind::FifoPf, EstimatorKind::Cbdf];

    /// The name in configs, `estimates.csv` and `pdf/`.
    pub fn name(&self) -> &'static str {
        match self {
            EstimatorKind::Lifo => "lifo",
            EstimatorKind::Fifo => "fifo",
            EstimatorKind::LifoPf => "lifo-pf",
            EstimatorKind::FifoPf => "fifo-pf",
            EstimatorKind::Cbdf => "cbdf",
        }
    }

    /// Whether it exchanges FIFO buffers and track lists (and so takes
    /// [`FifoOptions`]).
    pub fn is_fifo(&self) -> bool {
        matches!(self, EstimatorKind::Fifo | EstimatorKind::FifoPf)
    }

    /// Whether its Bayes filter is the particle filter rather than the grid.
    pub fn is_particle(&self) -> bool {
        matches!(self, EstimatorKind::LifoPf | EstimatorKind::FifoPf)
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The filters' model of how a target moves from one step to the next:
/// `x(k+1) = x(k) + drift + w`, `w ~ N(0, sigma^2 I)`. A static target has
/// zero drift and zero sigma, which makes prediction the identity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetModel {
    pub drift: Vec2,
    pub sigma: f64,
}

impl TargetModel {
    pub const STATIC: TargetModel = TargetModel { drift: Vec2::new(0.0, 0.0), sigma: 0.0 };

    pub fn is_static(&self) -> bool {
        self.drift == Vec2::default() && self.sigma == 0.0
    }
}

/// Capacities the transport must be built with; all processes of a run use
/// the same values because the service creator fixes them (see
/// `shared/notes`).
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

/// FIFO options (DBF.md section 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FifoOptions {
    /// Remove pairs every robot holds or has fused (Algorithms 6-7).
    /// Theorem 3: the estimates are the same either way.
    pub trimming: bool,
    /// Remark 3: keep only pairs of the last `window` steps (off = `None`);
    /// dropped pairs are counted.
    pub window: Option<u32>,
}

impl Default for FifoOptions {
    fn default() -> Self {
        Self { trimming: true, window: None }
    }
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
}

impl crate::Message for Command {}
impl crate::Message for AgentSpec {}
