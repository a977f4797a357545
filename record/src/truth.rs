//! `truth.csv`: where each target really is at each step (m).

use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,target,x,y";

/// One target at one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub target: u16,
    #[serde(with = "format::float")]
    pub x: f64,
    #[serde(with = "format::float")]
    pub y: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let rows = [Row { step: 1, target: 0, x: 0.1 + 0.2, y: -0.0 }, Row { step: 2, target: 3, x: 1e-7, y: 100.0 }];
        crate::csv_file::assert_round_trip(HEADER, &rows);
    }
}
