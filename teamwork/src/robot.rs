//! The four robots of the study (section 6.2.3, Table 6.1), from least to
//! most adaptive. Every robot plans the joint allocation at the start
//! assuming the person follows it, executes its own part, and re-plans when
//! its plan becomes infeasible: its own list is empty while tasks remain,
//! or both agents wait at different joint tasks (then the person's joint
//! task is the person's first). What else makes it re-plan:
//!
//! * fixed: nothing (a task the person did is struck off its list);
//! * reactive: the person reaching a task (doing it, or arriving at a joint
//!   one);
//! * oracle-predictive: the person's next task, known the moment it is
//!   chosen, not being the person's next in the plan;
//! * Bayesian-predictive: the maximum a posteriori goal of its belief
//!   ([`GoalBelief`], Eq. 6.1) being more probable than the plan's next
//!   task for the person (so a uniform belief, just after the person did a
//!   task, changes nothing).
//!
//! A re-plan is the min-makespan allocation from where both agents are,
//! with the known or inferred task as the person's first.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::geom::P2;
use crate::heuristic::greedy;
use crate::inference::{GoalBelief, InferenceModel};
use crate::layout::{Layout, TaskKind};
use crate::plan::{allocate_from, JointPlan, Problem, Solver};
use crate::world::{DoneBy, Tasks, AT};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotKind {
    Fixed,
    Reactive,
    BayesianPredictive,
    OraclePredictive,
}

impl RobotKind {
    pub const ALL: [RobotKind; 4] = [
        Self::Fixed,
        Self::Reactive,
        Self::BayesianPredictive,
        Self::OraclePredictive,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Reactive => "reactive",
            Self::BayesianPredictive => "bayesian_predictive",
            Self::OraclePredictive => "oracle_predictive",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotConfig {
    pub kind: RobotKind,
    pub inference: InferenceModel,
    pub solver: Solver,
}

impl RobotConfig {
    pub fn new(kind: RobotKind) -> Self {
        Self {
            kind,
            inference: InferenceModel::default(),
            solver: Solver::Milp,
        }
    }
}

/// Why the robot planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    Start,
    /// Its own list ran out with tasks left.
    Exhausted,
    /// Both wait at different joint tasks.
    Deadlock,
    /// The person reached a task (reactive).
    PersonReached,
    /// The known (oracle) or inferred (Bayesian) next task of the person is
    /// not the plan's.
    Deviation,
}

/// One (re-)plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanChange {
    pub step: u32,
    pub reason: Reason,
    /// The person's first task the plan was made with (layout ids).
    pub person_first: Option<usize>,
    /// Both agents' sequences (layout ids).
    pub plan: JointPlan,
    /// The plan's makespan from now, s.
    pub makespan: f64,
    /// Wall time of the solve, microseconds (not reproducible).
    pub solve_us: u64,
}

/// What the robot sees each step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    pub step: u32,
    pub person: P2,
    pub robot: P2,
    pub tasks: &'a Tasks,
    /// The person's next task, for the oracle only.
    pub oracle_goal: Option<usize>,
}

#[derive(Debug, Clone)]
pub struct Robot {
    pub config: RobotConfig,
    layout: Layout,
    pub plan: JointPlan,
    pub belief: GoalBelief,
    prev_person: Option<P2>,
    done_seen: Vec<bool>,
    person_waiting: Option<usize>,
    pub changes: Vec<PlanChange>,
}

impl Robot {
    pub fn new(config: RobotConfig, layout: &Layout) -> Self {
        let n = layout.tasks.len();
        let belief = GoalBelief::uniform(
            (0..n).collect(),
            layout.tasks.iter().map(|t| t.at).collect(),
        );
        Self {
            config,
            layout: layout.clone(),
            plan: JointPlan::default(),
            belief,
            prev_person: None,
            done_seen: vec![false; n],
            person_waiting: None,
            changes: Vec::new(),
        }
    }

    fn pending(&self, seq: &[usize], tasks: &Tasks) -> Vec<usize> {
        seq.iter().copied().filter(|&j| !tasks.is_done(j)).collect()
    }

    /// The plan's next task for the person.
    pub fn planned_person_next(&self, tasks: &Tasks) -> Option<usize> {
        self.pending(&self.plan.person, tasks).first().copied()
    }

    /// Sees `obs`, re-plans if its kind says so, and returns the task it
    /// heads for (`None`: it stays).
    pub fn decide(&mut self, obs: &Observation) -> Option<usize> {
        let tasks = obs.tasks;
        let mut reached = false;
        for j in 0..self.done_seen.len() {
            if tasks.is_done(j) && !self.done_seen[j] {
                self.done_seen[j] = true;
                self.belief.remove(j);
                let by = tasks.done[j].map(|d| d.1);
                if by != Some(DoneBy::Robot) && obs.person.dist(self.layout.tasks[j].at) <= AT {
                    reached = true;
                }
            }
        }
        if reached {
            let rem = tasks.remaining();
            let at = rem.iter().map(|&j| self.layout.tasks[j].at).collect();
            self.belief = GoalBelief::uniform(rem, at);
        } else if let Some(prev) = self.prev_person {
            self.belief.update(&self.config.inference, prev, obs.person);
        }
        self.prev_person = Some(obs.person);
        let waiting = tasks.waiting_at(&self.layout, obs.person);
        if waiting.is_some() && waiting != self.person_waiting {
            reached = true;
            let w = waiting.unwrap_or_default();
            self.belief = GoalBelief::uniform(vec![w], vec![self.layout.tasks[w].at]);
        }
        self.person_waiting = waiting;
        if tasks.all_done() {
            return None;
        }

        let robot_waiting = tasks.waiting_at(&self.layout, obs.robot);
        let mine = self.pending(&self.plan.robot, tasks);
        let planned = self.planned_person_next(tasks);
        let known = match self.config.kind {
            RobotKind::OraclePredictive => waiting.or(obs.oracle_goal),
            RobotKind::BayesianPredictive => waiting.or_else(|| {
                let m = self.belief.map()?;
                let strict = planned
                    .is_none_or(|p| self.belief.probability(m) > self.belief.probability(p) + 1e-9);
                strict.then_some(m)
            }),
            _ => waiting,
        };
        let trigger = if self.changes.is_empty() {
            Some(Reason::Start)
        } else if let (Some(h), Some(r)) = (waiting, robot_waiting) {
            (h != r).then_some(Reason::Deadlock)
        } else {
            None
        };
        let trigger = trigger.or_else(|| {
            if mine.is_empty() && !self.plan.robot.is_empty() {
                return Some(Reason::Exhausted);
            }
            match self.config.kind {
                RobotKind::Fixed => None,
                RobotKind::Reactive => reached.then_some(Reason::PersonReached),
                RobotKind::OraclePredictive | RobotKind::BayesianPredictive => {
                    (known.is_some() && known != planned).then_some(Reason::Deviation)
                }
            }
        });
        if let Some(reason) = trigger {
            let first = match reason {
                Reason::Start => None,
                _ => known,
            };
            self.replan(obs, reason, first);
        }
        let next = self.pending(&self.plan.robot, tasks).first().copied();
        next
    }

    fn replan(&mut self, obs: &Observation, reason: Reason, person_first: Option<usize>) {
        let rem = obs.tasks.remaining();
        let p = Problem {
            person: obs.person,
            robot: obs.robot,
            tasks: rem.iter().map(|&j| self.layout.tasks[j]).collect(),
            ids: rem.clone(),
            speed: self.layout.speed,
            person_first: person_first.and_then(|f| rem.iter().position(|&j| j == f)),
        };
        // The old plan, with the new first task put first, bounds the new
        // one from above (the start plan has none and takes list scheduling's).
        let incumbent = p.repaired(&p.from_ids(&self.plan));
        let t0 = Instant::now();
        let (plan, makespan) = match allocate_from(&p, self.config.solver, incumbent.as_ref()) {
            Ok(a) => (a.plan, a.makespan),
            Err(_) => {
                let g = greedy(&p);
                let m = p.makespan(&g).unwrap_or(f64::INFINITY);
                (g, m)
            }
        };
        let solve_us = t0.elapsed().as_micros() as u64;
        self.plan = p.to_ids(&plan);
        self.changes.push(PlanChange {
            step: obs.step,
            reason,
            person_first,
            plan: self.plan.clone(),
            makespan,
            solve_us,
        });
    }

    /// One-agent tasks of its own list (for reports).
    pub fn own_one_agent(&self) -> usize {
        self.plan
            .robot
            .iter()
            .filter(|&&j| self.layout.tasks[j].kind == TaskKind::One)
            .count()
    }
}
