//! The files of a task run (issue 16, RECORD.md): `tasks_paths.csv` (both
//! agents' positions and goals each step), `tasks_belief.csv` (the robot's
//! belief over the person's next task), `tasks_plans.csv` (the robot's
//! plans and why it made them), `tasks_done.csv` (who did each task, when),
//! `tasks_choices.csv` (each next task the person chose, and who chose it:
//! the simulated person, a person clicking in the live page, or a replay);
//! `tasks.json` holds the layout and the outcome. Flushed with each step.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::csv_file::CsvFile;
use crate::{format, RecordError};

pub const PATHS_HEADER: &str = "step,person_x,person_y,robot_x,robot_y,person_goal,robot_goal,map_goal";
pub const BELIEF_HEADER: &str = "step,task,p";
pub const PLANS_HEADER: &str = "step,reason,person_first,person_plan,robot_plan,makespan,solve_us";
pub const DONE_HEADER: &str = "step,task,kind,by,contested";
pub const CHOICES_HEADER: &str = "step,task,by";

/// Where both are at a step (before its moves) and what they head for.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PathRow {
    pub step: u32,
    #[serde(with = "format::float")]
    pub person_x: f64,
    #[serde(with = "format::float")]
    pub person_y: f64,
    #[serde(with = "format::float")]
    pub robot_x: f64,
    #[serde(with = "format::float")]
    pub robot_y: f64,
    /// The person's true next task (empty: none chosen).
    pub person_goal: Option<u16>,
    /// The task the robot heads for.
    pub robot_goal: Option<u16>,
    /// The robot's most probable next task of the person.
    pub map_goal: Option<u16>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BeliefRow {
    pub step: u32,
    pub task: u16,
    #[serde(with = "format::float")]
    pub p: f64,
}

/// One (re-)plan; plans are task ids separated by spaces.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanRow {
    pub step: u32,
    /// start, exhausted, deadlock, person_reached, deviation
    pub reason: String,
    pub person_first: Option<u16>,
    pub person_plan: String,
    pub robot_plan: String,
    #[serde(with = "format::float")]
    pub makespan: f64,
    /// Wall time of the solve: differs from run to run.
    pub solve_us: u32,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DoneRow {
    pub step: u32,
    pub task: u16,
    /// one, joint
    pub kind: String,
    /// person, robot, both
    pub by: String,
    /// A one-agent task the robot did while the person was heading for it,
    /// or both reached at once.
    #[serde(with = "format::flag")]
    pub contested: bool,
}

/// The person took `task` as its next goal at `step` (before the step's
/// tick). A run replays from these rows (`[tasks] choices`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ChoiceRow {
    pub step: u32,
    pub task: u16,
    /// simulated, web, replay
    pub by: String,
}

pub struct TasksRecord {
    paths: CsvFile<PathRow>,
    belief: CsvFile<BeliefRow>,
    plans: CsvFile<PlanRow>,
    done: CsvFile<DoneRow>,
    choices: CsvFile<ChoiceRow>,
}

impl TasksRecord {
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        Ok(Self {
            paths: CsvFile::create(dir, "tasks_paths.csv", PATHS_HEADER)?,
            belief: CsvFile::create(dir, "tasks_belief.csv", BELIEF_HEADER)?,
            plans: CsvFile::create(dir, "tasks_plans.csv", PLANS_HEADER)?,
            done: CsvFile::create(dir, "tasks_done.csv", DONE_HEADER)?,
            choices: CsvFile::create(dir, "tasks_choices.csv", CHOICES_HEADER)?,
        })
    }

    pub fn path(&mut self, row: &PathRow) -> Result<(), RecordError> {
        self.paths.row(row)
    }

    pub fn belief(&mut self, row: &BeliefRow) -> Result<(), RecordError> {
        self.belief.row(row)
    }

    pub fn plan(&mut self, row: &PlanRow) -> Result<(), RecordError> {
        self.plans.row(row)
    }

    pub fn done(&mut self, row: &DoneRow) -> Result<(), RecordError> {
        self.done.row(row)
    }

    pub fn choice(&mut self, row: &ChoiceRow) -> Result<(), RecordError> {
        self.choices.row(row)
    }

    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.choices.flush()?;
        self.paths.flush()?;
        self.belief.flush()?;
        self.plans.flush()?;
        self.done.flush()
    }
}
