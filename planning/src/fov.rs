//! The sector field of view (Eq. 4.1-4.2) and its smooth stand-in for the
//! arrival indicator (Eq. 4.5).

use nalgebra::Vector2;

/// Sector of radius `range` and full angle `2 * half_angle` about the heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sector {
    pub range: f64,
    pub half_angle: f64,
}

impl Sector {
    /// Whether `target` is inside the sector of a sensor at `pos` facing
    /// `heading` (Eq. 4.2). A target at the sensor itself counts as seen.
    pub fn contains(&self, pos: Vector2<f64>, heading: f64, target: Vector2<f64>) -> bool {
        let q = target - pos;
        let d = q.norm();
        if !(d <= self.range) {
            return false;
        }
        if d < 1e-12 {
            return true;
        }
        let cos = (q.x * heading.cos() + q.y * heading.sin()) / d;
        cos >= self.half_angle.cos()
    }
}

/// Shape parameters of the bell functions of Eq. 4.5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smooth {
    pub alpha1: f64,
    pub alpha2: f64,
    pub half_angle: f64,
}

impl Smooth {
    /// Range factor of Eq. 4.5: `1 / (1 + alpha1 |target - pos|^2)`. This
    /// alone is the first step of the sequential planning (full angle).
    pub fn range_factor(&self, pos: Vector2<f64>, target: Vector2<f64>) -> f64 {
        1.0 / (1.0 + self.alpha1 * (target - pos).norm_squared())
    }

    /// Angle factor of Eq. 4.5 for heading `heading` and direction
    /// `bearing` from the sensor to the target.
    pub fn angle_factor(&self, heading: f64, bearing: f64) -> f64 {
        1.0 / (1.0 + (-self.alpha2 * ((heading - bearing).cos() - self.half_angle.cos())).exp())
    }

    /// Full Eq. 4.5 for the second step: `bearing` is the direction to the
    /// target seen from the first step's reference position, so only the
    /// planned heading couples the angle factor to the robot.
    pub fn full(&self, pos: Vector2<f64>, heading: f64, target: Vector2<f64>, bearing: f64) -> f64 {
        self.range_factor(pos, target) * self.angle_factor(heading, bearing)
    }

    /// `range_factor` and its gradient with respect to `pos`.
    pub fn range_factor_grad(&self, pos: Vector2<f64>, target: Vector2<f64>) -> (f64, Vector2<f64>) {
        let r = self.range_factor(pos, target);
        (r, (pos - target) * (-2.0 * self.alpha1 * r * r))
    }

    /// `angle_factor` and its derivative with respect to `heading`.
    pub fn angle_factor_grad(&self, heading: f64, bearing: f64) -> (f64, f64) {
        let a = self.angle_factor(heading, bearing);
        (a, -a * (1.0 - a) * self.alpha2 * (heading - bearing).sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_6;

    #[test]
    fn sector_membership() {
        let s = Sector { range: 5.0, half_angle: FRAC_PI_6 };
        let o = Vector2::zeros();
        assert!(s.contains(o, 0.0, Vector2::new(4.9, 0.0)));
        assert!(!s.contains(o, 0.0, Vector2::new(5.1, 0.0)));
        assert!(s.contains(o, 0.0, Vector2::new(3.0, 1.6)), "29 degrees off");
        assert!(!s.contains(o, 0.0, Vector2::new(3.0, 1.9)), "32 degrees off");
        assert!(!s.contains(o, 0.0, Vector2::new(-1.0, 0.0)));
        assert!(!s.contains(o, 0.0, Vector2::new(f64::NAN, 0.0)));
    }

    #[test]
    fn smooth_weight_is_half_on_the_angle_boundary() {
        let w = Smooth { alpha1: 1.0, alpha2: 10.0, half_angle: FRAC_PI_6 };
        assert!((w.angle_factor(FRAC_PI_6, 0.0) - 0.5).abs() < 1e-12);
        assert!(w.angle_factor(0.0, 0.0) > 0.7 && w.angle_factor(2.0, 0.0) < 0.01);
        let p = Vector2::new(1.0, 2.0);
        assert_eq!(w.range_factor(p, p), 1.0);
        assert!((w.range_factor(p, p + Vector2::new(2.0, 0.0)) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn factor_derivatives_match_differences() {
        let w = Smooth { alpha1: 0.05, alpha2: 10.0, half_angle: FRAC_PI_6 };
        let (p, t, h) = (Vector2::new(1.0, 2.0), Vector2::new(4.0, 0.5), 1e-6);
        let (_, g) = w.range_factor_grad(p, t);
        for (k, e) in [Vector2::x(), Vector2::y()].into_iter().enumerate() {
            let fd = (w.range_factor(p + e * h, t) - w.range_factor(p - e * h, t)) / (2.0 * h);
            assert!((g[k] - fd).abs() < 1e-9, "{k}: {} vs {fd}", g[k]);
        }
        for th in [-0.4, 0.2, 0.6, 2.0] {
            let (_, d) = w.angle_factor_grad(th, 0.1);
            let fd = (w.angle_factor(th + h, 0.1) - w.angle_factor(th - h, 0.1)) / (2.0 * h);
            assert!((d - fd).abs() < 1e-8, "{th}: {d} vs {fd}");
        }
    }
}
