//! `plan_paths.csv`: each planned robot's planned positions, `i = 1..H`
//! for the steps `step + i` (m).

use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,agent,i,x,y";

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub agent: u16,
    pub i: usize,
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
        let rows = [Row { step: 1, agent: 2, i: 1, x: 0.25, y: 3.0 }, Row { step: 1, agent: 2, i: 2, x: 0.5, y: 3.5 }];
        crate::csv_file::assert_round_trip(HEADER, &rows);
    }
}
