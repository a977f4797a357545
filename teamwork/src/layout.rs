//! A task layout (section 6.2.2): the person's and the robot's starts and
//! `N` one-agent and `M` joint tasks in a square field, both agents at the
//! same constant speed.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::geom::P2;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// Done the moment either agent reaches it.
    One,
    /// Done when both agents are at it; the first to come waits.
    Joint,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Task {
    pub at: P2,
    pub kind: TaskKind,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    pub person: P2,
    pub robot: P2,
    pub tasks: Vec<Task>,
    /// Both agents' speed, m/s.
    pub speed: f64,
    /// The field's side, m (the field is `[0, side]^2`).
    pub side: f64,
}

/// How random layouts are drawn.
///
/// The dissertation's stimuli (section 6.2.3) had five or six tasks, two or
/// three of them one-agent (39 one-agent tasks over 15 layouts); it does not
/// give the field's size (a web page). Here: 5 or 6 tasks, 2 or 3 of them
/// one-agent, in a 10 m square, agents at 1 m/s, every two points (tasks and
/// starts) at least `min_gap` apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayoutGen {
    pub side: f64,
    pub speed: f64,
    pub tasks: (usize, usize),
    pub one_agent: (usize, usize),
    pub min_gap: f64,
}

impl Default for LayoutGen {
    fn default() -> Self {
        Self {
            side: 10.0,
            speed: 1.0,
            tasks: (5, 6),
            one_agent: (2, 3),
            min_gap: 1.0,
        }
    }
}

impl LayoutGen {
    /// The layout of `seed`: the same seed, the same layout.
    pub fn draw(&self, seed: u64) -> Layout {
        let mut rng = StdRng::seed_from_u64(seed ^ 0x7a5c_0c1e_6e2d_0016);
        let n = rng.random_range(self.tasks.0..=self.tasks.1);
        let n1 = rng.random_range(self.one_agent.0..=self.one_agent.1).min(n);
        let points = scatter(&mut rng, n + 2, self.side, self.min_gap);
        let tasks = points[2..]
            .iter()
            .enumerate()
            .map(|(i, &at)| Task {
                at,
                kind: if i < n1 {
                    TaskKind::One
                } else {
                    TaskKind::Joint
                },
            })
            .collect();
        Layout {
            person: points[0],
            robot: points[1],
            tasks,
            speed: self.speed,
            side: self.side,
        }
    }
}

/// `n` points uniform in `[0, side]^2`, pairwise at least `gap` apart
/// (rejection; the gap is relaxed if the field cannot hold them).
pub fn scatter(rng: &mut StdRng, n: usize, side: f64, gap: f64) -> Vec<P2> {
    let mut gap = gap;
    let mut out: Vec<P2> = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n {
        let p = P2::new(rng.random_range(0.0..side), rng.random_range(0.0..side));
        if out.iter().all(|q| q.dist(p) >= gap) {
            out.push(p);
        }
        tries += 1;
        if tries % 1000 == 0 {
            gap *= 0.8;
        }
    }
    out
}

impl Layout {
    pub fn one_agent(&self) -> usize {
        self.tasks
            .iter()
            .filter(|t| t.kind == TaskKind::One)
            .count()
    }
}
