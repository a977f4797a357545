//! CbDF, the consensus baseline of DBF.md section 5: a robot fuses only its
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

use crate::filter::error::{PdfError, PredictError};
use crate::filter::update::{update, Observation};
use crate::dbf::StepError;
use crate::estimator::Estimator;
use crate::filter::{Grid, Pdf, Predictor};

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
    grid: Grid,
    sensor: SensorSpec,
    rounds: u32,
    tracks: Vec<(Pdf, Predictor)>,
}

impl Cbdf {
    pub fn new(spec: &AgentSpec, grid: &Grid) -> Result<Self, CbdfError> {
        let sensor = *spec.sensors.get(usize::from(spec.agent)).ok_or(CbdfError::NoSensor(spec.agent))?;
        let prior = crate::filter::prior::prior_pdf(grid, &spec.prior)?;
        let tracks = spec
            .targets
            .iter()
            .map(|m| Ok((prior.clone(), Predictor::new(grid, m)?)))
            .collect::<Result<Vec<_>, CbdfError>>()?;
        Ok(Self { grid: grid.clone(), sensor, rounds: spec.cbdf_rounds, tracks })
    }

    /// Predicts every target to this step and fuses the robot's own
    /// reading. Returns, per target, whether the filter diverged (and kept
    /// its PDF).
    fn local_update(&mut self, own: &Pair) -> Vec<bool> {
        let grid = &self.grid;
        let sensor = &self.sensor;
        self.tracks
            .iter_mut()
            .enumerate()
            .map(|(t, (pdf, predictor))| {
                let mut diverged = predictor.predict(pdf).is_err();
                let observations: Vec<Observation<'_>> = own
                    .readings
                    .iter()
                    .filter(|r| usize::from(r.target) == t)
                    .map(|r| Observation { spec: sensor, pose: own.pose, reading: r.reading })
                    .collect();
                diverged |= update(pdf, grid, &observations).is_err();
                diverged
            })
            .collect()
    }

    /// One round: the average of the own PDF and each neighbour's (in the
    /// order given, for determinism), normalised. A neighbour's PDF of the
    /// wrong size is skipped (validation has already refused those).
    fn average(&mut self, received: &[&[Vec<f64>]]) -> Result<(), PdfError> {
        for (t, (pdf, _)) in self.tracks.iter_mut().enumerate() {
            let mut sum = pdf.as_slice().to_vec();
            let cells = sum.len();
            for theirs in received.iter().filter_map(|pdfs| pdfs.get(t)).filter(|p| p.len() == cells) {
                for (a, b) in sum.iter_mut().zip(theirs) {
                    *a += b;
                }
            }
            // Normalising divides by the count too: equal weights.
            *pdf = Pdf::from_weights(&self.grid, sum)?;
        }
        Ok(())
    }
}

/// CbDF fuses only its own reading in `step`; what it learns from the
/// others comes in its rounds.
impl Estimator for Cbdf {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::Cbdf
    }

    fn step(&mut self, _k: Step, own: &Pair, _received: &[&Payload]) -> Result<Vec<bool>, StepError> {
        Ok(self.local_update(own))
    }

    fn payload(&self) -> Option<Payload> {
        None
    }

    fn posterior(&self, target: TargetId) -> Option<&Pdf> {
        self.tracks.get(usize::from(target)).map(|(pdf, _)| pdf)
    }

    fn rounds(&self) -> u32 {
        self.rounds
    }

    /// This robot's PDFs for round `round`.
    fn share(&self, round: u32) -> Option<Payload> {
        Some(Payload::Cbdf { round, pdfs: self.tracks.iter().map(|(pdf, _)| pdf.as_slice().to_vec()).collect() })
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
            grid: g.clone(),
            sensor: SensorSpec {
                model: protocol::sensor::SensorModel::Range { sigma: 1.0 },
                domain: protocol::sensor::SensorDomain::default(),
            },
            rounds,
            tracks: vec![(Pdf::uniform(&g), Predictor::new(&g, &protocol::model::TargetModel::STATIC).unwrap())],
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
