//! The value of Eq. 6.1: a gamma-discounted optimal control problem with
//! terminal reward `U` and uniform running cost `c`,
//! `V_g(x) = gamma^d U - c (gamma - gamma^d) / (1 - gamma)`, `d = |x_g - x|`.

use serde::{Deserialize, Serialize};

use crate::geom::P2;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValueModel {
    /// Discount per metre.
    pub gamma: f64,
    /// Terminal reward.
    pub reward: f64,
    /// Running cost per metre.
    pub cost: f64,
}

impl Default for ValueModel {
    /// gamma 0.9 per metre, U = 10, c = 1: over the 10 m field the value
    /// falls from 10 at the goal to about -5 across it, and one 0.2 m step
    /// straight at a goal 5 m away gains about 0.18 over a step across.
    fn default() -> Self {
        Self {
            gamma: 0.9,
            reward: 10.0,
            cost: 1.0,
        }
    }
}

impl ValueModel {
    /// `V_g` at distance `d` from the goal.
    pub fn at_distance(&self, d: f64) -> f64 {
        let gd = self.gamma.powf(d);
        gd * self.reward - self.cost * (self.gamma - gd) / (1.0 - self.gamma)
    }

    pub fn value(&self, goal: P2, x: P2) -> f64 {
        self.at_distance(goal.dist(x))
    }
}

/// `ln sum exp v`, without overflow.
pub fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// The inference's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InferenceModel {
    /// Rationality coefficient the robot assumes of the person.
    pub beta: f64,
    pub value: ValueModel,
    /// Headings the normaliser sums over.
    pub headings: usize,
}

impl Default for InferenceModel {
    fn default() -> Self {
        Self {
            beta: 10.0,
            value: ValueModel::default(),
            headings: 32,
        }
    }
}

