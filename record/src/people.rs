//! The people files (chapter 5, RECORD.md): `people.csv` (the truth),
//! `person_estimates.csv` and `person_predictions.csv` (what each robot's
//! person estimators believe and predict) and `follow.csv` (a follower's
//! distance and speed difference to the person, and its clearance).
//! Created only for a scenario with people; flushed with each step.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::csv_file::CsvFile;
use crate::{format, RecordError};

pub const PEOPLE_HEADER: &str = "step,person,x,y,vx,vy";
pub const ESTIMATES_HEADER: &str = "step,agent,person,estimator,px,vx,py,vy,omega,turn_probability";
pub const PREDICTIONS_HEADER: &str = "step,agent,person,estimator,i,x,y";
pub const FOLLOW_HEADER: &str = "step,agent,person,distance,robot_speed,person_speed,clearance";

/// A person's true position at the step and velocity over its last sample (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonRow {
    pub step: u32,
    pub person: u16,
    #[serde(with = "format::float")]
    pub x: f64,
    #[serde(with = "format::float")]
    pub y: f64,
    #[serde(with = "format::float")]
    pub vx: f64,
    #[serde(with = "format::float")]
    pub vy: f64,
}

/// One person estimator's state after the step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimateRow {
    pub step: u32,
    pub agent: u16,
    pub person: u16,
    pub estimator: String,
    #[serde(with = "format::float")]
    pub px: f64,
    #[serde(with = "format::float")]
    pub vx: f64,
    #[serde(with = "format::float")]
    pub py: f64,
    #[serde(with = "format::float")]
    pub vy: f64,
    #[serde(with = "format::float")]
    pub omega: f64,
    #[serde(with = "format::float")]
    pub turn_probability: f64,
}

/// A predicted position `i` planner steps ahead.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionRow {
    pub step: u32,
    pub agent: u16,
    pub person: u16,
    pub estimator: String,
    pub i: usize,
    #[serde(with = "format::float")]
    pub x: f64,
    #[serde(with = "format::float")]
    pub y: f64,
}

/// A follower against the truth at the step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FollowRow {
    pub step: u32,
    pub agent: u16,
    pub person: u16,
    #[serde(with = "format::float")]
    pub distance: f64,
    #[serde(with = "format::float")]
    pub robot_speed: f64,
    #[serde(with = "format::float")]
    pub person_speed: f64,
    /// To the nearest obstacle boundary (negative inside); empty without obstacles.
    #[serde(with = "format::opt_float")]
    pub clearance: Option<f64>,
}

pub struct PeopleRecord {
    people: CsvFile<PersonRow>,
    estimates: CsvFile<EstimateRow>,
    predictions: CsvFile<PredictionRow>,
    follow: CsvFile<FollowRow>,
}

impl PeopleRecord {
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        Ok(Self {
            people: CsvFile::create(dir, "people.csv", PEOPLE_HEADER)?,
            estimates: CsvFile::create(dir, "person_estimates.csv", ESTIMATES_HEADER)?,
            predictions: CsvFile::create(dir, "person_predictions.csv", PREDICTIONS_HEADER)?,
            follow: CsvFile::create(dir, "follow.csv", FOLLOW_HEADER)?,
        })
    }

    pub fn person(&mut self, row: &PersonRow) -> Result<(), RecordError> {
        self.people.row(row)
    }

    pub fn estimate(&mut self, row: &EstimateRow) -> Result<(), RecordError> {
        self.estimates.row(row)
    }

    pub fn prediction(&mut self, row: &PredictionRow) -> Result<(), RecordError> {
        self.predictions.row(row)
    }

    pub fn follow(&mut self, row: &FollowRow) -> Result<(), RecordError> {
        self.follow.row(row)
    }

    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.people.flush()?;
        self.estimates.flush()?;
        self.predictions.flush()?;
        self.follow.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        crate::csv_file::assert_round_trip(PEOPLE_HEADER, &[PersonRow { step: 3, person: 0, x: 1.5, y: -2.0, vx: 0.25, vy: 1.0 }]);
        crate::csv_file::assert_round_trip(
            ESTIMATES_HEADER,
            &[EstimateRow { step: 1, agent: 2, person: 0, estimator: "pimm-ukf".into(), px: 1.0, vx: 0.5, py: 2.0, vy: -0.5, omega: 0.1, turn_probability: 0.3 }],
        );
        crate::csv_file::assert_round_trip(
            PREDICTIONS_HEADER,
            &[PredictionRow { step: 1, agent: 0, person: 0, estimator: "imm-ukf".into(), i: 3, x: 4.0, y: 5.0 }],
        );
        crate::csv_file::assert_round_trip(
            FOLLOW_HEADER,
            &[
                FollowRow { step: 2, agent: 0, person: 0, distance: 2.5, robot_speed: 1.0, person_speed: 1.2, clearance: None },
                FollowRow { step: 3, agent: 0, person: 0, distance: 2.5, robot_speed: 1.0, person_speed: 1.2, clearance: Some(3.0) },
            ],
        );
    }
}
