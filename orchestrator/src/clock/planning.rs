//! The orchestrator's side of planned robots: it records what they chose,
//! checks it against the truth (field, reach, obstacles) and moves them.

use std::collections::BTreeMap;

use protocol::agent_to_orchestrator::Report;
use protocol::sensor::Reading;
use protocol::{AgentId, Pose, Step};
use serde_json::json;

use super::{Clock, ClockError};
use protocol::planning::{PlanReport, PlannerSpec};

use record::planning::PlanRow;
use crate::score::planning::Observed;
use crate::world::obstacle::clearance;
use crate::world::WorldState;

/// Slack on the reach check for rounding in the agent's integration.
const REACH_SLACK: f64 = 1e-6;

impl Clock<'_> {
    /// `obstacles.csv` rows of step `k`.
    pub(super) fn record_obstacles(&mut self, k: Step, state: &WorldState) -> Result<(), ClockError> {
        if let Some(plans) = self.plans.as_mut() {
            for (o, p) in state.obstacles.iter().enumerate() {
                plans.obstacle(k, o, *p)?;
            }
        }
        Ok(())
    }

    /// Records every planned robot's step and moves it for step `k + 1`.
    /// A move that leaves the field or goes further than the robot's speed
    /// allows is refused (the robot stays) and recorded.
    pub(super) fn apply_plans(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, state: &WorldState) -> Result<(), ClockError> {
        let Some(planning) = self.scenario.planning else { return Ok(()) };
        let name = planning.planner.name();
        for (&agent, report) in reports {
            let i = usize::from(agent);
            let Some(plan) = report.plan.as_ref().filter(|_| self.world.is_planned(i)) else { continue };
            let pose = state.robots[i];
            let nearest = self
                .scenario
                .obstacles
                .iter()
                .zip(&state.obstacles)
                .map(|(o, &c)| clearance(o.shape, c, pose.position()))
                .reduce(f64::min);
            let detected = report.readings.first().is_some_and(|r| r.reading != Reading::Miss);
            if let Some(plans) = self.plans.as_mut() {
                plans.plan(&PlanRow { step: k, agent, planner: name, plan, clearance: nearest, detected })?;
            }
            let error = planner_error(&planning.planner, report, plan, state);
            self.score.plans.observe(agent, &Observed { step: k, plan, detected, clearance: nearest, error });
            if let Some(d) = nearest.filter(|&d| d < 0.0) {
                self.record.event(k, "collision", json!({ "agent": agent, "clearance": d }))?;
            }
            match self.check_move(pose, plan.next, planning.limits.v_max * planning.dt) {
                Ok(()) => self.world.drive(i, plan.next),
                Err(reason) => {
                    self.record.event(k, "move_refused", json!({
                        "agent": agent, "reason": reason, "to": [plan.next.x, plan.next.y, plan.next.theta],
                    }))?;
                }
            }
        }
        if let Some(plans) = self.plans.as_mut() {
            plans.flush()?;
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
        PlannerSpec::Search(s) => {
            report.estimates.iter().find(|e| e.estimator == s.estimator && e.target == 0).map(|e| e.map.dist(truth))
        }
    }
}
