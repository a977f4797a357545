//! Angles on the circle: bearings are compared modulo a full turn.

use std::f64::consts::{PI, TAU};

/// Wraps `a` into (-pi, pi].
///
/// The half-open side matters: a bearing of exactly -pi and one of pi are the
/// same direction and must compare equal after wrapping.
pub fn wrap_angle(a: f64) -> f64 {
    // `rem_euclid` gives [0, 2pi) (or 2pi itself after rounding for a tiny
    // negative input); both map correctly below.
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5 + TAU) - 0.5).abs() < 1e-12);
        assert!((wrap_angle(-0.5 - 2.0 * TAU) + 0.5).abs() < 1e-12);
        assert_eq!(wrap_angle(0.0), 0.0);
        assert!(wrap_angle(-1e-300) <= 0.0 || wrap_angle(-1e-300) == 0.0);
        for i in -100..=100 {
            let w = wrap_angle(f64::from(i) * 0.37);
            assert!(w > -PI && w <= PI, "{w}");
        }
    }
}
