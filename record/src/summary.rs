//! `summary.json`: the final figures, written when the run ends (keys and
//! meanings: RECORD.md). Read tolerantly: a key missing from a hand-made
//! or older file takes its default.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::figures::EstimatorFigures;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Summary {
    /// By estimator name, `cf` included.
    pub estimators: BTreeMap<String, EstimatorSummary>,
    pub wall_time_s: Option<f64>,
    pub steps_completed: u32,
    pub agents_lost: Vec<LostAgent>,
    pub topology: Option<TopologySummary>,
    pub messages: Option<MessageSummary>,
    /// Only with planned robots.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub planning: Option<PlanningSummary>,
}

/// One estimator's final figures; a mean over no agent is null.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EstimatorSummary {
    pub final_mean_error: Option<f64>,
    pub final_mean_entropy: Option<f64>,
    pub mean_bytes_per_link_per_step: f64,
    pub peak_cb_pairs: u32,
    pub agents_at_final_step: usize,
}

impl From<&EstimatorFigures> for EstimatorSummary {
    fn from(f: &EstimatorFigures) -> Self {
        Self {
            final_mean_error: f.final_mean_error,
            final_mean_entropy: f.final_mean_entropy,
            mean_bytes_per_link_per_step: f.mean_bytes_per_link_per_step,
            peak_cb_pairs: f.peak_cb_pairs,
            agents_at_final_step: f.agents_at_final_step,
        }
    }
}

/// A process that ended before the run did, or exited non-zero at its end.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LostAgent {
    pub agent: u16,
    pub step: u32,
    #[serde(default)]
    pub code: Option<i32>,
    #[serde(default)]
    pub signal: Option<i32>,
}

/// The connectivity figures of Definition 1 over the run's link sets.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct TopologySummary {
    pub frequently_jointly_strongly_connected: Option<bool>,
    pub interval_bound_t_u: Option<usize>,
    pub dissemination_bound_n_t_u: Option<usize>,
}

/// Peer messages summed over agents and steps.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct MessageSummary {
    pub accepted: u64,
    pub dropped_link_down: u64,
    pub rejected: u64,
    /// Neighbours' messages of the step before that had not come when an
    /// agent's bounded wait for them ended (over Zenoh; 0 over shared
    /// memory), summed over agents and steps.
    pub never_came: u64,
}

/// `planning`: one entry per planned robot.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlanningSummary {
    pub agents: Vec<PlanAgentSummary>,
}

/// PLANNING.md's measures of one planned robot.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlanAgentSummary {
    pub agent: u16,
    pub first_detection: Option<u32>,
    pub localised_at: Option<u32>,
    pub in_view_after_detection: Option<f64>,
    pub min_clearance: Option<f64>,
    pub solve_us_median: Option<u32>,
    pub solve_us_p99: Option<u32>,
    pub fallbacks: u32,
    pub final_error: Option<f64>,
}

impl Summary {
    /// The JSON value written to `summary.json`.
    pub fn to_json(&self) -> serde_json::Value {
        // Only maps with string keys and plain values: cannot fail.
        serde_json::to_value(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The shape `Scoreboard::summary` wrote with `json!` before this type.
    #[test]
    fn round_trip_and_the_old_shape() {
        let old = json!({
            "estimators": {
                "cf": { "final_mean_error": 0.5, "final_mean_entropy": -0.0, "mean_bytes_per_link_per_step": 0.0, "peak_cb_pairs": 0, "agents_at_final_step": 1 },
                "lifo": { "final_mean_error": null, "final_mean_entropy": null, "mean_bytes_per_link_per_step": 12.5, "peak_cb_pairs": 6, "agents_at_final_step": 0 },
            },
            "wall_time_s": 1.25,
            "steps_completed": 50,
            "agents_lost": [{ "agent": 2, "step": 20, "code": null, "signal": 9 }],
            "topology": { "frequently_jointly_strongly_connected": true, "interval_bound_t_u": 1, "dissemination_bound_n_t_u": null },
            "messages": { "accepted": 10, "dropped_link_down": 2, "rejected": 0, "never_came": 0 },
            "planning": { "agents": [{ "agent": 0, "first_detection": 3, "localised_at": null, "in_view_after_detection": 0.75,
                "min_clearance": null, "solve_us_median": 900, "solve_us_p99": 4100, "fallbacks": 0, "final_error": 0.25 }] },
        });
        let s: Summary = serde_json::from_value(old.clone()).unwrap();
        assert_eq!(s.to_json(), old);
        let text = |v: &serde_json::Value| serde_json::to_string_pretty(v).unwrap();
        assert_eq!(text(&s.to_json()), text(&old));
        let mut without = s.clone();
        without.planning = None;
        assert!(without.to_json().get("planning").is_none());
    }

    #[test]
    fn a_nan_mean_is_null_as_json_writes_it() {
        let e = EstimatorSummary { final_mean_error: Some(f64::NAN), ..Default::default() };
        assert_eq!(serde_json::to_value(e).unwrap()["final_mean_error"], serde_json::Value::Null);
    }
}
