//! A task run's world (issue 16, chapter 6): the layout, which tasks are
//! done, the simulated person and where the robot is. The person lives
//! here, in the orchestrator, as the world's truth: its Boltzmann policy
//! (over the team's completion time for the next task, or over distance)
//! and its swerving walk are `teamwork::person`, the crate's person side,
//! which carries no MILP; the robot's planner and goal inference run only
//! in the robot's agent (check-shape keeps good_lp out of the
//! orchestrator). Each step: the person picks a task if it has none, the
//! robot is ticked with both positions and the tasks' state, its move is
//! checked (at most `speed * dt`, inside the field) and applied, the
//! person walks, and what both reach is done.

use std::path::Path;

use protocol::teamwork::{
    AllocSolver, DoneBy as WireDoneBy, InferenceSpec, PlanReason, RobotKind, TaskDone, TaskKind as WireKind, TaskSpec,
    TeamworkReport, TeamworkSpec, TeamworkTick,
};
use protocol::{Pose, Step, Vec2};
use record::tasks::{BeliefRow, ChoiceRow, DoneRow, PathRow, PlanRow, TasksRecord};
use record::{Record, RecordError};
use serde_json::{json, Value};
use teamwork::person::{Person, PersonModel};
use teamwork::world::{DoneBy, Tasks};
use teamwork::{Layout, Task, TaskKind, P2};

use super::web_person::WebPerson;

/// Slack on the reach check for rounding.
const REACH_SLACK: f64 = 1e-9;

/// A validated `[tasks]`.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskRun {
    pub robot: RobotKind,
    pub solver: AllocSolver,
    pub inference: InferenceSpec,
    pub speed: f64,
    pub dt: f64,
    pub person_start: Vec2,
    pub robot_start: Vec2,
    pub side: f64,
    pub tasks: Vec<TaskSpec>,
    pub person: PersonModel,
    pub player: Player,
}

/// Who picks the person's next task (`[tasks] player`).
#[derive(Debug, Clone, PartialEq)]
pub enum Player {
    /// `person_model`'s Boltzmann policy.
    Simulated,
    /// A person clicking tasks in the live page ([`WebPerson`]); until the
    /// first click, and after reaching a task until the next, it stands.
    Web,
    /// The `(step, task)` choices of a recorded run, taken at those steps.
    Replay(Vec<(Step, usize)>),
}

impl Player {
    pub fn name(&self) -> &'static str {
        match self {
            Player::Simulated => "simulated",
            Player::Web => "web",
            Player::Replay(_) => "replay",
        }
    }
}

impl TaskRun {
    /// What the robot's agent is told at launch.
    pub fn spec(&self) -> TeamworkSpec {
        TeamworkSpec {
            robot: self.robot,
            solver: self.solver,
            inference: self.inference,
            speed: self.speed,
            dt: self.dt,
            person_start: self.person_start,
            robot_start: self.robot_start,
            side: self.side,
            tasks: self.tasks.clone(),
        }
    }

    pub fn layout(&self) -> Layout {
        Layout {
            person: p2(self.person_start),
            robot: p2(self.robot_start),
            tasks: self
                .tasks
                .iter()
                .map(|t| Task { at: p2(t.at), kind: if t.kind == WireKind::Joint { TaskKind::Joint } else { TaskKind::One } })
                .collect(),
            speed: self.speed,
            side: self.side,
        }
    }

    pub fn robot_name(&self) -> &'static str {
        match self.robot {
            RobotKind::Fixed => "fixed",
            RobotKind::Reactive => "reactive",
            RobotKind::BayesianPredictive => "bayesian_predictive",
            RobotKind::OraclePredictive => "oracle_predictive",
        }
    }

    /// `tasks.json`'s `layout` and settings (and `run.json`'s `tasks`).
    pub fn json(&self) -> Value {
        let i = self.inference;
        json!({
            "robot": self.robot_name(),
            "solver": if self.solver == AllocSolver::Milp { "milp" } else { "exhaustive" },
            "speed": self.speed,
            "dt": self.dt,
            "side": self.side,
            "person_start": [self.person_start.x, self.person_start.y],
            "robot_start": [self.robot_start.x, self.robot_start.y],
            "tasks": self.tasks.iter().enumerate().map(|(j, t)| json!({
                "id": j, "x": t.at.x, "y": t.at.y, "kind": if t.kind == WireKind::Joint { "joint" } else { "one" },
            })).collect::<Vec<_>>(),
            "inference": { "beta": i.beta, "gamma": i.gamma, "reward": i.reward, "cost": i.cost, "headings": i.headings },
            "person_model": serde_json::to_value(self.person).unwrap_or(Value::Null),
            "player": self.player.name(),
        })
    }
}

fn p2(v: Vec2) -> P2 {
    P2::new(v.x, v.y)
}

fn v2(p: P2) -> Vec2 {
    Vec2::new(p.x, p.y)
}

/// How a task run went so far.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Counts {
    robot_one_agent: u32,
    person_one_agent: u32,
    contested: u32,
    plans: u32,
    refused: u32,
    goal_steps: u32,
    wrong_map: u32,
}

pub struct TaskWorld {
    run: TaskRun,
    layout: Layout,
    tasks: Tasks,
    person: Person,
    robot: P2,
    file: TasksRecord,
    counts: Counts,
    /// `Player::Web`: the clicks from the live page.
    web: Option<WebPerson>,
    /// `Player::Replay`: the choices not yet taken.
    replay: std::collections::VecDeque<(Step, usize)>,
    /// The robot's last plan (person's, robot's), for the live page.
    plan: Option<(Vec<u16>, Vec<u16>)>,
}

impl TaskWorld {
    /// The world at step 1; its files in `dir`. The person's draws are
    /// seeded from the run seed. `web` carries the clicks of a web player.
    pub fn new(run: &TaskRun, seed: u64, dir: &Path, web: Option<WebPerson>) -> Result<Self, RecordError> {
        let layout = run.layout();
        let replay = match &run.player {
            Player::Replay(c) => c.iter().copied().collect(),
            _ => Default::default(),
        };
        Ok(Self {
            web: web.filter(|_| run.player == Player::Web),
            replay,
            plan: None,
            person: Person::new(run.person, layout.person, seed),
            robot: layout.robot,
            tasks: Tasks::new(&layout),
            layout,
            run: run.clone(),
            file: TasksRecord::create(dir)?,
            counts: Counts::default(),
        })
    }

    /// Before step `k`'s tick: the person picks a task if it has none (a
    /// simulated one), or takes the task clicked or replayed for `k`.
    pub fn prepare(&mut self, k: Step) -> Result<(), RecordError> {
        if self.person.goal.is_some_and(|g| self.tasks.is_done(g)) {
            self.person.clear_goal();
        }
        let choice = match &self.run.player {
            Player::Simulated if self.person.goal.is_none() => {
                self.person.choose(&self.layout, &self.tasks.remaining(), self.robot)
            }
            Player::Simulated => None,
            // The clock checks again: the task may be done since the click.
            Player::Web => self.web.as_ref().and_then(WebPerson::take).filter(|&j| !self.tasks.is_done(j)),
            Player::Replay(_) => match self.replay.front() {
                Some(&(step, j)) if step <= k => {
                    self.replay.pop_front();
                    (!self.tasks.is_done(j)).then_some(j)
                }
                _ => None,
            },
        };
        if let Some(j) = choice {
            if self.run.player != Player::Simulated {
                self.person.set_goal(&self.layout, j);
            }
            let task = u16::try_from(j).unwrap_or(u16::MAX);
            self.file.choice(&ChoiceRow { step: k, task, by: self.run.player.name().into() })?;
        }
        Ok(())
    }

    /// What the live page draws of the run: the tasks (done or not), the
    /// person's goal, the robot's belief over it and its plan (`report`:
    /// the robot's report of the step).
    pub fn live_json(&self, report: Option<&TeamworkReport>) -> Value {
        json!({
            "player": self.run.player.name(),
            "side": self.layout.side,
            "tasks": self.layout.tasks.iter().enumerate().map(|(j, t)| json!({
                "id": j, "at": [t.at.x, t.at.y],
                "kind": if t.kind == TaskKind::Joint { "joint" } else { "one" },
                "done": self.tasks.is_done(j),
            })).collect::<Vec<_>>(),
            "person": [self.person.at.x, self.person.at.y],
            "robot": [self.robot.x, self.robot.y],
            "person_goal": self.person.goal,
            "robot_goal": report.and_then(|r| r.goal),
            "belief": report.map(|r| r.belief.clone()),
            "plan": report
                .and_then(|r| r.change.as_ref())
                .map(|c| (&c.person, &c.robot))
                .or(self.plan.as_ref().map(|(h, r)| (h, r)))
                .map(|(h, r)| json!({ "person": h, "robot": r })),
        })
    }

    pub fn tick(&self) -> TeamworkTick {
        let oracle = self.run.robot == RobotKind::OraclePredictive;
        TeamworkTick {
            person: v2(self.person.at),
            robot: v2(self.robot),
            done: self
                .tasks
                .done
                .iter()
                .map(|d| {
                    d.map(|(step, by)| TaskDone {
                        step,
                        by: match by {
                            DoneBy::Person => WireDoneBy::Person,
                            DoneBy::Robot => WireDoneBy::Robot,
                            DoneBy::Both => WireDoneBy::Both,
                        },
                    })
                })
                .collect(),
            oracle_goal: self.person.goal.filter(|_| oracle).and_then(|g| u16::try_from(g).ok()),
        }
    }

    /// The end of step `k`: its rows, the robot's move (`report`, if it
    /// came), the person's step, what is done. Returns the robot's pose for
    /// the next step and whether the move was refused (and why).
    pub fn advance(&mut self, k: Step, report: Option<&TeamworkReport>, record: &mut Record) -> Result<Pose, RecordError> {
        let map = report.and_then(|r| {
            r.belief.iter().enumerate().filter(|(_, p)| **p > 0.0).max_by(|a, b| a.1.total_cmp(b.1)).map(|(j, _)| j)
        });
        if let Some(g) = self.person.goal {
            self.counts.goal_steps += 1;
            self.counts.wrong_map += u32::from(map != Some(g));
        }
        let id = |j: usize| u16::try_from(j).ok();
        self.file.path(&PathRow {
            step: k,
            person_x: self.person.at.x,
            person_y: self.person.at.y,
            robot_x: self.robot.x,
            robot_y: self.robot.y,
            person_goal: self.person.goal.and_then(id),
            robot_goal: report.and_then(|r| r.goal),
            map_goal: map.and_then(id),
        })?;
        if let Some(r) = report {
            for j in self.tasks.remaining() {
                let p = r.belief.get(j).copied().unwrap_or(0.0);
                self.file.belief(&BeliefRow { step: k, task: id(j).unwrap_or(u16::MAX), p })?;
            }
            if let Some(c) = &r.change {
                self.counts.plans += 1;
                self.plan = Some((c.person.clone(), c.robot.clone()));
                let ids = |v: &[u16]| v.iter().map(u16::to_string).collect::<Vec<_>>().join(" ");
                self.file.plan(&PlanRow {
                    step: k,
                    reason: reason(c.reason).into(),
                    person_first: c.person_first,
                    person_plan: ids(&c.person),
                    robot_plan: ids(&c.robot),
                    makespan: c.makespan,
                    solve_us: c.solve_us,
                })?;
            }
        }
        let step_len = self.run.speed * self.run.dt;
        let from = self.robot;
        if let Some(r) = report {
            let to = P2::new(r.next.x, r.next.y);
            let inside = (0.0..=self.layout.side).contains(&to.x) && (0.0..=self.layout.side).contains(&to.y);
            let moved = from.dist(to);
            if inside && moved <= step_len + REACH_SLACK {
                self.robot = to;
            } else {
                self.counts.refused += 1;
                record.event(k, "move_refused", json!({
                    "agent": 0, "reason": format!("moved {moved} m to ({}, {}), at most {step_len} m inside the field", to.x, to.y),
                }))?;
            }
        }
        let waits = self.person.goal.is_some_and(|g| {
            self.layout.tasks[g].kind == TaskKind::Joint && self.person.at == self.layout.tasks[g].at
        });
        if !waits {
            self.person.step(&self.layout, step_len);
        }
        let now = self.tasks.settle(&self.layout, k, self.person.at, self.robot);
        for &(j, by) in &now {
            let t = self.layout.tasks[j];
            let contested = t.kind == TaskKind::One && (by == DoneBy::Both || (by == DoneBy::Robot && self.person.goal == Some(j)));
            if t.kind == TaskKind::One {
                match (contested, by) {
                    (true, _) => self.counts.contested += 1,
                    (false, DoneBy::Robot) => self.counts.robot_one_agent += 1,
                    _ => self.counts.person_one_agent += 1,
                }
            }
            self.file.done(&DoneRow {
                step: k,
                task: id(j).unwrap_or(u16::MAX),
                kind: if t.kind == TaskKind::Joint { "joint" } else { "one" }.into(),
                by: match by {
                    DoneBy::Person => "person",
                    DoneBy::Robot => "robot",
                    DoneBy::Both => "both",
                }
                .into(),
                contested,
            })?;
        }
        if now.iter().any(|&(j, _)| Some(j) == self.person.goal) {
            self.person.clear_goal();
        }
        if let Some(web) = &self.web {
            web.publish(&(0..self.layout.tasks.len()).map(|j| self.tasks.is_done(j)).collect::<Vec<_>>());
        }
        self.file.flush()?;
        if k == 1 || !now.is_empty() {
            record.write_json("tasks.json", &self.json())?;
        }
        let heading = if self.robot == from { 0.0 } else { (self.robot.y - from.y).atan2(self.robot.x - from.x) };
        Ok(Pose { x: self.robot.x, y: self.robot.y, theta: heading })
    }

    /// `tasks.json`: the layout and settings, and the outcome so far.
    pub fn json(&self) -> Value {
        let last = self.tasks.done.iter().filter_map(|d| d.map(|d| d.0)).max();
        let c = self.counts;
        let mut v = self.run.json();
        v["outcome"] = json!({
            "done": self.tasks.done.iter().filter(|d| d.is_some()).count(),
            "all_done": self.tasks.all_done(),
            "completion_step": if self.tasks.all_done() { last } else { None },
            "completion_s": if self.tasks.all_done() { last.map(|s| f64::from(s) * self.run.dt) } else { None },
            "robot_one_agent": c.robot_one_agent,
            "person_one_agent": c.person_one_agent,
            "contested_one_agent": c.contested,
            "plans": c.plans,
            "moves_refused": c.refused,
            "belief_error_rate": if c.goal_steps == 0 { 0.0 } else { f64::from(c.wrong_map) / f64::from(c.goal_steps) },
        });
        v
    }
}

fn reason(r: PlanReason) -> &'static str {
    match r {
        PlanReason::Start => "start",
        PlanReason::Exhausted => "exhausted",
        PlanReason::Deadlock => "deadlock",
        PlanReason::PersonReached => "person_reached",
        PlanReason::Deviation => "deviation",
    }
}
