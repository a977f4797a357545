//! The allocation problem of Eq. 6.2 and a joint plan's makespan.

use serde::{Deserialize, Serialize};

use crate::geom::P2;
use crate::layout::{Task, TaskKind};

/// What is left to allocate: both agents' positions now, the remaining
/// tasks (with their ids in the layout), and, if the person's next task is
/// known or inferred, that task (an index into `tasks`): it is the
/// person's first (constraint 7 of appendix A.4).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub person: P2,
    pub robot: P2,
    pub tasks: Vec<Task>,
    pub ids: Vec<usize>,
    pub speed: f64,
    pub person_first: Option<usize>,
}

/// Each agent's sequence of tasks (indices into the problem's `tasks`):
/// every one-agent task in exactly one of them, every joint task in both.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct JointPlan {
    pub person: Vec<usize>,
    pub robot: Vec<usize>,
}

impl Problem {
    pub fn n(&self) -> usize {
        self.tasks.len()
    }

    pub fn time(&self, a: P2, b: P2) -> f64 {
        a.dist(b) / self.speed
    }

    /// Whether `plan` is an allocation of this problem (constraints 1-4, 7).
    pub fn is_allocation(&self, plan: &JointPlan) -> bool {
        let n = self.n();
        let mut seen = vec![[0u8; 2]; n];
        for (a, seq) in [&plan.person, &plan.robot].into_iter().enumerate() {
            for &j in seq {
                if j >= n || seen[j][a] > 0 {
                    return false;
                }
                seen[j][a] = 1;
            }
        }
        let ok = self.tasks.iter().zip(&seen).all(|(t, s)| match t.kind {
            TaskKind::One => s[0] + s[1] == 1,
            TaskKind::Joint => s[0] == 1 && s[1] == 1,
        });
        ok && self
            .person_first
            .is_none_or(|f| plan.person.first() == Some(&f))
    }

    /// The completion times of `plan`: `(person's, robot's)` last task, or
    /// `None` if it is no allocation or deadlocks (the agents would wait at
    /// different joint tasks).
    pub fn times(&self, plan: &JointPlan) -> Option<(f64, f64)> {
        if !self.is_allocation(plan) {
            return None;
        }
        self.times_unchecked(&plan.person, &plan.robot)
    }

    /// [`Self::times`] without the allocation check.
    pub fn times_unchecked(&self, h: &[usize], r: &[usize]) -> Option<(f64, f64)> {
        let (mut ih, mut ir) = (0, 0);
        let (mut th, mut tr) = (0.0, 0.0);
        let (mut ph, mut pr) = (self.person, self.robot);
        loop {
            while ih < h.len() && self.tasks[h[ih]].kind == TaskKind::One {
                let at = self.tasks[h[ih]].at;
                th += self.time(ph, at);
                ph = at;
                ih += 1;
            }
            while ir < r.len() && self.tasks[r[ir]].kind == TaskKind::One {
                let at = self.tasks[r[ir]].at;
                tr += self.time(pr, at);
                pr = at;
                ir += 1;
            }
            if ih == h.len() && ir == r.len() {
                return Some((th, tr));
            }
            if ih < h.len() && ir < r.len() && h[ih] == r[ir] {
                let at = self.tasks[h[ih]].at;
                let t = (th + self.time(ph, at)).max(tr + self.time(pr, at));
                th = t;
                tr = t;
                ph = at;
                pr = at;
                ih += 1;
                ir += 1;
            } else {
                return None;
            }
        }
    }

    /// The makespan of `plan` (Eq. 6.2's objective), `None` if infeasible.
    pub fn makespan(&self, plan: &JointPlan) -> Option<f64> {
        self.times(plan).map(|(h, r)| h.max(r))
    }

    /// `plan` (indices into this problem's tasks) made an allocation with
    /// the problem's `person_first` first for the person: the re-plan's
    /// incumbent, the old plan changed as little as the new first task
    /// asks. A joint first task moves to the front of the robot's joint
    /// tasks too, so both still do their joint tasks in one order. `None`
    /// if `plan` does not cover the tasks.
    pub fn repaired(&self, plan: &JointPlan) -> Option<JointPlan> {
        let mut out = plan.clone();
        if let Some(f) = self.person_first {
            out.person.retain(|&j| j != f);
            out.person.insert(0, f);
            match self.tasks.get(f)?.kind {
                TaskKind::One => out.robot.retain(|&j| j != f),
                TaskKind::Joint => {
                    let first_joint = |r: &[usize]| {
                        r.iter()
                            .position(|&j| {
                                self.tasks.get(j).is_some_and(|t| t.kind == TaskKind::Joint)
                            })
                            .unwrap_or(r.len())
                    };
                    if out.robot.get(first_joint(&out.robot)) != Some(&f) {
                        out.robot.retain(|&j| j != f);
                        let at = first_joint(&out.robot);
                        out.robot.insert(at, f);
                    }
                }
            }
        }
        self.times(&out).map(|_| out)
    }

    /// Layout task ids as indices into this problem's tasks (ids no longer
    /// in it are dropped).
    pub fn from_ids(&self, plan: &JointPlan) -> JointPlan {
        let index = |v: &[usize]| -> Vec<usize> {
            v.iter()
                .filter_map(|id| self.ids.iter().position(|i| i == id))
                .collect()
        };
        JointPlan {
            person: index(&plan.person),
            robot: index(&plan.robot),
        }
    }

    /// The plan's sequences as layout task ids.
    pub fn to_ids(&self, plan: &JointPlan) -> JointPlan {
        JointPlan {
            person: plan.person.iter().map(|&j| self.ids[j]).collect(),
            robot: plan.robot.iter().map(|&j| self.ids[j]).collect(),
        }
    }
}

/// How an allocation is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// The MILP of appendix A.4 (`good_lp`, microlp or HiGHS).
    #[default]
    Milp,
    /// Every allocation and order (small problems only).
    Exhaustive,
}

/// A solved allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    pub plan: JointPlan,
    pub makespan: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AllocError {
    #[error("no allocation is feasible")]
    Infeasible,
    #[error("the MILP solver failed: {0}")]
    Solver(String),
}

/// Up to this many tasks `Solver::Milp` is the MILP; above, exhaustive
/// search, which finds the same optimum (tests
/// `milp_equals_exhaustive_search*`) in under 10 ms at 7 tasks. microlp's
/// worst at 5 tasks is 58 ms (start) and 25 ms (re-plan), inside a 0.1 s
/// step; at 6 it is 396 ms and 221 ms, and at 7 seconds
/// (benches/allocation.rs).
pub const MILP_MAX_TASKS: usize = 5;

/// Solves `p` with `solver`.
#[cfg(feature = "robot")]
pub fn allocate(p: &Problem, solver: Solver) -> Result<Allocation, AllocError> {
    allocate_from(p, solver, None)
}

/// Solves `p` with `solver`; the MILP takes `incumbent` (a plan of `p`,
/// e.g. the previous plan [`Problem::repaired`]) as its upper bound and
/// warm start when it beats list scheduling.
#[cfg(feature = "robot")]
pub fn allocate_from(
    p: &Problem,
    solver: Solver,
    incumbent: Option<&JointPlan>,
) -> Result<Allocation, AllocError> {
    if p.tasks.is_empty() {
        return Ok(Allocation {
            plan: JointPlan::default(),
            makespan: 0.0,
        });
    }
    match solver {
        Solver::Milp if p.n() <= MILP_MAX_TASKS => crate::milp::solve_from(p, incumbent),
        Solver::Milp | Solver::Exhaustive => {
            crate::exhaustive::solve(p).ok_or(AllocError::Infeasible)
        }
    }
}

/// When each task of `plan` is done (`None` if it deadlocks).
pub fn completion_times(p: &Problem, plan: &JointPlan) -> Option<Vec<f64>> {
    let mut out = vec![0.0; p.n()];
    let (h, r) = (&plan.person, &plan.robot);
    let (mut ih, mut ir) = (0, 0);
    let (mut th, mut tr) = (0.0, 0.0);
    let (mut ph, mut pr) = (p.person, p.robot);
    loop {
        while ih < h.len() && p.tasks[h[ih]].kind == TaskKind::One {
            th += p.time(ph, p.tasks[h[ih]].at);
            ph = p.tasks[h[ih]].at;
            out[h[ih]] = th;
            ih += 1;
        }
        while ir < r.len() && p.tasks[r[ir]].kind == TaskKind::One {
            tr += p.time(pr, p.tasks[r[ir]].at);
            pr = p.tasks[r[ir]].at;
            out[r[ir]] = tr;
            ir += 1;
        }
        if ih == h.len() && ir == r.len() {
            return Some(out);
        }
        if ih < h.len() && ir < r.len() && h[ih] == r[ir] {
            let at = p.tasks[h[ih]].at;
            let tt = (th + p.time(ph, at)).max(tr + p.time(pr, at));
            th = tt;
            tr = tt;
            ph = at;
            pr = at;
            out[h[ih]] = tt;
            ih += 1;
            ir += 1;
        } else {
            return None;
        }
    }
}
