//! Where a sensor can see (ALGORITHMS.md section 2a): within `max_range` of the robot and
//! within the field of view, a full angle centred on the heading.

use protocol::sensor::SensorDomain;
use protocol::{Pose, Vec2};

use super::angle::wrap_angle;

/// Whether a target at `x` is inside the sensing domain of a robot at `pose`.
///
/// The range limit is inclusive. A target exactly at the robot's position is
/// inside any field of view (its direction is undefined, and the robot is on
/// top of it).
pub fn in_domain(domain: &SensorDomain, pose: Pose, x: Vec2) -> bool {
    let dx = x.x - pose.x;
    let dy = x.y - pose.y;
    let dist = dx.hypot(dy);
    // The comparisons are positive so that a NaN anywhere means "outside".
    if let Some(max_range) = domain.max_range {
        let within = dist <= max_range;
        if !within {
            return false;
        }
    }
    if let Some(fov) = domain.fov {
        if dist > 0.0 {
            let off_heading = wrap_angle(dy.atan2(dx) - pose.theta).abs();
            let in_view = off_heading <= 0.5 * fov;
            if !in_view {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn pose(theta: f64) -> Pose {
        Pose { x: 1.0, y: 1.0, theta }
    }

    #[test]
    fn unlimited_domain_holds_everything() {
        let d = SensorDomain::default();
        assert!(in_domain(&d, pose(0.0), Vec2::new(1e6, -1e6)));
    }

    #[test]
    fn range_limit_is_inclusive() {
        let d = SensorDomain { max_range: Some(2.0), ..SensorDomain::default() };
        assert!(in_domain(&d, pose(0.0), Vec2::new(3.0, 1.0)));
        assert!(!in_domain(&d, pose(0.0), Vec2::new(3.0001, 1.0)));
    }

    #[test]
    fn fov_is_full_angle_centred_on_heading() {
        // 90 degrees full angle, looking along +y.
        let d = SensorDomain { fov: Some(PI / 2.0), ..SensorDomain::default() };
        let p = pose(PI / 2.0);
        assert!(in_domain(&d, p, Vec2::new(1.0, 5.0)));
        assert!(in_domain(&d, p, Vec2::new(1.9, 2.0))); // 42 degrees off
        assert!(!in_domain(&d, p, Vec2::new(2.1, 2.0))); // 48 degrees off
        assert!(!in_domain(&d, p, Vec2::new(1.0, 0.0))); // behind
        assert!(in_domain(&d, p, Vec2::new(1.0, 1.0))); // on the robot
    }

    #[test]
    fn fov_across_the_branch_cut() {
        // Looking along -x: directions near +pi and -pi are both in view.
        let d = SensorDomain { fov: Some(0.5), ..SensorDomain::default() };
        let p = pose(PI);
        assert!(in_domain(&d, p, Vec2::new(-5.0, 1.1)));
        assert!(in_domain(&d, p, Vec2::new(-5.0, 0.9)));
        assert!(!in_domain(&d, p, Vec2::new(5.0, 1.0)));
    }
}
