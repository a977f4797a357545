//! CF, the centralised filter (DBF.md section 5): one grid filter per target
//! that fuses every robot's reading of step `k` at step `k`, with no links
//! and no delay. It uses the agents' own filter code and their reported
//! readings, so it differs from them only in what it is given.

use std::collections::BTreeMap;

use estimation::filter::error::{GridError, PredictError};
use estimation::filter::grid::Grid;
use estimation::filter::pdf::Pdf;
use estimation::filter::predict::Predictor;
use estimation::filter::update::{update, Observation};
use estimation::belief;
use protocol::agent_to_orchestrator::{Estimate, Report};
use protocol::model::EstimatorKind;
use protocol::sensor::SensorSpec;
use protocol::{AgentId, Step};

use crate::scenario::Scenario;
use crate::world::WorldState;

#[derive(Debug, thiserror::Error)]
pub enum CfError {
    #[error("grid: {0}")]
    Grid(#[from] GridError),
    #[error("target model: {0}")]
    Model(#[from] PredictError),
}

struct Track {
    pdf: Pdf,
    predictor: Predictor,
}

pub struct Centralised {
    grid: Grid,
    sensors: Vec<SensorSpec>,
    tracks: Vec<Track>,
    /// Steps whose PDFs go into the record.
    pdf_steps: Vec<Step>,
}

impl Centralised {
    pub fn new(scenario: &Scenario) -> Result<Self, CfError> {
        let grid = Grid::new(scenario.grid)?;
        let tracks = scenario
            .targets
            .iter()
            .map(|t| Ok(Track { pdf: Pdf::uniform(&grid), predictor: Predictor::new(&grid, &t.model)? }))
            .collect::<Result<Vec<_>, CfError>>()?;
        let mut pdf_steps = scenario.pdf_steps.clone();
        pdf_steps.push(scenario.steps);
        Ok(Self { grid, sensors: scenario.sensors(), tracks, pdf_steps })
    }

    /// Predicts to step `k` and fuses every reading reported for it.
    pub fn step(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, state: &WorldState) -> Vec<Estimate> {
        let want_pdf = self.pdf_steps.contains(&k);
        let mut out = Vec::with_capacity(self.tracks.len());
        for (t, track) in self.tracks.iter_mut().enumerate() {
            let target = u16::try_from(t).unwrap_or(u16::MAX);
            let mut diverged = track.predictor.predict(&mut track.pdf).is_err();
            let observations: Vec<Observation<'_>> = reports
                .iter()
                .filter_map(|(agent, r)| {
                    let spec = self.sensors.get(usize::from(*agent))?;
                    let reading = r.readings.iter().find(|x| x.target == target)?.reading;
                    Some(Observation { spec, pose: r.pose, reading })
                })
                .collect();
            diverged |= update(&mut track.pdf, &self.grid, &observations).is_err();
            // Recorded under the name "cf"; the kind is not used.
            out.push(belief::estimate(
                EstimatorKind::Lifo,
                target,
                &track.pdf,
                &self.grid,
                state.targets.get(t).copied(),
                diverged,
                want_pdf,
            ));
        }
        out
    }
}
