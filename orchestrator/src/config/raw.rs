//! Stage one: the config file as written. Every table refuses unknown keys
//! so a typo is an error, not a silently ignored setting. Numbers a user
//! could get out of range (counts, ids) are read as `i64` so that
//! validation, not the TOML reader, can say what range they must be in.
//! Kind-dependent tables (sensor, motion, network) are flat: every key is
//! optional here and [`super::validate`] says which keys a kind needs and
//! which it does not take.

use serde::Deserialize;

/// A point or a vector, `[x, y]`.
pub(crate) type RawPoint = [f64; 2];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConfig {
    pub name: Option<String>,
    pub run: RawRun,
    pub field: RawField,
    pub network: RawNetwork,
    pub estimation: Option<RawEstimation>,
    pub record: Option<RawRecord>,
    /// `[[targets]]`; absence is reported as "at least one target", which
    /// says more than serde's "missing field".
    #[serde(default)]
    pub targets: Vec<RawTarget>,
    #[serde(default)]
    pub robots: Vec<RawRobot>,
    /// `[[actions]]`: scheduled faults and commands.
    #[serde(default)]
    pub actions: Vec<RawAction>,
    /// How robots with `motion.kind = "planned"` move and plan.
    pub planning: Option<RawPlanning>,
    #[serde(default)]
    pub obstacles: Vec<RawObstacle>,
    pub supervision: Option<RawSupervision>,
    /// `[zenoh]`: where the run's router listens (a swarm across hosts).
    pub zenoh: Option<RawZenoh>,
    /// `[[hosts]]`: which robots run where, and how to start them there.
    #[serde(default)]
    pub hosts: Vec<RawHost>,
    /// `[people]`: a person walking a generated cluttered field (chapter 5).
    pub people: Option<RawPeople>,
    /// `[tasks]`: a task run with a simulated person (issue 16).
    pub tasks: Option<super::tasks::RawTasks>,
}

/// `[zenoh]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawZenoh {
    /// `tcp/ADDRESS:PORT` of the orchestrator's machine.
    pub listen: String,
}

/// One `[[hosts]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHost {
    pub name: String,
    pub robots: Vec<i64>,
    /// argv prefix, e.g. `["ssh", "robot-b"]`.
    pub launcher: Option<Vec<String>>,
    /// What this host's agents connect to.
    pub endpoint: Option<String>,
    /// The agent program's path there.
    pub program: Option<String>,
}

/// `[people]`: what section 5.4.1 generates from the run seed.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPeople {
    /// Generated obstacles (circles and rectangles), default 7.
    pub obstacles: Option<i64>,
    /// Destinations walked to in turn, default 5.
    pub destinations: Option<i64>,
    /// `[low, high]` walking speed, m/s, default [1, 1.5].
    pub speed: Option<RawPoint>,
    /// Sensor samples per step, default 10 (20 Hz at dt = 0.5).
    pub samples: Option<i64>,
}

/// `[planning] person_filter`: the person filters' noise.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPersonFilter {
    pub accel: Option<f64>,
    pub turn: Option<f64>,
    pub mismatch: Option<f64>,
    pub meas: Option<f64>,
    pub stay: Option<f64>,
}

/// `[supervision]`: what happens to a failed agent process.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSupervision {
    /// "never" or "on-failure"
    pub restart: Option<String>,
    /// on-failure: restarts per robot
    pub max_restarts: Option<i64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRun {
    pub steps: i64,
    pub seed: Option<u64>,
    pub clock: Option<String>,
    /// Steps per second.
    pub rate: Option<f64>,
    pub step_timeout_ms: Option<i64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawField {
    /// `[x_min, x_max]`, metres.
    pub x: RawPoint,
    /// `[y_min, y_max]`, metres.
    pub y: RawPoint,
    pub nx: i64,
    pub ny: i64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawNetwork {
    pub topology: String,
    /// star
    pub hub: Option<i64>,
    /// grid
    pub cols: Option<i64>,
    /// random_geometric
    pub radius: Option<f64>,
    /// explicit
    pub links: Option<Vec<[i64; 2]>>,
    /// explicit, switching, schedule
    pub directed: Option<bool>,
    /// switching: a preset's name or a list of graphs
    pub graphs: Option<RawGraphs>,
    /// switching
    pub dwell: Option<i64>,
    /// switching
    pub order: Option<String>,
    /// switching
    pub seed: Option<u64>,
    /// schedule
    pub schedule: Option<Vec<RawScheduleEntry>>,
    /// any topology: per-link loss probability
    pub loss: Option<f64>,
    /// any topology, with `loss`
    pub loss_seed: Option<u64>,
}

/// `graphs = "fig3.12"` or `graphs = [[[0, 1], [2, 3]], [[1, 2]]]`. A value
/// that is neither gets the message in `super::plain_words`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawGraphs {
    Preset(String),
    List(Vec<Vec<[i64; 2]>>),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScheduleEntry {
    pub from: i64,
    pub links: Vec<[i64; 2]>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEstimation {
    pub estimators: Option<Vec<String>>,
    pub prior: Option<RawPrior>,
    pub fifo: Option<RawFifo>,
    pub cbdf: Option<RawCbdf>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCbdf {
    pub rounds: Option<i64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFifo {
    pub trimming: Option<bool>,
    pub window: Option<i64>,
}

/// One `[[actions]]` entry; which keys an action takes is checked in
/// `super::actions`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAction {
    pub at: i64,
    #[serde(rename = "do")]
    pub what: String,
    pub link: Option<[i64; 2]>,
    pub oneway: Option<bool>,
    #[serde(rename = "for")]
    pub duration: Option<i64>,
    pub agent: Option<i64>,
    pub groups: Option<Vec<Vec<i64>>>,
    pub p: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRecord {
    pub pdf_steps: Option<Vec<i64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTarget {
    pub motion: RawMotion,
    pub model: Option<RawModel>,
}

/// The filters' motion model of a target.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModel {
    pub drift: RawPoint,
    pub sigma: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    pub sensor: RawSensor,
    pub motion: RawMotion,
    /// Another agent implementation for this robot (a path).
    pub program: Option<String>,
    /// Arguments of `program`.
    pub args: Option<Vec<String>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensor {
    pub kind: String,
    /// range, bearing
    pub sigma: Option<f64>,
    /// range_bearing, linear_fov: 2x2 row-major
    pub cov: Option<[f64; 4]>,
    /// binary: 2x2 row-major
    pub det_cov: Option<[f64; 4]>,
    /// binary
    pub peak: Option<f64>,
    pub max_range: Option<f64>,
    pub fov: Option<f64>,
    pub p_detect: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMotion {
    pub kind: String,
    /// static
    pub at: Option<RawPoint>,
    /// static robots
    pub heading: Option<f64>,
    /// linear, sinusoid
    pub start: Option<RawPoint>,
    /// linear, sinusoid
    pub velocity: Option<RawPoint>,
    /// circle
    pub center: Option<RawPoint>,
    /// circle
    pub radius: Option<f64>,
    /// circle, sinusoid: steps per cycle
    pub period: Option<f64>,
    /// circle, sinusoid
    pub phase: Option<f64>,
    /// sinusoid
    pub amplitude: Option<f64>,
    /// circle: "ccw" (default) or "cw"
    pub direction: Option<String>,
    /// modes: the velocities `[vx, vy]` it switches between (read as
    /// lists so that a wrong length is refused with its index)
    pub modes: Option<Vec<Vec<f64>>>,
    /// targets' moving kinds: process noise on the true path
    pub noise: Option<RawNoise>,
}

/// `noise = { sigma }` on a target's motion.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawNoise {
    pub sigma: f64,
}

/// `prior = "uniform"` or `prior = { mixture = [{ weight, mean, cov }, ...] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawPrior {
    Name(String),
    Mixture(RawMixture),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMixture {
    pub mixture: Vec<RawComponent>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawComponent {
    pub weight: f64,
    pub mean: RawPoint,
    pub cov: [f64; 4],
}

/// `[planning]`: flat like the other kind-dependent tables; which keys a
/// planner takes is checked in `super::planning`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPlanning {
    pub planner: String,
    pub model: Option<String>,
    pub dt: Option<f64>,
    /// `[v_min, v_max]`
    pub speed: Option<RawPoint>,
    /// `[a_min, a_max]` (unicycle)
    pub accel: Option<RawPoint>,
    pub omega_max: Option<f64>,
    pub horizon: Option<i64>,
    pub w1: Option<f64>,
    pub w2: Option<f64>,
    /// search
    pub w3: Option<f64>,
    /// tracking
    pub alpha1: Option<f64>,
    /// tracking
    pub alpha2: Option<f64>,
    /// tracking: the Kalman filter's model and initial estimate
    pub kalman: Option<RawKalman>,
    /// search
    pub pnd_threshold: Option<f64>,
    /// search
    pub safe_distance: Option<f64>,
    /// search: a number, or "auto"
    pub components: Option<RawComponents>,
    /// search
    pub max_components: Option<i64>,
    /// search
    pub stop_cov_norm: Option<f64>,
    /// search: whose posterior to plan on
    pub estimator: Option<String>,
    /// tracking: the distance term's point ahead of the robot, m (0: Eq. 4.4)
    pub lookahead: Option<f64>,
    /// tracking: whether the Kalman filter uses misses (false: Eq. 4.3)
    pub kalman_misses: Option<bool>,
    /// search: "project" or "literal"
    pub terminal_rule: Option<String>,
    /// search: "truncated" or "plain" (Eq. 4.10)
    pub barrier: Option<String>,
    /// search: whether plans pass the safety layer
    pub safety_layer: Option<bool>,
    /// follow: weights of Eq. 5.5a
    pub q1: Option<f64>,
    pub q2: Option<f64>,
    pub q3: Option<f64>,
    /// follow: comfort distance d_c, m
    pub comfort: Option<f64>,
    /// follow: added to safe_distance in the plan, m
    pub safe_margin: Option<f64>,
    /// follow: clearance to obstacles, m
    pub obstacle_clearance: Option<f64>,
    /// follow: plan on the PIMM-UKF prediction (false: the current estimate)
    pub prediction: Option<bool>,
    /// follow: which person
    pub person: Option<i64>,
    /// follow: the person sensor's noise, m (per axis)
    pub person_sigma: Option<f64>,
    /// follow: the person sensor's range, m (default unlimited)
    pub person_range: Option<f64>,
    /// follow
    pub person_filter: Option<RawPersonFilter>,
    pub sqp: Option<RawSqp>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawComponents {
    Count(i64),
    Name(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawKalman {
    pub mean: RawPoint,
    pub cov: [f64; 4],
    /// default identity
    pub a: Option<[f64; 4]>,
    /// default: the target model's drift
    pub bu: Option<RawPoint>,
    /// default: the target model's sigma^2 I (at least 1e-6)
    pub q: Option<[f64; 4]>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSqp {
    pub max_iterations: Option<i64>,
    pub tolerance: Option<f64>,
    pub time_limit_ms: Option<i64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObstacle {
    /// "circle" (radius) or "rectangle" (size)
    pub shape: String,
    pub radius: Option<f64>,
    /// `[width, height]`
    pub size: Option<RawPoint>,
    pub motion: RawMotion,
}
