//! CbDF, the consensus baseline of ALGORITHMS.md section 5: a robot fuses only its
//! own reading, then for `rounds` rounds replaces its PDF by the average of
//! its own and the ones its current neighbours sent in that round (equal
//! weights), normalised. Unlike the DBFs it sends whole PDFs, which is what
//! the comparison with FIFO is about; the runtime moves them over the same
//! transport and link gating as every other message.

use protocol::agent_to_agent::{Pair, Payload};
use protocol::model::EstimatorKind;
use protocol::{Step, TargetId};
use protocol::orchestrator_to_agent::AgentSpec;
use protocol::sensor::SensorSpec;

use crate::central::{CentralFilter, SensedPair};
use crate::dbf::StepError;
use crate::estimator::Estimator;
use crate::filter::error::{PdfError, PredictError};
use crate::filter::{Grid, Pdf};

#[derive(Debug, thiserror::Error)]
pub enum CbdfError {
    #[error("target model: {0}")]
    Model(#[from] PredictError),
    #[error("agent {0} has no sensor in the spec")]
    NoSensor(u16),
    #[error("prior: {0}")]
    Prior(#[from] crate::filter::PdfError),
}

pub struct Cbdf {
    sensor: SensorSpec,
    rounds: u32,
    /// Its own pair, fused at once: a centralised filter of one robot.
    own: CentralFilter,
}

impl Cbdf {
    pub fn new(spec: &AgentSpec, grid: &Grid) -> Result<Self, CbdfError> {
        let sensor = *spec.sensors.get(usize::from(spec.agent)).ok_or(CbdfError::NoSensor(spec.agent))?;
        let prior = crate::filter::prior::prior_pdf(grid, &spec.prior)?;
        let own = CentralFilter::new(grid, &spec.targets, &prior)?;
        Ok(Self { sensor, rounds: spec.cbdf_rounds, own })
    }

    /// One round: the average of the own PDF and each neighbour's (in the
    /// order given, for determinism), normalised. A neighbour's PDF of the
    /// wrong size is skipped (validation has already refused those).
    fn average(&mut self, received: &[&[Vec<f64>]]) -> Result<(), PdfError> {
        let grid = self.own.grid().clone();
        for (t, pdf) in self.own.posteriors_mut().enumerate() {
            let mut sum = pdf.as_slice().to_vec();
            let cells = sum.len();
            for theirs in received.iter().filter_map(|pdfs| pdfs.get(t)).filter(|p| p.len() == cells) {
                for (a, b) in sum.iter_mut().zip(theirs) {
                    *a += b;
                }
            }
            // Normalising divides by the count too: equal weights.
            *pdf = Pdf::from_weights(&grid, sum)?;
        }
        Ok(())
    }

    fn pdfs(&self) -> Vec<Vec<f64>> {
        (0..).map_while(|t| self.own.posterior(t)).map(|pdf| pdf.as_slice().to_vec()).collect()
    }
}

/// CbDF fuses only its own reading in `step`; what it learns from the
/// others comes in its rounds.
impl Estimator for Cbdf {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::Cbdf
    }

    fn step(&mut self, k: Step, own: &Pair, _received: &[&Payload]) -> Result<Vec<bool>, StepError> {
        Ok(self.own.step(k, &[SensedPair { spec: &self.sensor, pose: own.pose, readings: &own.readings }]))
    }

    fn payload(&self) -> Option<Payload> {
        None
    }

    fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.own.posterior(usize::from(target))
    }

    fn rounds(&self) -> u32 {
        self.rounds
    }

    /// This robot's PDFs for round `round`.
    fn share(&self, round: u32) -> Option<Payload> {
        Some(Payload::Cbdf { round, pdfs: self.pdfs() })
    }

    fn mix(&mut self, _round: u32, received: &[&Payload]) -> Result<(), PdfError> {
        let pdfs: Vec<&[Vec<f64>]> = received
            .iter()
            .filter_map(|p| match p {
                Payload::Cbdf { pdfs, .. } => Some(pdfs.as_slice()),
                _ => None,
            })
            .collect();
        self.average(&pdfs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::GridSpec;

    fn grid() -> Grid {
        Grid::new(GridSpec { x_min: 0.0, x_max: 4.0, y_min: 0.0, y_max: 1.0, nx: 4, ny: 1 }).unwrap()
    }

    fn cbdf(rounds: u32) -> Cbdf {
        let g = grid();
        Cbdf {
            sensor: SensorSpec {
                model: protocol::sensor::SensorModel::Range { sigma: 1.0 },
                domain: protocol::sensor::SensorDomain::default(),
            },
            rounds,
            own: CentralFilter::new(&g, &[protocol::model::TargetModel::STATIC], &Pdf::uniform(&g)).unwrap(),
        }
    }

    #[test]
    fn a_round_is_the_equal_weight_average() {
        let mut c = cbdf(1);
        let a = vec![vec![1.0, 0.0, 0.0, 0.0]];
        let b = vec![vec![0.0, 0.0, 0.0, 1.0]];
        c.average(&[&a, &b]).unwrap();
        let got = c.posterior(0).unwrap().as_slice();
        // (0.25 + 1 + 0) / 3 etc.
        let expected = [1.25 / 3.0, 0.25 / 3.0, 0.25 / 3.0, 1.25 / 3.0];
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() < 1e-15, "{got:?}");
        }
    }

    #[test]
    fn shared_pdfs_are_the_current_ones() {
        let c = cbdf(3);
        let Some(Payload::Cbdf { round, pdfs }) = c.share(2) else { panic!("not a CbDF payload") };
        assert_eq!(round, 2);
        assert_eq!(pdfs, vec![vec![0.25; 4]]);
        assert_eq!(c.rounds(), 3);
    }
}
