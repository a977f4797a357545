//! `measurements.csv`: every reading every reporting agent made.

use protocol::sensor::Reading;
use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,agent,target,detected,z1,z2";

/// One reading; `z1`, `z2` empty where the sensor gave no such value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub agent: u16,
    pub target: u16,
    #[serde(with = "format::flag")]
    pub detected: bool,
    #[serde(with = "format::opt_float")]
    pub z1: Option<f64>,
    #[serde(with = "format::opt_float")]
    pub z2: Option<f64>,
}

impl Row {
    pub fn new(step: u32, agent: u16, target: u16, reading: &Reading) -> Self {
        let (detected, z1, z2) = match reading {
            Reading::Miss => (false, None, None),
            Reading::Scalar(z) => (true, Some(*z), None),
            Reading::Planar(v) => (true, Some(v.x), Some(v.y)),
        };
        Self { step, agent, target, detected, z1, z2 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Vec2;

    #[test]
    fn round_trip() {
        let rows = [
            Row::new(1, 0, 0, &Reading::Miss),
            Row::new(1, 1, 0, &Reading::Scalar(2.5)),
            Row::new(1, 2, 0, &Reading::Planar(Vec2::new(-1.0, 1e-7))),
        ];
        crate::csv_file::assert_round_trip(HEADER, &rows);
        let bytes = crate::csv_file::to_bytes(HEADER, &rows).unwrap();
        assert_eq!(String::from_utf8(bytes).unwrap(), format!("{HEADER}\n1,0,0,0,,\n1,1,0,1,2.5,\n1,2,0,1,-1,0.0000001\n"));
    }
}
