//! `measurements.csv`: every reading every reporting agent made.

use protocol::sensor::Reading;
use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,agent,target,detected,z1,z2,sensor";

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
    /// The kind of sensor that made the reading (what `z1`, `z2` mean);
    /// `unknown` in a record from before the column.
    #[serde(default)]
    pub sensor: SensorKind,
}

/// `run.json`'s `agents[i].sensor.kind`, beside each reading.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    Range,
    Bearing,
    RangeBearing,
    LinearFov,
    Binary,
    #[default]
    #[serde(other)]
    Unknown,
}

impl SensorKind {
    /// The kind of a sensor's name (`SensorModel::kind`).
    pub fn of(name: &str) -> Self {
        match name {
            "range" => Self::Range,
            "bearing" => Self::Bearing,
            "range_bearing" => Self::RangeBearing,
            "linear_fov" => Self::LinearFov,
            "binary" => Self::Binary,
            _ => Self::Unknown,
        }
    }
}

impl Row {
    pub fn new(step: u32, agent: u16, target: u16, reading: &Reading, sensor: SensorKind) -> Self {
        let (detected, z1, z2) = match reading {
            Reading::Miss => (false, None, None),
            Reading::Scalar(z) => (true, Some(*z), None),
            Reading::Planar(v) => (true, Some(v.x), Some(v.y)),
        };
        Self { step, agent, target, detected, z1, z2, sensor }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Vec2;

    #[test]
    fn round_trip() {
        let rows = [
            Row::new(1, 0, 0, &Reading::Miss, SensorKind::Bearing),
            Row::new(1, 1, 0, &Reading::Scalar(2.5), SensorKind::Range),
            Row::new(1, 2, 0, &Reading::Planar(Vec2::new(-1.0, 1e-7)), SensorKind::RangeBearing),
        ];
        crate::csv_file::assert_round_trip(HEADER, &rows);
        let bytes = crate::csv_file::to_bytes(HEADER, &rows).unwrap();
        assert_eq!(String::from_utf8(bytes).unwrap(), format!("{HEADER}\n1,0,0,0,,,bearing\n1,1,0,1,2.5,,range\n1,2,0,1,-1,0.0000001,range_bearing\n"));
    }

    #[test]
    fn a_record_without_the_sensor_column_still_reads() {
        let bytes = b"step,agent,target,detected,z1,z2\n1,0,0,1,2.5,\n";
        let rows: Vec<Row> = crate::csv_file::parse(std::path::Path::new("m.csv"), bytes).unwrap();
        assert_eq!(rows[0].sensor, SensorKind::Unknown);
        assert_eq!(rows[0].z1, Some(2.5));
        assert_eq!(SensorKind::of("linear_fov"), SensorKind::LinearFov);
    }
}
