//! Working with a person (issue 16, chapter 6): what the robot of a task
//! run is told at launch, what it sees each step and what it reports.
//! The person is simulated by the orchestrator; the robot plans in its
//! agent. Variant and field order is the wire format.

use serde::{Deserialize, Serialize};

use crate::Vec2;

/// Most tasks a layout may have.
pub const MAX_TASKS: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TaskKind {
    /// Done when either agent reaches it.
    One,
    /// Done when both are at it.
    Joint,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaskSpec {
    pub at: Vec2,
    pub kind: TaskKind,
}

/// The four robots of the study (section 6.2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RobotKind {
    Fixed,
    Reactive,
    BayesianPredictive,
    OraclePredictive,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AllocSolver {
    Milp,
    Exhaustive,
}

/// The robot's goal inference (Eq. 6.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InferenceSpec {
    pub beta: f64,
    pub gamma: f64,
    pub reward: f64,
    pub cost: f64,
    pub headings: u32,
}

/// A task run's robot: in the agent spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TeamworkSpec {
    pub robot: RobotKind,
    pub solver: AllocSolver,
    pub inference: InferenceSpec,
    /// Both agents' speed, m/s.
    pub speed: f64,
    /// Seconds per step.
    pub dt: f64,
    pub person_start: Vec2,
    pub robot_start: Vec2,
    /// The field's side, m (`[0, side]^2`).
    pub side: f64,
    pub tasks: Vec<TaskSpec>,
}

/// Who did a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DoneBy {
    Person,
    Robot,
    Both,
}

/// A task done, and when.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskDone {
    pub step: u32,
    pub by: DoneBy,
}

/// What the robot sees at a step: where both are, which tasks are done,
/// and (for the oracle robot only) the person's next task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TeamworkTick {
    pub person: Vec2,
    pub robot: Vec2,
    /// Indexed like `TeamworkSpec::tasks`.
    pub done: Vec<Option<TaskDone>>,
    pub oracle_goal: Option<u16>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlanReason {
    Start,
    Exhausted,
    Deadlock,
    PersonReached,
    Deviation,
}

/// A (re-)plan of the joint allocation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanChange {
    pub reason: PlanReason,
    pub person_first: Option<u16>,
    /// Both agents' task sequences.
    pub person: Vec<u16>,
    pub robot: Vec<u16>,
    /// The plan's makespan from now, s.
    pub makespan: f64,
    /// Wall time of the solve, microseconds (for reporting only).
    pub solve_us: u32,
}

/// What the robot did at a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TeamworkReport {
    /// Where it moves for the next step.
    pub next: Vec2,
    /// The task it heads for.
    pub goal: Option<u16>,
    /// Its belief that the person heads for each task (0 for tasks done),
    /// indexed like `TeamworkSpec::tasks`.
    pub belief: Vec<f64>,
    /// This step's re-plan, if it made one.
    pub change: Option<PlanChange>,
}

impl TeamworkReport {
    pub fn is_finite(&self) -> bool {
        self.next.is_finite()
            && self.belief.iter().all(|p| p.is_finite())
            && self.change.as_ref().is_none_or(|c| !c.makespan.is_nan())
    }
}
