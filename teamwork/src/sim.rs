//! One trial: a layout, a simulated person and one robot, in steps of `dt`
//! seconds, until every task is done.

use serde::{Deserialize, Serialize};

use crate::geom::P2;
use crate::inference::GoalBelief;
use crate::layout::{Layout, TaskKind};
use crate::person::{Person, PersonModel};
use crate::robot::{PlanChange, Robot, RobotConfig};
use crate::world::{DoneBy, Tasks};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// Seconds per step.
    pub dt: f64,
    /// Give up after this many steps.
    pub max_steps: u32,
    /// Keep the paths and beliefs of every step.
    pub trace: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.1,
            max_steps: 20_000,
            trace: false,
        }
    }
}

/// One step of a trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepTrace {
    pub step: u32,
    pub person: P2,
    pub robot: P2,
    /// The person's true next task, if chosen.
    pub person_goal: Option<usize>,
    /// The task the robot heads for.
    pub robot_goal: Option<usize>,
    /// The robot's belief: (task, probability) over the remaining tasks.
    pub belief: Vec<(usize, f64)>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// When the last task was done, s (`None`: not within `max_steps`).
    pub completion: Option<f64>,
    pub steps: u32,
    /// One-agent tasks the robot did that the person was not heading for
    /// (the robot's help), the person did, and that both competed for: the
    /// robot did it while it was the person's goal, or both reached it in
    /// the same step. The dissertation excluded competed tasks from the
    /// robot's count "because for these tasks the robot was not actually
    /// providing any additional help" (section 6.2.4, footnote 4).
    pub robot_one_agent: usize,
    pub person_one_agent: usize,
    pub contested_one_agent: usize,
    /// Steps at which the person had a goal and the robot's MAP was another
    /// task, over the steps at which the person had a goal.
    pub belief_error_rate: f64,
    pub changes: Vec<PlanChange>,
    /// Who did each task and when (step).
    pub done: Vec<Option<(u32, DoneBy)>>,
    pub trace: Vec<StepTrace>,
}

/// Runs one trial; `seed` draws the person's choices and swerves (the same
/// seed gives the same person whatever the robot).
pub fn run(
    layout: &Layout,
    person: PersonModel,
    robot: RobotConfig,
    seed: u64,
    cfg: &SimConfig,
) -> Outcome {
    let step_len = layout.speed * cfg.dt;
    let mut tasks = Tasks::new(layout);
    let mut person = Person::new(person, layout.person, seed);
    let mut bot = Robot::new(robot, layout);
    let mut rpos = layout.robot;
    let mut trace = Vec::new();
    let (mut goal_steps, mut wrong) = (0u32, 0u32);
    let mut step = 0;
    let (mut robot_n, mut person_n, mut contested_n) = (0, 0, 0);
    while step < cfg.max_steps && !tasks.all_done() {
        if person.goal.is_none_or(|g| tasks.is_done(g)) {
            person.clear_goal();
            person.choose(layout, &tasks.remaining(), rpos);
        }
        let obs = crate::robot::Observation {
            step,
            person: person.at,
            robot: rpos,
            tasks: &tasks,
            oracle_goal: person.goal,
        };
        let target = bot.decide(&obs);
        if let Some(g) = person.goal {
            goal_steps += 1;
            if bot.belief.map() != Some(g) {
                wrong += 1;
            }
        }
        if cfg.trace {
            trace.push(snapshot(step, &person, rpos, target, &bot.belief));
        }
        let waits = person.goal.is_some_and(|g| {
            layout.tasks[g].kind == TaskKind::Joint && person.at == layout.tasks[g].at
        });
        if !waits {
            person.step(layout, step_len);
        }
        if let Some(t) = target {
            rpos = rpos.toward(layout.tasks[t].at, step_len);
        }
        step += 1;
        let now = tasks.settle(layout, step, person.at, rpos);
        for &(j, by) in &now {
            if layout.tasks[j].kind == TaskKind::One {
                let contested =
                    by == DoneBy::Both || (by == DoneBy::Robot && person.goal == Some(j));
                match (contested, by) {
                    (true, _) => contested_n += 1,
                    (false, DoneBy::Robot) => robot_n += 1,
                    _ => person_n += 1,
                }
            }
        }
        if now.iter().any(|&(j, _)| Some(j) == person.goal) {
            person.clear_goal();
        }
    }
    if cfg.trace {
        trace.push(snapshot(step, &person, rpos, None, &bot.belief));
    }
    let last = tasks
        .done
        .iter()
        .filter_map(|d| d.map(|d| d.0))
        .max()
        .unwrap_or(0);
    Outcome {
        completion: tasks.all_done().then_some(last as f64 * cfg.dt),
        steps: step,
        robot_one_agent: robot_n,
        person_one_agent: person_n,
        contested_one_agent: contested_n,
        belief_error_rate: if goal_steps == 0 {
            0.0
        } else {
            wrong as f64 / goal_steps as f64
        },
        changes: bot.changes,
        done: tasks.done,
        trace,
    }
}

/// One step of the trace: both positions, both goals and the belief.
fn snapshot(step: u32, person: &Person, robot: P2, robot_goal: Option<usize>, belief: &GoalBelief) -> StepTrace {
    let belief = belief.goals.iter().copied().zip(belief.probabilities()).collect();
    StepTrace { step, person: person.at, robot, person_goal: person.goal, robot_goal, belief }
}
