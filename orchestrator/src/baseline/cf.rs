//! CF, the centralised filter (ALGORITHMS.md section 5): one grid filter per target
//! that fuses every robot's reading of step `k` at step `k`, with no links
//! and no delay. It uses the agents' own filter code and their reported
//! readings, so it differs from them only in what it is given.

use std::collections::BTreeMap;

use estimation::belief;
use estimation::central::{CentralFilter, SensedPair};
use estimation::filter::error::{GridError, PredictError};
use estimation::filter::grid::Grid;
use estimation::filter::pdf::Pdf;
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

pub struct Centralised {
    grid: Grid,
    sensors: Vec<SensorSpec>,
    filter: CentralFilter,
    /// Steps whose PDFs go into the record.
    pdf_steps: Vec<Step>,
}

impl Centralised {
    pub fn new(scenario: &Scenario) -> Result<Self, CfError> {
        let grid = Grid::new(scenario.grid)?;
        let models: Vec<_> = scenario.targets.iter().map(|t| t.model).collect();
        let filter = CentralFilter::new(&grid, &models, &Pdf::uniform(&grid))?;
        let mut pdf_steps = scenario.pdf_steps.clone();
        pdf_steps.push(scenario.steps);
        Ok(Self { grid, sensors: scenario.sensors(), filter, pdf_steps })
    }

    /// Predicts to step `k` and fuses every reading reported for it.
    pub fn step(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, state: &WorldState) -> Vec<Estimate> {
        let want_pdf = self.pdf_steps.contains(&k);
        let pairs: Vec<SensedPair<'_>> = reports
            .iter()
            .filter_map(|(agent, r)| {
                let spec = self.sensors.get(usize::from(*agent))?;
                Some(SensedPair { spec, pose: r.pose, readings: &r.readings })
            })
            .collect();
        let diverged = self.filter.step(k, &pairs);
        (0..diverged.len())
            .filter_map(|t| {
                let target = u16::try_from(t).ok()?;
                // Recorded under the name "cf"; the kind is not used.
                Some(belief::estimate(
                    EstimatorKind::Lifo,
                    target,
                    self.filter.posterior(t)?,
                    &self.grid,
                    state.targets.get(t).copied(),
                    diverged[t],
                    want_pdf,
                ))
            })
            .collect()
    }
}
