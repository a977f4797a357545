//! People in the world (chapter 5): how a robot senses a person, how it
//! filters and follows one, and what it reports of its beliefs.
//!
//! Field and variant order is the wire format (postcard is positional).

use serde::{Deserialize, Serialize};

use crate::{AgentId, Step, Vec2};

/// A robot's sensor of people: `z = p + w`, `w ~ N(0, sigma^2 I)`,
/// `samples` readings per step (20 Hz at `dt = 0.5`: 10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonSensor {
    pub sigma: f64,
    /// Metres; `None`: unlimited.
    pub max_range: Option<f64>,
    pub samples: u32,
}

/// The person filters' settings (section 5.4.1's by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonFilterSpec {
    /// Acceleration noise variance of the state estimator, (m/s^2)^2.
    pub accel: f64,
    /// Turn-rate noise variance per filter step.
    pub turn: f64,
    /// The mismatch estimator's noise on its mismatch states, per second.
    pub mismatch: f64,
    /// The filters' measurement noise variance, m^2.
    pub meas: f64,
    /// Probability of staying in a mode from one filter step to the next.
    pub stay: f64,
    /// Unscented transform (Eq. 2.7).
    pub alpha: f64,
    pub beta: f64,
    pub kappa: f64,
}

/// The human-following planner (section 5.3.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FollowSpec {
    pub horizon: u32,
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
    /// Comfort distance `d_c`, m.
    pub comfort: f64,
    /// Safe distance `d_s`, m: what the run checks.
    pub safe: f64,
    /// Added to `safe` in the plan, for the estimate's error, m.
    pub safe_margin: f64,
    /// Clearance kept to obstacles' boundaries, m.
    pub obstacle_clearance: f64,
    /// Plan on the PIMM-UKF's prediction (true) or on the current
    /// estimate held over the horizon (false).
    pub prediction: bool,
    /// Which person to follow.
    pub person: u16,
    pub sensor: PersonSensor,
    pub filter: PersonFilterSpec,
}

/// Which person estimator (Tables 5.1-5.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum PersonEstimator {
    UkfUniform,
    UkfTurn,
    ImmUkf,
    PimmUkf,
}

impl PersonEstimator {
    pub const ALL: [PersonEstimator; 4] =
        [PersonEstimator::UkfUniform, PersonEstimator::UkfTurn, PersonEstimator::ImmUkf, PersonEstimator::PimmUkf];

    /// The name in the record.
    pub fn name(&self) -> &'static str {
        match self {
            PersonEstimator::UkfUniform => "ukf-uniform",
            PersonEstimator::UkfTurn => "ukf-turn",
            PersonEstimator::ImmUkf => "imm-ukf",
            PersonEstimator::PimmUkf => "pimm-ukf",
        }
    }
}

/// One estimator's belief about a person after the step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PersonEstimate {
    pub estimator: PersonEstimator,
    /// `(px, vx, py, vy, omega)`.
    pub state: [f64; 5],
    /// Probability of the coordinated-turn mode (1 or 0 for the single
    /// models).
    pub turn_probability: f64,
    /// Predicted positions at the planner's steps `k+1..=k+N`.
    pub predicted: Vec<Vec2>,
}

/// What a robot read of a person this step and what it believes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PersonReport {
    pub person: u16,
    /// Its own readings of the step, in time order (none when out of range).
    pub readings: Vec<Vec2>,
    pub estimates: Vec<PersonEstimate>,
}

/// What robot `agent` read of `person` at step `step`: one entry per
/// sensor sample in time order, `None` where the person was out of range.
/// The reading is a position in the field's frame whose likelihood does
/// not depend on the robot's pose, so the pair carries none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PersonPair {
    pub agent: AgentId,
    pub step: Step,
    pub person: u16,
    pub samples: Vec<Option<Vec2>>,
}
