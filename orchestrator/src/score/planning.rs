//! PLANNING.md's measures, per planned robot: steps to first detection and
//! to localisation, the fraction of steps with the target in view after
//! the first detection, the closest approach to any obstacle, solver time
//! (median, p99) and fallbacks, and the final error of the estimate the
//! planner used.

use std::collections::BTreeMap;

use protocol::planning::PlanReport;
use protocol::{AgentId, Step};
use record::summary::{PlanAgentSummary, PlanningSummary};
use serde_json::Value;

#[derive(Debug, Clone, Default)]
struct Robot {
    first_detection: Option<Step>,
    localised_at: Option<Step>,
    steps_after_detection: u32,
    in_view_after_detection: u32,
    min_clearance: Option<f64>,
    solve_us: Vec<u32>,
    fallbacks: u32,
    final_error: Option<f64>,
}

/// One planned robot's step, as scored.
pub struct Observed<'a> {
    pub step: Step,
    pub plan: &'a PlanReport,
    pub detected: bool,
    pub clearance: Option<f64>,
    /// Error of the planner's own estimate (Kalman mean or the posterior's
    /// MAP) against the truth.
    pub error: Option<f64>,
}

#[derive(Debug, Clone, Default)]
pub struct PlanScores {
    robots: BTreeMap<AgentId, Robot>,
}

impl PlanScores {
    pub fn observe(&mut self, agent: AgentId, o: &Observed<'_>) {
        let r = self.robots.entry(agent).or_default();
        if o.detected && r.first_detection.is_none() {
            r.first_detection = Some(o.step);
        }
        if r.first_detection.is_some() {
            r.steps_after_detection += 1;
            r.in_view_after_detection += u32::from(o.detected);
        }
        if o.plan.localised && r.localised_at.is_none() {
            r.localised_at = Some(o.step);
        }
        if let Some(c) = o.clearance {
            r.min_clearance = Some(r.min_clearance.map_or(c, |m| m.min(c)));
        }
        r.solve_us.push(o.plan.solve_us);
        r.fallbacks = o.plan.fallbacks;
        if o.error.is_some() {
            r.final_error = o.error;
        }
    }

    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// `summary.json`'s `planning`.
    pub fn summary(&self) -> Value {
        serde_json::to_value(PlanningSummary { agents: self.summary_agents() }).unwrap_or_default()
    }

    /// `summary.json`'s `planning.agents`, one per planned robot.
    pub fn summary_agents(&self) -> Vec<PlanAgentSummary> {
        self.robots
            .iter()
            .map(|(agent, r)| {
                let mut us = r.solve_us.clone();
                us.sort_unstable();
                PlanAgentSummary {
                    agent: *agent,
                    first_detection: r.first_detection,
                    localised_at: r.localised_at,
                    in_view_after_detection: (r.steps_after_detection > 0)
                        .then(|| f64::from(r.in_view_after_detection) / f64::from(r.steps_after_detection)),
                    min_clearance: r.min_clearance,
                    solve_us_median: percentile(&us, 0.5),
                    solve_us_p99: percentile(&us, 0.99),
                    fallbacks: r.fallbacks,
                    final_error: r.final_error,
                }
            })
            .collect()
    }

    /// Lines for the final table.
    pub fn table(&self) -> String {
        let mut out = String::new();
        for (agent, r) in &self.robots {
            let step = |s: Option<Step>| s.map_or_else(|| "never".to_owned(), |s| s.to_string());
            let mut us = r.solve_us.clone();
            us.sort_unstable();
            out.push_str(&format!(
                "planner agent {agent}: first detection {}, localised {}, in view {}, closest obstacle {}, solve median {} us p99 {} us, fallbacks {}\n",
                step(r.first_detection),
                step(r.localised_at),
                (r.steps_after_detection > 0).then(|| format!("{:.0}%", 100.0 * f64::from(r.in_view_after_detection) / f64::from(r.steps_after_detection))).unwrap_or_else(|| "-".into()),
                r.min_clearance.map_or_else(|| "-".into(), |c| format!("{c:.2} m")),
                percentile(&us, 0.5).unwrap_or(0),
                percentile(&us, 0.99).unwrap_or(0),
                r.fallbacks,
            ));
        }
        out
    }
}

/// Nearest-rank percentile of sorted samples (the report uses it too).
pub fn percentile(sorted: &[u32], q: f64) -> Option<u32> {
    if sorted.is_empty() {
        return None;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted.get(rank.clamp(1, sorted.len()) - 1).copied()
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Pose;

    fn plan(solve_us: u32, localised: bool) -> PlanReport {
        PlanReport {
            next: Pose::default(),
            speed: 0.0,
            input: [0.0, 0.0],
            planned: vec![],
            objective: 0.0,
            fallback: None,
            iterations: 1,
            solve_us,
            fallbacks: 0,
            kalman: None,
            pnd: None,
            components: 1,
            localised,
        }
    }

    #[test]
    fn detection_view_fraction_clearance_and_percentiles() {
        let mut s = PlanScores::default();
        let steps = [(false, 5.0), (true, 4.0), (false, 2.5), (true, 3.0), (true, 6.0)];
        for (k, &(detected, clearance)) in steps.iter().enumerate() {
            let p = plan(100 * (k as u32 + 1), k == 4);
            let step = k as Step + 1;
            s.observe(2, &Observed { step, plan: &p, detected, clearance: Some(clearance), error: Some(1.0) });
        }
        let v = s.summary()["agents"][0].clone();
        assert_eq!(v["first_detection"], 2);
        assert_eq!(v["localised_at"], 5);
        assert_eq!(v["in_view_after_detection"], 0.75);
        assert_eq!(v["min_clearance"], 2.5);
        assert_eq!(v["solve_us_median"], 300);
        assert_eq!(v["solve_us_p99"], 500);
    }
}
