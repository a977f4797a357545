//! The rules of the shared task field (section 6.2.2), the same for the
//! simulation here and the orchestrator's world: a one-agent task is done
//! the moment either agent reaches it, a joint task when both are at it;
//! the first to come to a joint task waits there.

use serde::{Deserialize, Serialize};

use crate::geom::P2;
use crate::layout::{Layout, TaskKind};

/// Who did a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DoneBy {
    Person,
    Robot,
    /// A one-agent task both reached in the same step, or a joint task.
    Both,
}

/// Within this distance an agent is at a task (both agents snap onto the
/// task when a step reaches it, so this only absorbs rounding).
pub const AT: f64 = 1e-9;

/// The tasks' state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tasks {
    pub done: Vec<Option<(u32, DoneBy)>>,
}

impl Tasks {
    pub fn new(layout: &Layout) -> Self {
        Self {
            done: vec![None; layout.tasks.len()],
        }
    }

    pub fn is_done(&self, j: usize) -> bool {
        self.done[j].is_some()
    }

    pub fn remaining(&self) -> Vec<usize> {
        (0..self.done.len()).filter(|&j| !self.is_done(j)).collect()
    }

    pub fn all_done(&self) -> bool {
        self.done.iter().all(Option::is_some)
    }

    /// Marks what the agents at `person` and `robot` do at step `step`;
    /// returns the tasks done now.
    pub fn settle(
        &mut self,
        layout: &Layout,
        step: u32,
        person: P2,
        robot: P2,
    ) -> Vec<(usize, DoneBy)> {
        let mut out = Vec::new();
        for (j, t) in layout.tasks.iter().enumerate() {
            if self.is_done(j) {
                continue;
            }
            let (h, r) = (person.dist(t.at) <= AT, robot.dist(t.at) <= AT);
            let by = match (t.kind, h, r) {
                (_, true, true) => Some(DoneBy::Both),
                (TaskKind::One, true, false) => Some(DoneBy::Person),
                (TaskKind::One, false, true) => Some(DoneBy::Robot),
                _ => None,
            };
            if let Some(by) = by {
                self.done[j] = Some((step, by));
                out.push((j, by));
            }
        }
        out
    }

    /// The joint task an agent at `p` waits at, if any.
    pub fn waiting_at(&self, layout: &Layout, p: P2) -> Option<usize> {
        layout
            .tasks
            .iter()
            .enumerate()
            .position(|(j, t)| !self.is_done(j) && t.kind == TaskKind::Joint && p.dist(t.at) <= AT)
    }
}
