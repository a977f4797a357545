//! Grid filters that fuse whole pairs at the step they were made, with no
//! delay and no buffer: the centralised filter (every robot's pair of step
//! `k` at step `k`, ALGORITHMS.md section 5) and CbDF's own update (only
//! the robot's own pair) are both this.

use protocol::agent_to_agent::TargetReading;
use protocol::model::TargetModel;
use protocol::sensor::SensorSpec;
use protocol::{Pose, Step, TargetId};

use crate::filter::bayes::{predict_update, BayesFilter, GridFilter};
use crate::filter::{Grid, Observation, Pdf, PredictError};

/// One robot's pair of the current step, with the sensor that made it.
#[derive(Debug, Clone, Copy)]
pub struct SensedPair<'a> {
    pub spec: &'a SensorSpec,
    pub pose: Pose,
    pub readings: &'a [TargetReading],
}

/// One grid filter per target.
#[derive(Debug, Clone, PartialEq)]
pub struct CentralFilter {
    grid: Grid,
    tracks: Vec<(GridFilter, Pdf)>,
}

impl CentralFilter {
    /// Every target starts from `prior`.
    pub fn new(grid: &Grid, targets: &[TargetModel], prior: &Pdf) -> Result<Self, PredictError> {
        let tracks = targets
            .iter()
            .enumerate()
            .map(|(t, model)| {
                let target = TargetId::try_from(t).unwrap_or(TargetId::MAX);
                Ok((GridFilter::new(grid, model, target, &())?, prior.clone()))
            })
            .collect::<Result<Vec<_>, PredictError>>()?;
        Ok(Self { grid: grid.clone(), tracks })
    }

    /// Predicts every target to step `k` and fuses the readings of `pairs`
    /// about it. Returns, per target, whether the filter diverged (and kept
    /// its PDF).
    pub fn step(&mut self, k: Step, pairs: &[SensedPair<'_>]) -> Vec<bool> {
        let grid = &self.grid;
        self.tracks
            .iter_mut()
            .enumerate()
            .map(|(t, (filter, pdf))| {
                let observations: Vec<Observation<'_>> = pairs
                    .iter()
                    .flat_map(|p| {
                        p.readings
                            .iter()
                            .filter(|r| usize::from(r.target) == t)
                            .map(|r| Observation { spec: p.spec, pose: p.pose, reading: r.reading })
                    })
                    .collect();
                predict_update(filter, pdf, grid, k, &observations)
            })
            .collect()
    }

    pub fn posterior(&self, target: usize) -> Option<&Pdf> {
        self.tracks.get(target).map(|(_, pdf)| pdf)
    }

    /// Every target's PDF, to be replaced in place (CbDF's averaging).
    pub fn posteriors_mut(&mut self) -> impl Iterator<Item = &mut Pdf> {
        self.tracks.iter_mut().map(|(_, pdf)| pdf)
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::sensor::{Reading, SensorDomain, SensorModel};
    use protocol::{GridSpec, Vec2};

    fn grid() -> Grid {
        Grid::new(GridSpec { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0, nx: 10, ny: 10 }).unwrap()
    }

    /// Fusing two robots' readings at once equals the update with both, the
    /// product of their likelihoods; the other target is untouched.
    #[test]
    fn a_step_fuses_each_targets_readings_of_every_pair() {
        let g = grid();
        let spec = SensorSpec { model: SensorModel::Range { sigma: 1.0 }, domain: SensorDomain::default() };
        let mut cf = CentralFilter::new(&g, &[TargetModel::STATIC; 2], &Pdf::uniform(&g)).unwrap();
        let a = [TargetReading { target: 0, reading: Reading::Scalar(4.0) }];
        let b = [TargetReading { target: 0, reading: Reading::Scalar(6.0) }];
        let (pa, pb) = (Pose { x: 1.0, y: 1.0, theta: 0.0 }, Pose { x: 9.0, y: 9.0, theta: 0.0 });
        let pairs = [SensedPair { spec: &spec, pose: pa, readings: &a }, SensedPair { spec: &spec, pose: pb, readings: &b }];
        assert_eq!(cf.step(1, &pairs), vec![false, false]);

        let mut expected = Pdf::uniform(&g);
        let obs = [
            Observation { spec: &spec, pose: pa, reading: Reading::Scalar(4.0) },
            Observation { spec: &spec, pose: pb, reading: Reading::Scalar(6.0) },
        ];
        crate::filter::update(&mut expected, &g, &obs).unwrap();
        assert_eq!(cf.posterior(0), Some(&expected));
        assert_eq!(cf.posterior(1), Some(&Pdf::uniform(&g)), "nothing was read of target 1");
        assert!(cf.posterior(0).unwrap().mass(g.cell_of(Vec2::new(4.5, 4.5)).unwrap()) > 0.0);
    }
}
