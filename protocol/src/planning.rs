//! What a planning robot is told about itself and its world (ALGORITHMS.md section 8):
//! its kinematics and bounds, its planner, the obstacles, the prior. Robots
//! without a [`Mission`] follow their scripted paths.
//!
//! Variant and field order is the wire format (postcard is positional).

use serde::{Deserialize, Serialize};

use crate::model::EstimatorKind;
use crate::{Pose, Vec2};

/// Robot kinematics (dissertation section 2.3.1), forward Euler with `dt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RobotModel {
    /// Eq. 2.12: state `(x, y, theta, v)`, input `(omega, a)`.
    Unicycle,
    /// Eq. 2.13: state `(x, y, theta)`, input `(v, omega)`.
    SimpleUnicycle,
}

impl RobotModel {
    pub fn name(&self) -> &'static str {
        match self {
            RobotModel::Unicycle => "unicycle",
            RobotModel::SimpleUnicycle => "simple_unicycle",
        }
    }
}

/// Bounds on speed and inputs; `omega` is in `[-omega_max, omega_max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotLimits {
    pub v_min: f64,
    pub v_max: f64,
    pub a_min: f64,
    pub a_max: f64,
    pub omega_max: f64,
}

impl Default for RobotLimits {
    /// Section 4.2.4.
    fn default() -> Self {
        Self { v_min: 0.0, v_max: 3.0, a_min: -3.0, a_max: 1.0, omega_max: std::f64::consts::FRAC_PI_4 }
    }
}

/// A robot that moves itself.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotKinematics {
    pub model: RobotModel,
    pub limits: RobotLimits,
    /// Seconds per step.
    pub dt: f64,
    /// Pose at step 1.
    pub start: Pose,
}

/// Options of the sequential quadratic programming both planners use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SqpOptions {
    pub max_iterations: u32,
    pub tolerance: f64,
    /// A solve that runs longer falls back (wall clock: 0 = no limit).
    /// Off by default: a wall-clock limit makes the record depend on the
    /// machine's load; the iteration limit bounds the work instead.
    pub time_limit_ms: u32,
}

impl Default for SqpOptions {
    fn default() -> Self {
        Self { max_iterations: 20, tolerance: 1e-4, time_limit_ms: 0 }
    }
}

/// The Kalman filter of Planner A (Eq. 4.3): `x(k+1) = A x(k) + Bu + w`,
/// `w ~ N(0, Q)`; the measurement noise `R` is the sensor's `cov`, `C = I`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KalmanSpec {
    /// 2x2 row-major.
    pub a: [f64; 4],
    pub bu: Vec2,
    pub q: [f64; 4],
    /// The initial estimate.
    pub mean: Vec2,
    pub cov: [f64; 4],
}

/// Planner A (section 4.2): a moving target, a sector sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingSpec {
    pub horizon: u32,
    /// Weight of `tr(P)`.
    pub w1: f64,
    /// Weight of the squared distance to the predicted target.
    pub w2: f64,
    /// Shape of the smooth detection weight (Eq. 4.5).
    pub alpha1: f64,
    pub alpha2: f64,
    pub kalman: KalmanSpec,
    /// The distance term is to the point this far ahead of the robot, m
    /// (0: Eq. 4.4 literally, to the robot itself).
    pub lookahead: f64,
    /// Whether the Kalman filter takes a miss as evidence (false: Eq. 4.3
    /// literally, a miss only predicts).
    pub kalman_misses: bool,
}

/// How many mixture components Planner B fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Components {
    Fixed(u32),
    /// Chosen by the fit's criterion, at most this many.
    Auto { max: u32 },
}

/// Planner B (section 4.3): a static target, a binary sensor, obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchSpec {
    pub horizon: u32,
    /// Weights of non-detection, collision barrier and terminal cost.
    pub w1: f64,
    pub w2: f64,
    pub w3: f64,
    /// The terminal cost counts only while `J_pnd` is below this.
    pub pnd_threshold: f64,
    /// Closest the robot may come to an obstacle's boundary, metres.
    pub safe_distance: f64,
    pub components: Components,
    /// The search ends when the posterior covariance's spectral norm is
    /// below this, m^2.
    pub stop_cov_norm: f64,
    /// Whose posterior the planner plans on.
    pub estimator: EstimatorKind,
    /// When the terminal cost is on.
    pub terminal_rule: TerminalRule,
    /// The collision barrier's form.
    pub barrier: BarrierForm,
    /// Whether each plan's first step must leave an evasive manoeuvre.
    pub safety_layer: bool,
}

/// When Planner B's terminal cost (distance to the MAP) counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TerminalRule {
    /// While `J_pnd` is below `pnd_threshold` (section 4.3.2's rule), or
    /// above 0.99, where nothing is within reach and only the MAP pulls the
    /// robot out of a searched-out region.
    Project,
    /// Only while `J_pnd` is below `pnd_threshold`: the dissertation's rule.
    Literal,
}

/// Planner B's collision barrier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BarrierForm {
    /// Zero with zero slope 2 m beyond the safe distance: far obstacles do
    /// not steer the search.
    Truncated,
    /// `-ln(h)` everywhere: Eq. 4.10 as written.
    Plain,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PlannerSpec {
    Tracking(TrackingSpec),
    Search(SearchSpec),
    /// Section 5.3.4: follow a person.
    Follow(crate::people::FollowSpec),
}

impl PlannerSpec {
    pub fn name(&self) -> &'static str {
        match self {
            PlannerSpec::Tracking(_) => "tracking",
            PlannerSpec::Search(_) => "search",
            PlannerSpec::Follow(_) => "follow",
        }
    }

    pub fn horizon(&self) -> u32 {
        match self {
            PlannerSpec::Tracking(t) => t.horizon,
            PlannerSpec::Search(s) => s.horizon,
            PlannerSpec::Follow(f) => f.horizon,
        }
    }
}

/// An obstacle's outline, centred on its position; rectangles are
/// axis-aligned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ObstacleShape {
    Circle { radius: f64 },
    Rectangle { width: f64, height: f64 },
}

/// What a robot knows of an obstacle before it starts; where it is comes
/// with every tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObstacleSpec {
    pub shape: ObstacleShape,
    pub moving: bool,
}

/// A planning robot's mission: how it moves, how it plans, what is in
/// the way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mission {
    pub kinematics: RobotKinematics,
    pub planner: PlannerSpec,
    pub sqp: SqpOptions,
    /// Indexed like `Tick::obstacles`.
    pub obstacles: Vec<ObstacleSpec>,
}

/// One component of a Gaussian-mixture prior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PriorComponent {
    pub weight: f64,
    pub mean: Vec2,
    /// 2x2 row-major.
    pub cov: [f64; 4],
}

/// The filters' initial belief about every target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Prior {
    Uniform,
    /// Weights sum to 1.
    Mixture(Vec<PriorComponent>),
}

/// What the planner did at one step (in the agent's report).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanReport {
    /// The pose the robot drives to for the next step.
    pub next: Pose,
    /// Speed after the step (the unicycle's state; the commanded speed of
    /// the simple unicycle).
    pub speed: f64,
    /// The input applied: `(omega, a)` or `(v, omega)`.
    pub input: [f64; 2],
    /// Planned positions for steps `k+1..=k+H`.
    pub planned: Vec<Vec2>,
    pub objective: f64,
    /// `None`: solved; otherwise why it fell back.
    pub fallback: Option<String>,
    pub iterations: u32,
    /// Wall time of the solve, microseconds (for reporting only).
    pub solve_us: u32,
    /// Fallbacks so far.
    pub fallbacks: u32,
    /// Planner A: the Kalman estimate after this step's update.
    pub kalman: Option<KalmanState>,
    /// Planner B: the probability of no detection over the chosen plan.
    pub pnd: Option<f64>,
    /// Planner B: mixture components fitted this step.
    pub components: u32,
    /// Planner B: the search's stopping rule holds.
    pub localised: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KalmanState {
    pub mean: Vec2,
    pub cov: [f64; 4],
}
