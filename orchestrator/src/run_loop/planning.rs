//! The loop's side of planned robots: it checks what they chose against
//! the truth (obstacles, field, reach) and moves them.

use std::collections::BTreeMap;

use protocol::agent_to_orchestrator::Report;
use protocol::planning::{PlanReport, PlannerSpec};
use protocol::sensor::Reading;
use protocol::{AgentId, Pose, Step};
use serde_json::json;

use super::observe::Planned;
use super::{Clock, ClockError};
use crate::world::obstacle::clearance;
use crate::world::WorldState;

/// Slack on the reach check for rounding in the agent's integration.
const REACH_SLACK: f64 = 1e-6;

impl Clock<'_, '_> {
    /// What every planned robot chose at step `k`, with its clearance and
    /// the error of the estimate it planned on.
    pub(super) fn planned<'r>(&self, reports: &'r BTreeMap<AgentId, Report>, state: &WorldState) -> Vec<Planned<'r>> {
        let Some(planning) = self.scenario.planning else { return Vec::new() };
        reports
            .iter()
            .filter_map(|(&agent, report)| {
                let i = usize::from(agent);
                let plan = report.plan.as_ref().filter(|_| self.world.is_planned(i))?;
                let pose = state.robots[i];
                let clearance = self
                    .scenario
                    .obstacles
                    .iter()
                    .zip(&state.obstacles)
                    .map(|(o, &c)| clearance(o.shape, c, pose.position()))
                    .reduce(f64::min);
                let detected = report.readings.first().is_some_and(|r| r.reading != Reading::Miss);
                let error = planner_error(&planning.planner, report, plan, state);
                let speed_now = self.speeds.get(&agent).copied().unwrap_or(0.0);
                Some(Planned { agent, plan, detected, clearance, error, speed_now })
            })
            .collect()
    }

    /// Moves every planned robot for step `k + 1`. A move that leaves the
    /// field or goes further than the robot's speed allows is refused (the
    /// robot stays) and recorded, and so is a robot inside an obstacle or
    /// closer to one than the planner's safe distance.
    pub(super) fn apply_moves(&mut self, k: Step, planned: &[Planned<'_>], state: &WorldState) -> Result<(), ClockError> {
        let Some(planning) = self.scenario.planning else { return Ok(()) };
        let safe = match planning.planner {
            PlannerSpec::Search(s) => s.safe_distance,
            PlannerSpec::Tracking(_) => 0.0,
            PlannerSpec::Follow(f) => f.obstacle_clearance.min(0.0),
        };
        for p in planned {
            let i = usize::from(p.agent);
            if let Some(d) = p.clearance.filter(|&d| d < 0.0) {
                self.record.event(k, "collision", json!({ "agent": p.agent, "clearance": d }))?;
            } else if let Some(d) = p.clearance.filter(|&d| d < safe) {
                // Closer than the planner was told to stay: not a crash, but
                // what a safety claim is about, so it is on the record.
                // The move here was chosen at the step before; its safety
                // layer said whether it expected to keep the safe distance.
                let verdict = self.verdicts.get(&p.agent).cloned().flatten();
                let unavoidable = verdict.as_deref().is_some_and(|v| v.starts_with("Unavoidable"));
                self.record.event(k, "safety_breach", json!({
                    "agent": p.agent, "clearance": d, "safe_distance": safe,
                    "unavoidable": unavoidable, "plan_fallback": verdict,
                }))?;
            }
            self.verdicts.insert(p.agent, p.plan.fallback.clone());
            self.speeds.insert(p.agent, p.plan.speed);
            let next = p.plan.next;
            match self.check_move(state.robots[i], next, planning.limits.v_max * planning.dt) {
                Ok(()) => self.world.drive(i, next),
                Err(reason) => {
                    self.record.event(k, "move_refused", json!({
                        "agent": p.agent, "reason": reason, "to": [next.x, next.y, next.theta],
                    }))?;
                }
            }
        }
        Ok(())
    }

    fn check_move(&self, from: Pose, to: Pose, reach: f64) -> Result<(), String> {
        let g = self.scenario.grid;
        let inside = to.x >= g.x_min && to.x <= g.x_max && to.y >= g.y_min && to.y <= g.y_max;
        if !inside {
            return Err(format!("({}, {}) is outside the field", to.x, to.y));
        }
        let moved = from.position().dist(to.position());
        if moved > reach + REACH_SLACK {
            return Err(format!("moved {moved} m in one step, more than v_max * dt = {reach} m"));
        }
        Ok(())
    }
}

/// The error of the estimate the planner used: the Kalman mean (Planner A)
/// or the MAP of the posterior it plans on (Planner B), for target 0.
fn planner_error(planner: &PlannerSpec, report: &Report, plan: &PlanReport, state: &WorldState) -> Option<f64> {
    let truth = *state.targets.first()?;
    match planner {
        PlannerSpec::Tracking(_) => plan.kalman.map(|k| k.mean.dist(truth)),
        // The person estimates' errors are in `follow.csv`'s companions.
        PlannerSpec::Follow(_) => None,
        PlannerSpec::Search(s) => {
            report.estimates.iter().find(|e| e.estimator == s.estimator && e.target == 0).map(|e| e.map.dist(truth))
        }
    }
}
