//! A feasible plan fast: list scheduling that repeatedly gives the task
//! that would be done earliest to the agent(s) that would do it (a joint
//! task to both). Its makespan bounds the MILP's times from above, which
//! sizes the big-M and prunes arcs.

use crate::layout::TaskKind;
use crate::plan::{JointPlan, Problem};

pub fn greedy(p: &Problem) -> JointPlan {
    let n = p.n();
    let mut left: Vec<bool> = vec![true; n];
    let (mut ph, mut pr) = (p.person, p.robot);
    let (mut th, mut tr) = (0.0f64, 0.0f64);
    let mut plan = JointPlan::default();
    let mut first = p.person_first;
    for _ in 0..n {
        // (completion, task, who): who 0 person, 1 robot, 2 both.
        let mut best: Option<(f64, usize, u8)> = None;
        let mut consider = |c: f64, j: usize, who: u8| {
            if best.is_none_or(|b| c < b.0 - 1e-12) {
                best = Some((c, j, who));
            }
        };
        for j in (0..n).filter(|&j| left[j]) {
            let at = p.tasks[j].at;
            let person_may = first.is_none_or(|f| f == j);
            match p.tasks[j].kind {
                TaskKind::One => {
                    if person_may {
                        consider(th + p.time(ph, at), j, 0);
                    }
                    if first != Some(j) {
                        consider(tr + p.time(pr, at), j, 1);
                    }
                }
                TaskKind::Joint => {
                    if person_may {
                        consider((th + p.time(ph, at)).max(tr + p.time(pr, at)), j, 2);
                    }
                }
            }
        }
        let Some((c, j, who)) = best else { break };
        left[j] = false;
        let at = p.tasks[j].at;
        if who != 1 {
            plan.person.push(j);
            ph = at;
            th = c;
            first = None;
        }
        if who != 0 {
            plan.robot.push(j);
            pr = at;
            tr = c;
        }
    }
    plan
}
