//! `robots.csv`: the true pose each robot senses from at each step.

use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,agent,x,y,theta";

/// One robot at one step: position (m) and heading (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub agent: u16,
    #[serde(with = "format::float")]
    pub x: f64,
    #[serde(with = "format::float")]
    pub y: f64,
    #[serde(with = "format::float")]
    pub theta: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let rows = [Row { step: 1, agent: 0, x: 0.5, y: 2.0, theta: -std::f64::consts::PI }];
        crate::csv_file::assert_round_trip(HEADER, &rows);
    }
}
