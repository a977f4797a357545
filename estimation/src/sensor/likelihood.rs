//! `P(reading | target at x)` for every sensor model, with the domain rules
//! of ALGORITHMS.md section 2a: a detection is `p_detect * density` inside the domain and
//! impossible outside; a miss is `1 - P(detect)` inside and certain outside.
//!
//! The log form is the primary one: the filters add logs so that a product
//! of many small likelihoods never underflows to an all-zero grid.

use protocol::sensor::{Reading, SensorModel, SensorSpec};
use protocol::{Pose, Vec2};

use super::angle::wrap_angle;
use super::domain::in_domain;
use super::gaussian::{normal_ln_pdf, Cov2};

/// Whether `reading` is a value this sensor model can produce at all: a
/// `Scalar` for range, bearing and a binary detection (exactly 1.0), a
/// `Planar` for range_bearing and linear_fov, a `Miss` for any sensor.
///
/// Filters check this before fusing a peer's reading: a reading of the
/// wrong shape says nothing about the target, and scoring it as impossible
/// would wreck the PDF of every robot it reaches.
pub fn fits(spec: &SensorSpec, reading: &Reading) -> bool {
    match (spec.model, reading) {
        (_, Reading::Miss) => true,
        (SensorModel::Range { .. } | SensorModel::Bearing { .. }, Reading::Scalar(z)) => {
            z.is_finite()
        }
        (SensorModel::Binary { .. }, Reading::Scalar(z)) => *z == 1.0,
        (SensorModel::RangeBearing { .. } | SensorModel::LinearFov { .. }, Reading::Planar(v)) => {
            v.is_finite()
        }
        _ => false,
    }
}

/// `P(reading | target at x)` for a robot at `pose`. Gaussian densities are
/// normalised (they include their `1/sqrt(2 pi sigma^2)` factors), so the
/// likelihoods of different sensors combine correctly. A reading that does
/// not [`fit`](fits) the model, or a spec that fails
/// [`validate`](super::validate), has likelihood 0; the result is never NaN.
pub fn likelihood(spec: &SensorSpec, pose: Pose, reading: &Reading, x: Vec2) -> f64 {
    log_likelihood(spec, pose, reading, x).exp()
}

/// `ln P(reading | target at x)`; `-inf` where the reading is impossible.
pub fn log_likelihood(spec: &SensorSpec, pose: Pose, reading: &Reading, x: Vec2) -> f64 {
    let inside = in_domain(&spec.domain, pose, x);
    let p_detect = spec.domain.p_detect;
    let ln_l = match reading {
        Reading::Miss if !inside => 0.0,
        Reading::Miss => match spec.model {
            // The binary sensor's detection probability already varies with
            // x: a miss is the complement of the whole detection chance.
            SensorModel::Binary { det_cov, peak } => match binary_p1(det_cov, peak, pose, x) {
                Some(p1) => (-p_detect * p1).ln_1p(),
                None => f64::NAN,
            },
            _ => (-p_detect).ln_1p(),
        },
        _ if !inside => f64::NEG_INFINITY,
        detection => p_detect.ln() + ln_density(spec.model, pose, detection, x),
    };
    // NaN only from a spec that validation would refuse: score it as
    // impossible rather than let NaN into a PDF.
    if ln_l.is_nan() {
        f64::NEG_INFINITY
    } else {
        ln_l
    }
}

/// `peak * exp(-0.5 d' S^-1 d)`, `d = x - robot` (Eq. 2.5).
fn binary_p1(det_cov: [f64; 4], peak: f64, pose: Pose, x: Vec2) -> Option<f64> {
    let s = Cov2::new(det_cov)?;
    Some(peak * (-0.5 * s.mahalanobis2(x.x - pose.x, x.y - pose.y)).exp())
}

/// The log noise density of a detection, ignoring the domain.
fn ln_density(model: SensorModel, pose: Pose, reading: &Reading, x: Vec2) -> f64 {
    let (dx, dy) = (x.x - pose.x, x.y - pose.y);
    match (model, reading) {
        (SensorModel::Range { sigma }, Reading::Scalar(z)) => {
            normal_ln_pdf(z - dx.hypot(dy), sigma)
        }
        (SensorModel::Bearing { sigma }, Reading::Scalar(z)) => {
            normal_ln_pdf(wrap_angle(z - dy.atan2(dx)), sigma)
        }
        (SensorModel::RangeBearing { cov }, Reading::Planar(z)) => match Cov2::new(cov) {
            Some(s) => s.ln_pdf(z.x - dx, z.y - dy),
            None => f64::NAN,
        },
        (SensorModel::LinearFov { cov }, Reading::Planar(z)) => match Cov2::new(cov) {
            Some(s) => s.ln_pdf(z.x - x.x, z.y - x.y),
            None => f64::NAN,
        },
        (SensorModel::Binary { det_cov, peak }, Reading::Scalar(z)) if *z == 1.0 => {
            match binary_p1(det_cov, peak, pose, x) {
                Some(p1) => p1.ln(),
                None => f64::NAN,
            }
        }
        _ => f64::NEG_INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::sensor::SensorDomain;
    use std::f64::consts::PI;

    const ROBOT: Pose = Pose { x: 1.0, y: 2.0, theta: 0.3 };

    fn spec(model: SensorModel, domain: SensorDomain) -> SensorSpec {
        SensorSpec { model, domain }
    }

    /// Midpoint rule of `f` over [a, b] with `n` intervals.
    fn integrate(a: f64, b: f64, n: u32, f: impl Fn(f64) -> f64) -> f64 {
        let h = (b - a) / f64::from(n);
        (0..n).map(|i| f(a + (f64::from(i) + 0.5) * h)).sum::<f64>() * h
    }

    #[test]
    fn range_likelihood_integrates_to_one_over_z() {
        let s = spec(SensorModel::Range { sigma: 0.7 }, SensorDomain::default());
        let x = Vec2::new(4.0, 6.0);
        let total =
            integrate(-10.0, 20.0, 30_000, |z| likelihood(&s, ROBOT, &Reading::Scalar(z), x));
        // Midpoint rule on a smooth Gaussian, h = 1e-3: error ~1e-8.
        assert!((total - 1.0).abs() < 1e-6, "{total}");
    }

    #[test]
    fn bearing_likelihood_integrates_to_one_over_the_circle() {
        let s = spec(SensorModel::Bearing { sigma: 0.2 }, SensorDomain::default());
        // A target straight behind (bearing near pi) so that the mass wraps.
        let x = Vec2::new(-3.0, 2.01);
        let total = integrate(-PI, PI, 20_000, |z| likelihood(&s, ROBOT, &Reading::Scalar(z), x));
        // Wrapped difference, sigma = 0.2: the mass beyond +-pi of the true
        // bearing is ~1e-55; the quadrature error dominates.
        assert!((total - 1.0).abs() < 1e-6, "{total}");
    }

    #[test]
    fn bearing_likelihood_uses_wrapped_difference() {
        let s = spec(SensorModel::Bearing { sigma: 0.1 }, SensorDomain::default());
        let x = Vec2::new(-3.0, 2.0 + 1e-9); // bearing just below pi
        let a = likelihood(&s, ROBOT, &Reading::Scalar(PI - 0.05), x);
        let b = likelihood(&s, ROBOT, &Reading::Scalar(-PI + 0.05), x);
        assert!(a > 0.1);
        assert!((a - b).abs() < 1e-6 * a, "{a} {b}");
    }

    #[test]
    fn planar_likelihoods_are_normalised_gaussians() {
        let cov = [0.5, 0.1, 0.1, 0.3];
        let det: f64 = 0.5 * 0.3 - 0.01;
        let peak_density = 1.0 / (2.0 * PI * det.sqrt());
        let x = Vec2::new(3.0, 5.0);
        let rb = spec(SensorModel::RangeBearing { cov }, SensorDomain::default());
        let z = Reading::Planar(Vec2::new(x.x - ROBOT.x, x.y - ROBOT.y));
        assert!((likelihood(&rb, ROBOT, &z, x) - peak_density).abs() < 1e-12);
        let lf = spec(SensorModel::LinearFov { cov }, SensorDomain::default());
        assert!((likelihood(&lf, ROBOT, &Reading::Planar(x), x) - peak_density).abs() < 1e-12);
    }

    #[test]
    fn detection_and_miss_follow_the_domain_rules() {
        let domain = SensorDomain { max_range: Some(3.0), fov: None, p_detect: 0.8 };
        let s = spec(SensorModel::Range { sigma: 1.0 }, domain);
        let near = Vec2::new(2.0, 2.0);
        let far = Vec2::new(10.0, 2.0);
        let z = Reading::Scalar(1.0);
        let density = 1.0 / (2.0 * PI).sqrt(); // z equals the true range
        assert!((likelihood(&s, ROBOT, &z, near) - 0.8 * density).abs() < 1e-12);
        assert_eq!(likelihood(&s, ROBOT, &z, far), 0.0);
        assert!((likelihood(&s, ROBOT, &Reading::Miss, near) - 0.2).abs() < 1e-12);
        assert_eq!(likelihood(&s, ROBOT, &Reading::Miss, far), 1.0);
    }

    #[test]
    fn binary_probabilities_sum_to_one() {
        let domain = SensorDomain { max_range: Some(5.0), fov: None, p_detect: 0.9 };
        let s = spec(SensorModel::Binary { det_cov: [4.0, 0.0, 0.0, 1.0], peak: 0.95 }, domain);
        for x in
            [Vec2::new(1.0, 2.0), Vec2::new(3.0, 2.5), Vec2::new(5.5, 2.0), Vec2::new(9.0, 9.0)]
        {
            let hit = likelihood(&s, ROBOT, &Reading::Scalar(1.0), x);
            let miss = likelihood(&s, ROBOT, &Reading::Miss, x);
            assert!((hit + miss - 1.0).abs() < 1e-12, "{x:?}: {hit} + {miss}");
        }
        let at_robot = likelihood(&s, ROBOT, &Reading::Scalar(1.0), ROBOT.position());
        assert!((at_robot - 0.9 * 0.95).abs() < 1e-12);
    }

    #[test]
    fn mismatched_readings_are_impossible_and_never_nan() {
        let s = spec(SensorModel::Range { sigma: 1.0 }, SensorDomain::default());
        let planar = Reading::Planar(Vec2::new(1.0, 1.0));
        assert!(!fits(&s, &planar));
        assert_eq!(likelihood(&s, ROBOT, &planar, Vec2::new(0.0, 0.0)), 0.0);
        let bad = spec(SensorModel::LinearFov { cov: [0.0; 4] }, SensorDomain::default());
        let l = log_likelihood(&bad, ROBOT, &planar, Vec2::new(1.0, 1.0));
        assert_eq!(l, f64::NEG_INFINITY);
        let binary = spec(
            SensorModel::Binary { det_cov: [1.0, 0.0, 0.0, 1.0], peak: 1.0 },
            SensorDomain::default(),
        );
        assert!(fits(&binary, &Reading::Scalar(1.0)));
        assert!(!fits(&binary, &Reading::Scalar(0.0)));
    }
}
