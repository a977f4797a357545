//! `aggregate.csv` of `--trials`: the trials' estimates summed up per step,
//! estimator and target (the meaning of each column: RECORD.md).

use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,estimator,target,trials,samples,error_mean,error_sd_trials,error_sd_pooled,entropy_mean,entropy_sd_trials,entropy_sd_pooled";

/// One step, estimator and target; a standard deviation of fewer than two
/// values is empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub estimator: String,
    pub target: u32,
    pub trials: usize,
    pub samples: usize,
    #[serde(with = "format::float")]
    pub error_mean: f64,
    #[serde(with = "format::opt_float")]
    pub error_sd_trials: Option<f64>,
    #[serde(with = "format::opt_float")]
    pub error_sd_pooled: Option<f64>,
    #[serde(with = "format::float")]
    pub entropy_mean: f64,
    #[serde(with = "format::opt_float")]
    pub entropy_sd_trials: Option<f64>,
    #[serde(with = "format::opt_float")]
    pub entropy_sd_pooled: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let rows = [Row {
            step: 2,
            estimator: "lifo".into(),
            target: 0,
            trials: 1,
            samples: 1,
            error_mean: 1.0,
            error_sd_trials: None,
            error_sd_pooled: Some(0.5f64.sqrt()),
            entropy_mean: 1.0,
            entropy_sd_trials: None,
            entropy_sd_pooled: None,
        }];
        crate::csv_file::assert_round_trip(HEADER, &rows);
        let bytes = crate::csv_file::to_bytes(HEADER, &rows).unwrap();
        assert!(String::from_utf8(bytes).unwrap().ends_with("\n2,lifo,0,1,1,1,,0.7071067811865476,1,,\n"));
    }
}
