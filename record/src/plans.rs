//! `plans.csv`: one row per planned robot per step whose report arrived
//! (the columns: RECORD.md).

use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,agent,planner,next_x,next_y,next_theta,speed,input1,input2,objective,iterations,solve_us,fallback,fallbacks,clearance,detected,kalman_x,kalman_y,tr_p,pnd,components,localised";

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub agent: u16,
    pub planner: String,
    #[serde(with = "format::float")]
    pub next_x: f64,
    #[serde(with = "format::float")]
    pub next_y: f64,
    #[serde(with = "format::float")]
    pub next_theta: f64,
    #[serde(with = "format::float")]
    pub speed: f64,
    #[serde(with = "format::float")]
    pub input1: f64,
    #[serde(with = "format::float")]
    pub input2: f64,
    /// `inf` for a fallback.
    #[serde(with = "format::float")]
    pub objective: f64,
    pub iterations: u32,
    /// Wall time of the planning step (µs): differs from run to run.
    pub solve_us: u32,
    /// Why the plan was not solved; empty when it was.
    pub fallback: Option<String>,
    /// Fallbacks so far.
    pub fallbacks: u32,
    #[serde(with = "format::opt_float")]
    pub clearance: Option<f64>,
    #[serde(with = "format::flag")]
    pub detected: bool,
    #[serde(with = "format::opt_float")]
    pub kalman_x: Option<f64>,
    #[serde(with = "format::opt_float")]
    pub kalman_y: Option<f64>,
    #[serde(with = "format::opt_float")]
    pub tr_p: Option<f64>,
    #[serde(with = "format::opt_float")]
    pub pnd: Option<f64>,
    pub components: u32,
    #[serde(with = "format::flag")]
    pub localised: bool,
}

/// A fallback reason as one field: commas, quotes and newlines become
/// spaces (the file is never quoted).
pub fn one_field(reason: &str) -> String {
    reason.replace([',', '\n', '"'], " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let rows = [
            Row { step: 1, agent: 0, planner: "tracking".into(), objective: 0.5, kalman_x: Some(1.0), kalman_y: Some(2.0), tr_p: Some(1e-7), ..Row::default() },
            Row {
                step: 1,
                agent: 1,
                planner: "search".into(),
                objective: f64::INFINITY,
                fallback: Some(one_field("QpFailed(a, \"b\")")),
                fallbacks: 1,
                clearance: Some(-0.25),
                detected: true,
                pnd: Some(0.9),
                components: 2,
                localised: true,
                ..Row::default()
            },
        ];
        crate::csv_file::assert_round_trip(HEADER, &rows);
        assert_eq!(rows[1].fallback.as_deref(), Some("QpFailed(a   b )"));
    }
}
