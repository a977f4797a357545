//! Drawing a noisy reading from the true target position: the simulated
//! half of the sensor model, mirror of [`likelihood`](super::likelihood).

use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use protocol::sensor::{Reading, SensorModel, SensorSpec};
use protocol::{Pose, Vec2};

use super::angle::wrap_angle;
use super::domain::in_domain;
use super::gaussian::Cov2;

/// One reading of a target at `target` by a robot at `pose`.
///
/// Outside the domain, or with probability `1 - p_detect` inside it, the
/// reading is [`Reading::Miss`]. The binary sensor detects (reads
/// `Scalar(1.0)`) with probability `p_detect * peak * exp(-0.5 d' S^-1 d)`.
/// Specs are validated at start-up; one that is not yields a miss rather
/// than a NaN reading.
pub fn observe(spec: &SensorSpec, pose: Pose, target: Vec2, rng: &mut impl rand::Rng) -> Reading {
    if !in_domain(&spec.domain, pose, target) {
        return Reading::Miss;
    }
    let (dx, dy) = (target.x - pose.x, target.y - pose.y);
    let p_detect = spec.domain.p_detect;
    let reading = match spec.model {
        SensorModel::Binary { det_cov, peak } => {
            let Some(s) = Cov2::new(det_cov) else { return Reading::Miss };
            let p1 = p_detect * peak * (-0.5 * s.mahalanobis2(dx, dy)).exp();
            let u: f64 = rng.random();
            return if u < p1 { Reading::Scalar(1.0) } else { Reading::Miss };
        }
        _ if !detects(p_detect, rng) => return Reading::Miss,
        SensorModel::Range { sigma } => Reading::Scalar(dx.hypot(dy) + sigma * normal(rng)),
        SensorModel::Bearing { sigma } => {
            Reading::Scalar(wrap_angle(dy.atan2(dx) + sigma * normal(rng)))
        }
        SensorModel::RangeBearing { cov } => match planar_noise(cov, rng) {
            Some((wx, wy)) => Reading::Planar(Vec2::new(dx + wx, dy + wy)),
            None => Reading::Miss,
        },
        SensorModel::LinearFov { cov } => match planar_noise(cov, rng) {
            Some((wx, wy)) => Reading::Planar(Vec2::new(target.x + wx, target.y + wy)),
            None => Reading::Miss,
        },
    };
    if reading.is_finite() {
        reading
    } else {
        Reading::Miss
    }
}

fn detects(p_detect: f64, rng: &mut impl rand::Rng) -> bool {
    // p_detect = 1 must never miss: u is in [0, 1).
    let u: f64 = rng.random();
    u < p_detect
}

fn normal(rng: &mut impl rand::Rng) -> f64 {
    StandardNormal.sample(rng)
}

fn planar_noise(cov: [f64; 4], rng: &mut impl rand::Rng) -> Option<(f64, f64)> {
    let s = Cov2::new(cov)?;
    let (u, v) = (normal(rng), normal(rng));
    Some(s.correlate(u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::agent_rng;
    use protocol::sensor::SensorDomain;
    use std::f64::consts::PI;

    const ROBOT: Pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };
    const DRAWS: usize = 40_000;

    fn spec(model: SensorModel) -> SensorSpec {
        SensorSpec { model, domain: SensorDomain::default() }
    }

    fn scalars(s: &SensorSpec, target: Vec2) -> Vec<f64> {
        let mut rng = agent_rng(7, 3);
        (0..DRAWS)
            .map(|_| match observe(s, ROBOT, target, &mut rng) {
                Reading::Scalar(z) => z,
                other => panic!("unexpected {other:?}"),
            })
            .collect()
    }

    fn mean_var(v: &[f64]) -> (f64, f64) {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        (m, v.iter().map(|z| (z - m) * (z - m)).sum::<f64>() / (n - 1.0))
    }

    // Tolerances: with 40 000 draws the standard error of a mean is
    // sigma / 200 and of a variance about sigma^2 / 141; the bounds below
    // are ~5 standard errors, so a correct sampler fails with odds < 1e-6.

    #[test]
    fn range_draws_have_the_model_mean_and_variance() {
        let (m, v) =
            mean_var(&scalars(&spec(SensorModel::Range { sigma: 0.5 }), Vec2::new(3.0, 4.0)));
        assert!((m - 5.0).abs() < 5.0 * 0.5 / 200.0, "{m}");
        assert!((v - 0.25).abs() < 5.0 * 0.25 / 141.0, "{v}");
    }

    #[test]
    fn bearing_draws_wrap_around_pi() {
        // Target straight behind: the true bearing is pi, draws land on
        // both sides of the branch cut and must all be in (-pi, pi].
        let z = scalars(&spec(SensorModel::Bearing { sigma: 0.1 }), Vec2::new(-5.0, 0.0));
        assert!(z.iter().all(|b| *b > -PI && *b <= PI));
        assert!(z.iter().any(|b| *b < 0.0) && z.iter().any(|b| *b > 0.0));
        // Unwrap around pi and check the moments there.
        let unwrapped: Vec<f64> = z.iter().map(|b| b.rem_euclid(2.0 * PI)).collect();
        let (m, v) = mean_var(&unwrapped);
        assert!((m - PI).abs() < 5.0 * 0.1 / 200.0, "{m}");
        assert!((v - 0.01).abs() < 5.0 * 0.01 / 141.0, "{v}");
    }

    #[test]
    fn planar_draws_have_the_model_covariance() {
        let cov = [0.5, 0.2, 0.2, 0.3];
        let target = Vec2::new(2.0, -1.0);
        for (model, expected) in
            [(SensorModel::RangeBearing { cov }, target), (SensorModel::LinearFov { cov }, target)]
        {
            let mut rng = agent_rng(11, 0);
            let draws: Vec<Vec2> = (0..DRAWS)
                .map(|_| {
                    match observe(
                        &spec(model),
                        Pose { x: 0.0, y: 0.0, theta: 1.0 },
                        target,
                        &mut rng,
                    ) {
                        Reading::Planar(v) => v,
                        other => panic!("unexpected {other:?}"),
                    }
                })
                .collect();
            let xs: Vec<f64> = draws.iter().map(|v| v.x).collect();
            let ys: Vec<f64> = draws.iter().map(|v| v.y).collect();
            let (mx, vx) = mean_var(&xs);
            let (my, vy) = mean_var(&ys);
            let cxy =
                draws.iter().map(|v| (v.x - mx) * (v.y - my)).sum::<f64>() / (DRAWS as f64 - 1.0);
            assert!((mx - expected.x).abs() < 0.02 && (my - expected.y).abs() < 0.02);
            assert!((vx - 0.5).abs() < 0.02 && (vy - 0.3).abs() < 0.012, "{vx} {vy}");
            assert!((cxy - 0.2).abs() < 0.012, "{cxy}");
        }
    }

    #[test]
    fn misses_outside_domain_and_at_rate_one_minus_p_detect() {
        let mut s = spec(SensorModel::Range { sigma: 0.5 });
        s.domain = SensorDomain { max_range: Some(4.0), fov: Some(PI / 2.0), p_detect: 0.7 };
        let mut rng = agent_rng(1, 1);
        // Behind the robot, and beyond range: always a miss.
        for _ in 0..100 {
            assert_eq!(observe(&s, ROBOT, Vec2::new(-1.0, 0.0), &mut rng), Reading::Miss);
            assert_eq!(observe(&s, ROBOT, Vec2::new(5.0, 0.0), &mut rng), Reading::Miss);
        }
        let misses = (0..DRAWS)
            .filter(|_| observe(&s, ROBOT, Vec2::new(2.0, 0.5), &mut rng) == Reading::Miss)
            .count() as f64
            / DRAWS as f64;
        // Binomial standard error sqrt(0.21 / 40000) = 0.0023.
        assert!((misses - 0.3).abs() < 0.012, "{misses}");
    }

    #[test]
    fn binary_detects_at_the_model_rate() {
        let s = spec(SensorModel::Binary { det_cov: [1.0, 0.0, 0.0, 1.0], peak: 0.8 });
        let target = Vec2::new(1.0, 0.0);
        let expected = 0.8 * (-0.5f64).exp();
        let mut rng = agent_rng(5, 2);
        let mut hits = 0usize;
        for _ in 0..DRAWS {
            match observe(&s, ROBOT, target, &mut rng) {
                Reading::Scalar(z) => {
                    assert_eq!(z, 1.0);
                    hits += 1;
                }
                Reading::Miss => {}
                other => panic!("unexpected {other:?}"),
            }
        }
        let rate = hits as f64 / DRAWS as f64;
        assert!((rate - expected).abs() < 0.012, "{rate} vs {expected}");
    }
}
