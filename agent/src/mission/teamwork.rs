//! A task run's robot (issue 16): one of the four robots of chapter 6
//! ([`teamwork::robot`]), run on what each tick says of the person and the
//! tasks. It heads straight for the task its plan gives it, at the speed
//! both agents share; the orchestrator checks the move.

use protocol::teamwork as wire;
use protocol::Vec2;
use teamwork::inference::InferenceModel;
use teamwork::plan::Solver;
use teamwork::robot::{Observation, Reason, Robot, RobotConfig, RobotKind};
use teamwork::value::ValueModel;
use teamwork::world::{DoneBy, Tasks};
use teamwork::{Layout, Task, TaskKind, P2};

pub struct TeamworkMission {
    robot: Robot,
    layout: Layout,
    dt: f64,
}

impl TeamworkMission {
    pub fn new(spec: &wire::TeamworkSpec) -> Self {
        let layout = layout(spec);
        let i = spec.inference;
        let config = RobotConfig {
            kind: match spec.robot {
                wire::RobotKind::Fixed => RobotKind::Fixed,
                wire::RobotKind::Reactive => RobotKind::Reactive,
                wire::RobotKind::BayesianPredictive => RobotKind::BayesianPredictive,
                wire::RobotKind::OraclePredictive => RobotKind::OraclePredictive,
            },
            inference: InferenceModel {
                beta: i.beta,
                value: ValueModel { gamma: i.gamma, reward: i.reward, cost: i.cost },
                headings: i.headings as usize,
            },
            solver: match spec.solver {
                wire::AllocSolver::Milp => Solver::Milp,
                wire::AllocSolver::Exhaustive => Solver::Exhaustive,
            },
        };
        Self { robot: Robot::new(config, &layout), layout, dt: spec.dt }
    }

    pub fn step(&mut self, step: u32, tick: &wire::TeamworkTick) -> wire::TeamworkReport {
        let mut tasks = Tasks::new(&self.layout);
        for (slot, d) in tasks.done.iter_mut().zip(&tick.done) {
            *slot = d.map(|d| {
                let by = match d.by {
                    wire::DoneBy::Person => DoneBy::Person,
                    wire::DoneBy::Robot => DoneBy::Robot,
                    wire::DoneBy::Both => DoneBy::Both,
                };
                (d.step, by)
            });
        }
        let here = p2(tick.robot);
        let plans = self.robot.changes.len();
        let obs = Observation {
            step,
            person: p2(tick.person),
            robot: here,
            tasks: &tasks,
            oracle_goal: tick.oracle_goal.map(usize::from),
        };
        let goal = self.robot.decide(&obs);
        let next = goal.map_or(here, |g| here.toward(self.layout.tasks[g].at, self.layout.speed * self.dt));
        let mut belief = vec![0.0; self.layout.tasks.len()];
        for (g, p) in self.robot.belief.goals.iter().zip(self.robot.belief.probabilities()) {
            belief[*g] = p;
        }
        let change = self.robot.changes.get(plans).map(|c| wire::PlanChange {
            reason: match c.reason {
                Reason::Start => wire::PlanReason::Start,
                Reason::Exhausted => wire::PlanReason::Exhausted,
                Reason::Deadlock => wire::PlanReason::Deadlock,
                Reason::PersonReached => wire::PlanReason::PersonReached,
                Reason::Deviation => wire::PlanReason::Deviation,
            },
            person_first: c.person_first.map(id),
            person: c.plan.person.iter().map(|&j| id(j)).collect(),
            robot: c.plan.robot.iter().map(|&j| id(j)).collect(),
            makespan: c.makespan,
            solve_us: u32::try_from(c.solve_us).unwrap_or(u32::MAX),
        });
        wire::TeamworkReport { next: Vec2::new(next.x, next.y), goal: goal.map(id), belief, change }
    }
}

/// A layout's task index on the wire (at most `MAX_TASKS`, checked by the
/// orchestrator's config).
fn id(j: usize) -> u16 {
    u16::try_from(j).unwrap_or(u16::MAX)
}

fn p2(v: Vec2) -> P2 {
    P2::new(v.x, v.y)
}

pub fn layout(spec: &wire::TeamworkSpec) -> Layout {
    Layout {
        person: p2(spec.person_start),
        robot: p2(spec.robot_start),
        tasks: spec
            .tasks
            .iter()
            .map(|t| Task {
                at: p2(t.at),
                kind: match t.kind {
                    wire::TaskKind::One => TaskKind::One,
                    wire::TaskKind::Joint => TaskKind::Joint,
                },
            })
            .collect(),
        speed: spec.speed,
        side: spec.side,
    }
}
