//! Bayesian goal inference (section 6.2.2): the robot's belief over which
//! remaining task the person is heading for,
//! `P(g | x_{0:k+1}) ∝ P(x_{k+1} | g, x_k) P(g | x_{0:k})`, with the
//! Boltzmann likelihood of Eq. 6.1,
//! `P(x_{k+1} | g, x_k) = exp(beta V_g(x_{k+1})) / sum_u exp(beta V_g(x_k + u))`,
//! the sum over `headings` moves `u` of the observed step's length
//! (the person moves at constant speed in any direction; a finite set of
//! headings stands for the circle).

use crate::geom::P2;
pub use crate::value::{log_sum_exp, InferenceModel};

/// The belief over candidate goals (task indices of the layout).
#[derive(Debug, Clone, PartialEq)]
pub struct GoalBelief {
    pub goals: Vec<usize>,
    pub at: Vec<P2>,
    /// Log-probabilities, normalised.
    log_p: Vec<f64>,
}

impl GoalBelief {
    /// Uniform over `goals` at positions `at`.
    pub fn uniform(goals: Vec<usize>, at: Vec<P2>) -> Self {
        let n = goals.len().max(1) as f64;
        let log_p = vec![-(n.ln()); goals.len()];
        Self { goals, at, log_p }
    }

    /// `log P(next | g, prev)` for each goal.
    pub fn log_likelihood(model: &InferenceModel, goal: P2, prev: P2, next: P2) -> f64 {
        let step = prev.dist(next);
        let v = |x: P2| model.beta * model.value.value(goal, x);
        let k = model.headings.max(1);
        let mut terms = Vec::with_capacity(k);
        for i in 0..k {
            let a = std::f64::consts::TAU * i as f64 / k as f64;
            terms.push(v(P2::new(prev.x + step * a.cos(), prev.y + step * a.sin())));
        }
        v(next) - log_sum_exp(&terms)
    }

    /// Bayes' rule for one observed move `prev -> next`; a move shorter than
    /// a micrometre (the person waiting) says nothing.
    pub fn update(&mut self, model: &InferenceModel, prev: P2, next: P2) {
        if prev.dist(next) < 1e-6 || self.goals.is_empty() {
            return;
        }
        for (lp, &g) in self.log_p.iter_mut().zip(&self.at) {
            *lp += Self::log_likelihood(model, g, prev, next);
        }
        let z = log_sum_exp(&self.log_p);
        for lp in &mut self.log_p {
            *lp -= z;
        }
    }

    /// Drops goal `task` (done by someone) and renormalises.
    pub fn remove(&mut self, task: usize) {
        if let Some(i) = self.goals.iter().position(|&g| g == task) {
            self.goals.remove(i);
            self.at.remove(i);
            self.log_p.remove(i);
            if !self.log_p.is_empty() {
                let z = log_sum_exp(&self.log_p);
                for lp in &mut self.log_p {
                    *lp -= z;
                }
            }
        }
    }

    pub fn probabilities(&self) -> Vec<f64> {
        self.log_p.iter().map(|l| l.exp()).collect()
    }

    pub fn probability(&self, task: usize) -> f64 {
        self.goals
            .iter()
            .position(|&g| g == task)
            .map_or(0.0, |i| self.log_p[i].exp())
    }

    /// The maximum a posteriori goal (ties: the first).
    pub fn map(&self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, &lp) in self.log_p.iter().enumerate() {
            if best.is_none_or(|(_, b)| lp > b + 1e-12) {
                best = Some((i, lp));
            }
        }
        best.map(|(i, _)| self.goals[i])
    }
}
