//! `obstacles.csv`: the true centre of each obstacle at each step (m).

use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,obstacle,x,y";

/// One obstacle's centre; `obstacle` indexes `run.json`'s `obstacles`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub obstacle: usize,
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
        crate::csv_file::assert_round_trip(HEADER, &[Row { step: 4, obstacle: 1, x: 25.0, y: -3.75 }]);
    }
}
