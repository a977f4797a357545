//! The simulated person: noisily rational in choosing the next task and,
//! optionally, in moving to it.
//!
//! * Choice: a Boltzmann policy over distance,
//!   `P(g) ∝ exp(-beta_choice |x_g - x|)` over the remaining tasks: the
//!   model of human goal selection the dissertation generated its layouts
//!   with (section 6.2.3, footnote 2: fitted `beta = 1.05` from a pilot).
//!   The person does not know the robot's plan (no communication).
//! * Motion: straight at the goal (rational), along a quadratic Bezier
//!   that first swerves to a side and then corrects (the dissertation's
//!   avatar, which makes the Bayesian robot err), or a step drawn each
//!   step from the Boltzmann policy of Eq. 6.1 itself with the person's
//!   own `beta`.
//!
//! The person's side needs no planner: the orchestrator drives a person
//! with this module alone (the crate without its `robot` feature).

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::geom::P2;
use crate::layout::Layout;
use crate::plan::Problem;
use crate::value::ValueModel;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Motion {
    Straight,
    /// The control point sits `bend * U(0.5, 1) * d` to a random side of the
    /// midpoint, `d` the distance to the goal.
    Bezier {
        bend: f64,
    },
    /// Each step from the Boltzmann policy over `headings` directions of
    /// `V_g` (Eq. 6.1) with rationality `beta`.
    Boltzmann {
        beta: f64,
        headings: usize,
        value: ValueModel,
    },
}

/// How the person picks the next task: a Boltzmann policy with rationality
/// `beta` over a cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Choice {
    /// Cost: the distance to the task, m.
    Distance { beta: f64 },
    /// Cost: the team's best completion time (s) if the person does this
    /// task next and both then follow the best joint plan, from where both
    /// are now (exhaustive search). As `beta` grows the person follows the
    /// optimal joint plan, which is what every robot assumes.
    Team { beta: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonModel {
    pub choice: Choice,
    pub motion: Motion,
}

impl Default for PersonModel {
    fn default() -> Self {
        Self {
            choice: Choice::Team { beta: 1.0 },
            motion: Motion::Bezier { bend: 0.5 },
        }
    }
}

/// A person walking the layout.
#[derive(Debug)]
pub struct Person {
    pub model: PersonModel,
    pub at: P2,
    pub goal: Option<usize>,
    /// The current leg: from, control point, to, and how far along (0..1).
    leg: Option<(P2, P2, P2, f64)>,
    rng: StdRng,
}

impl Person {
    pub fn new(model: PersonModel, start: P2, seed: u64) -> Self {
        Self {
            model,
            at: start,
            goal: None,
            leg: None,
            rng: StdRng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15),
        }
    }

    /// Draws the next task among `remaining` (none: `None`), the robot
    /// being at `robot`.
    pub fn choose(&mut self, layout: &Layout, remaining: &[usize], robot: P2) -> Option<usize> {
        if remaining.is_empty() {
            self.goal = None;
            return None;
        }
        let w: Vec<f64> = match self.model.choice {
            Choice::Distance { beta } => remaining
                .iter()
                .map(|&j| -beta * self.at.dist(layout.tasks[j].at))
                .collect(),
            Choice::Team { beta } => {
                let mut p = Problem {
                    person: self.at,
                    robot,
                    tasks: remaining.iter().map(|&j| layout.tasks[j]).collect(),
                    ids: remaining.to_vec(),
                    speed: layout.speed,
                    person_first: None,
                };
                (0..remaining.len())
                    .map(|k| {
                        p.person_first = Some(k);
                        -beta * crate::exhaustive::solve(&p).map_or(f64::INFINITY, |a| a.makespan)
                    })
                    .collect()
            }
        };
        let m = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let p: Vec<f64> = w.iter().map(|x| (x - m).exp()).collect();
        let total: f64 = p.iter().sum();
        let mut u = self.rng.random_range(0.0..total);
        let mut pick = remaining[remaining.len() - 1];
        for (k, &pk) in p.iter().enumerate() {
            if u < pk {
                pick = remaining[k];
                break;
            }
            u -= pk;
        }
        self.set_goal(layout, pick);
        Some(pick)
    }

    /// Heads for `goal` from where the person is.
    pub fn set_goal(&mut self, layout: &Layout, goal: usize) {
        let to = layout.tasks[goal].at;
        self.goal = Some(goal);
        let ctrl = match self.model.motion {
            Motion::Bezier { bend } => {
                let d = self.at.dist(to);
                let side = if self.rng.random_range(0.0..1.0) < 0.5 {
                    -1.0
                } else {
                    1.0
                };
                let off = side * bend * self.rng.random_range(0.5..1.0) * d;
                let mid = self.at.lerp(to, 0.5);
                let (dx, dy) = (
                    (to.x - self.at.x) / d.max(1e-12),
                    (to.y - self.at.y) / d.max(1e-12),
                );
                let c = P2::new(mid.x - dy * off, mid.y + dx * off);
                P2::new(c.x.clamp(0.0, layout.side), c.y.clamp(0.0, layout.side))
            }
            _ => self.at.lerp(to, 0.5),
        };
        self.leg = Some((self.at, ctrl, to, 0.0));
    }

    /// One step of length `step` towards the goal (on the goal when it is
    /// that close); stays put without a goal.
    pub fn step(&mut self, layout: &Layout, step: f64) -> P2 {
        let Some(goal) = self.goal else {
            return self.at;
        };
        let to = layout.tasks[goal].at;
        if self.at.dist(to) <= step {
            self.at = to;
            return to;
        }
        self.at = match self.model.motion {
            Motion::Straight => self.at.toward(to, step),
            Motion::Bezier { .. } => self.bezier_step(step),
            Motion::Boltzmann {
                beta,
                headings,
                value,
            } => {
                let k = headings.max(1);
                let cand: Vec<P2> = (0..k)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / k as f64;
                        P2::new(self.at.x + step * a.cos(), self.at.y + step * a.sin())
                    })
                    .collect();
                let w: Vec<f64> = cand.iter().map(|&x| beta * value.value(to, x)).collect();
                let m = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let p: Vec<f64> = w.iter().map(|x| (x - m).exp()).collect();
                let mut u = self.rng.random_range(0.0..p.iter().sum::<f64>());
                let mut pick = cand[k - 1];
                for (i, &pi) in p.iter().enumerate() {
                    if u < pi {
                        pick = cand[i];
                        break;
                    }
                    u -= pi;
                }
                P2::new(
                    pick.x.clamp(0.0, layout.side),
                    pick.y.clamp(0.0, layout.side),
                )
            }
        };
        self.at
    }

    /// Walks `step` metres along the Bezier leg (by bisection on its
    /// parameter), straight at the goal once the leg's end is that close.
    fn bezier_step(&mut self, step: f64) -> P2 {
        let Some((a, c, b, s)) = self.leg else {
            return self.at;
        };
        let point = |t: f64| {
            let (u, v) = ((1.0 - t) * (1.0 - t), 2.0 * (1.0 - t) * t);
            P2::new(
                u * a.x + v * c.x + t * t * b.x,
                u * a.y + v * c.y + t * t * b.y,
            )
        };
        if point(1.0).dist(self.at) <= step {
            self.leg = Some((a, c, b, 1.0));
            return b;
        }
        let (mut lo, mut hi) = (s, 1.0);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if point(mid).dist(self.at) < step {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.leg = Some((a, c, b, hi));
        // On the circle of radius `step` round the last point: constant speed.
        self.at.toward(point(hi), step)
    }

    /// Drops the goal (it was done by the robot): choose again.
    pub fn clear_goal(&mut self) {
        self.goal = None;
        self.leg = None;
    }
}
