//! The Bayes update of Eq. 3.4: multiply the PDF by the product of the
//! likelihoods of a set of readings, then normalise.
//!
//! Done in log space: a long run multiplies thousands of small likelihoods,
//! and a straight product would underflow to an all-zero grid long before
//! the evidence is actually contradictory.

use protocol::sensor::{Reading, SensorSpec};
use protocol::Pose;

use super::error::Divergence;
use super::grid::Grid;
use super::pdf::Pdf;
use crate::sensor::log_likelihood;

/// One reading with what is needed to score it: the sensor that made it
/// (the robot's own or a peer's) and the pose it was made from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<'a> {
    pub spec: &'a SensorSpec,
    pub pose: Pose,
    pub reading: Reading,
}

/// Replaces `pdf` by `pdf * prod_j L(z_j)`, normalised.
///
/// The result is bit-for-bit independent of the order of `observations`:
/// each cell's log-likelihood terms are sorted before they are summed, so
/// two robots fusing the same set in different orders hold the same PDF.
/// An empty set leaves the PDF exactly as it was.
///
/// If the product is zero in every cell, returns
/// [`Divergence::NoConsistentCell`] and leaves `pdf` unchanged (likewise
/// [`Divergence::GridMismatch`] for a PDF of another grid).
pub fn update(
    pdf: &mut Pdf,
    grid: &Grid,
    observations: &[Observation<'_>],
) -> Result<(), Divergence> {
    if pdf.len() != grid.cells() {
        return Err(Divergence::GridMismatch { pdf: pdf.len(), grid: grid.cells() });
    }
    if observations.is_empty() {
        return Ok(());
    }
    let log_post = log_posterior(pdf, grid, observations);
    let max = log_post.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return Err(Divergence::NoConsistentCell);
    }
    // Shifting by the maximum puts the best cell at exp(0) = 1, so the sum
    // below is at least 1 and cannot underflow.
    let masses = pdf.masses_mut();
    for (m, l) in masses.iter_mut().zip(&log_post) {
        *m = (l - max).exp();
    }
    if pdf.normalise() {
        Ok(())
    } else {
        // Unreachable with a finite maximum, but a PDF must never be left
        // half-written: report it as what it would be.
        Err(Divergence::NoConsistentCell)
    }
}

/// `ln p(cell) + sum_j ln L_j(cell)` per cell; `-inf` where impossible.
fn log_posterior(pdf: &Pdf, grid: &Grid, observations: &[Observation<'_>]) -> Vec<f64> {
    let mut terms = Vec::with_capacity(observations.len());
    pdf.as_slice()
        .iter()
        .zip(grid.centers())
        .map(|(&p, &x)| {
            let alive = p > 0.0; // false for NaN as well as for 0
            if !alive {
                return f64::NEG_INFINITY;
            }
            terms.clear();
            for o in observations {
                let l = log_likelihood(o.spec, o.pose, &o.reading, x);
                if l == f64::NEG_INFINITY {
                    return f64::NEG_INFINITY;
                }
                terms.push(l);
            }
            terms.sort_unstable_by(f64::total_cmp);
            terms.iter().sum::<f64>() + p.ln()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::sensor::{SensorDomain, SensorModel};
    use protocol::{GridSpec, Vec2};

    fn grid() -> Grid {
        Grid::new(GridSpec { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0, nx: 20, ny: 20 })
            .expect("valid grid")
    }

    fn range(sigma: f64) -> SensorSpec {
        SensorSpec { model: SensorModel::Range { sigma }, domain: SensorDomain::default() }
    }

    fn bearing(sigma: f64) -> SensorSpec {
        SensorSpec { model: SensorModel::Bearing { sigma }, domain: SensorDomain::default() }
    }

    #[test]
    fn order_does_not_matter() {
        let g = grid();
        let (r, b) = (range(0.8), bearing(0.2));
        let obs = [
            Observation {
                spec: &r,
                pose: Pose { x: 1.0, y: 1.0, theta: 0.0 },
                reading: Reading::Scalar(5.0),
            },
            Observation {
                spec: &b,
                pose: Pose { x: 9.0, y: 1.0, theta: 0.0 },
                reading: Reading::Scalar(2.3),
            },
            Observation {
                spec: &r,
                pose: Pose { x: 5.0, y: 9.0, theta: 0.0 },
                reading: Reading::Scalar(4.1),
            },
            Observation {
                spec: &b,
                pose: Pose { x: 1.0, y: 8.0, theta: 0.0 },
                reading: Reading::Scalar(-0.7),
            },
        ];
        let mut forward = Pdf::uniform(&g);
        update(&mut forward, &g, &obs).expect("consistent");
        let mut reversed_obs = obs;
        reversed_obs.reverse();
        reversed_obs.swap(0, 2);
        let mut reversed = Pdf::uniform(&g);
        update(&mut reversed, &g, &reversed_obs).expect("consistent");
        assert_eq!(forward, reversed, "bit-exact regardless of order");
        // One-at-a-time differs only by rounding.
        let mut sequential = Pdf::uniform(&g);
        for o in &obs {
            update(&mut sequential, &g, std::slice::from_ref(o)).expect("consistent");
        }
        let diff = forward.as_slice().iter().zip(sequential.as_slice()).map(|(a, b)| (a - b).abs());
        assert!(diff.fold(0.0, f64::max) < 1e-14);
        assert!((forward.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn matches_direct_product() {
        let g = grid();
        let r = range(1.0);
        let pose = Pose { x: 2.0, y: 3.0, theta: 0.0 };
        let mut pdf = Pdf::uniform(&g);
        update(&mut pdf, &g, &[Observation { spec: &r, pose, reading: Reading::Scalar(4.0) }])
            .expect("consistent");
        let w: Vec<f64> = g
            .centers()
            .iter()
            .map(|c| (-0.5 * (4.0 - c.dist(pose.position())).powi(2)).exp())
            .collect();
        let total: f64 = w.iter().sum();
        for (p, w) in pdf.as_slice().iter().zip(&w) {
            assert!((p - w / total).abs() < 1e-15);
        }
    }

    #[test]
    fn long_runs_do_not_underflow() {
        // 2000 sharp range readings: the straight product would be ~1e-2000.
        let g = grid();
        let r = range(0.05);
        let pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };
        let target = g.center(210);
        let z = Reading::Scalar(target.dist(pose.position()) + 0.3);
        let mut pdf = Pdf::uniform(&g);
        for _ in 0..2000 {
            update(&mut pdf, &g, &[Observation { spec: &r, pose, reading: z }])
                .expect("consistent");
        }
        assert!(pdf.as_slice().iter().all(|p| p.is_finite()));
        assert!((pdf.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn contradiction_is_reported_and_pdf_kept() {
        let g = grid();
        // A range sensor that can only see 1 m, with p_detect = 1: a miss
        // rules out the disc, a detection rules out everything else.
        let s = SensorSpec {
            model: SensorModel::Range { sigma: 0.1 },
            domain: SensorDomain { max_range: Some(1.0), fov: None, p_detect: 1.0 },
        };
        let pose = Pose { x: 5.0, y: 5.0, theta: 0.0 };
        let mut pdf = Pdf::uniform(&g);
        let before = pdf.clone();
        let obs = [
            Observation { spec: &s, pose, reading: Reading::Miss },
            Observation { spec: &s, pose, reading: Reading::Scalar(0.5) },
        ];
        assert_eq!(update(&mut pdf, &g, &obs), Err(Divergence::NoConsistentCell));
        assert_eq!(pdf, before);
        assert!(pdf.as_slice().iter().all(|p| !p.is_nan()));
    }

    #[test]
    fn negative_information_removes_the_seen_region() {
        let g = grid();
        let s = SensorSpec {
            model: SensorModel::Range { sigma: 0.1 },
            domain: SensorDomain { max_range: Some(2.0), fov: None, p_detect: 0.9 },
        };
        let pose = Pose { x: 5.0, y: 5.0, theta: 0.0 };
        let mut pdf = Pdf::uniform(&g);
        update(&mut pdf, &g, &[Observation { spec: &s, pose, reading: Reading::Miss }])
            .expect("ok");
        let inside = g.cell_of(Vec2::new(5.2, 5.2)).expect("in field");
        let outside = g.cell_of(Vec2::new(9.0, 9.0)).expect("in field");
        assert!((pdf.mass(inside) / pdf.mass(outside) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn pdf_of_another_grid_is_refused() {
        let g = grid();
        let other =
            Grid::new(GridSpec { x_min: 0.0, x_max: 1.0, y_min: 0.0, y_max: 1.0, nx: 2, ny: 2 })
                .expect("valid grid");
        let mut pdf = Pdf::uniform(&other);
        let r = range(1.0);
        let obs = [Observation { spec: &r, pose: Pose::default(), reading: Reading::Scalar(1.0) }];
        assert_eq!(update(&mut pdf, &g, &obs), Err(Divergence::GridMismatch { pdf: 4, grid: 400 }));
        let predictor = crate::filter::Predictor::new(
            &g,
            &protocol::model::TargetModel {
                drift: Vec2::new(1.0, 0.0),
                sigma: 0.0,
            },
        )
        .expect("valid model");
        assert!(matches!(predictor.predict(&mut pdf), Err(Divergence::GridMismatch { .. })));
    }
}
