//! The error function, accurate to a few 1e-15 relative in `erfc` wherever
//! the result is a normal f64 (x < 26.5), for the Gaussian prediction kernel.
//!
//! Why not a short approximation: Abramowitz-Stegun 7.1.26 is good to only
//! ~1e-7 absolute, which is the size of the kernel's tail weights, and the
//! kernel is applied thousands of times per run. The two expansions below
//! are textbook (DLMF 7.6.2 and 7.9.2), need no tables of magic
//! coefficients, and each is used only where it converges fast and suffers
//! no cancellation.

use std::f64::consts::{FRAC_2_SQRT_PI, SQRT_2};

/// Below this `|x|` the power series is used, above it the continued
/// fraction. At 1 the fraction needs ~190 steps, and `1 - erf` loses at
/// most ~1.5e-15 relative to cancellation (erfc(1) = 0.157).
const SERIES_LIMIT: f64 = 1.0;

/// `exp(-x^2)` without the rounding of `x^2` (Cody's split): `x^2` rounded
/// carries up to `x^2 * 1e-16` of absolute error into the exponent, 7e-14
/// relative at x = 26. Splitting `x = xh + xl` with `xh` a multiple of 1/16
/// makes `xh^2` exact, and the small remainder is rounded only relatively.
fn exp_neg_square(x: f64) -> f64 {
    let xh = (x * 16.0).trunc() / 16.0;
    let xl = (x - xh) * (x + xh);
    (-xh * xh).exp() * (-xl).exp()
}

/// `erf(x) = 2/sqrt(pi) * exp(-x^2) * sum_n 2^n x^(2n+1) / (2n+1)!!`
/// (DLMF 7.6.2). Every term is positive, so there is no cancellation.
fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0;
    // At |x| < 1 the terms fall below 1e-17 of the sum within ~25 steps.
    for _ in 0..200 {
        term *= 2.0 * x2 / (2.0 * n + 3.0);
        sum += term;
        n += 1.0;
        if term.abs() <= 1e-17 * sum.abs() {
            break;
        }
    }
    FRAC_2_SQRT_PI * exp_neg_square(x) * sum
}

/// `erfc(x) = exp(-x^2)/sqrt(pi) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...))))`
/// for `x >= 1` (DLMF 7.9.2), evaluated by the modified Lentz method.
fn erfc_continued_fraction(x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut f = x;
    let mut c = f;
    let mut d = 0.0;
    // Converges to machine precision in ~190 steps at x = 1, 57 at x = 2,
    // fewer above; the cap is a guard, never reached for x >= 1.
    for n in 1..2000 {
        let a = f64::from(n) * 0.5;
        d = x + a * d;
        if d == 0.0 {
            d = TINY;
        }
        d = 1.0 / d;
        c = x + a / c;
        if c == 0.0 {
            c = TINY;
        }
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    exp_neg_square(x) / (f * std::f64::consts::PI.sqrt())
}

/// The complementary error function, `1 - erf(x)`, without cancellation
/// for large positive `x`.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        f64::NAN
    } else if x < 0.0 {
        2.0 - erfc(-x)
    } else if x < SERIES_LIMIT {
        1.0 - erf_series(x)
    } else {
        erfc_continued_fraction(x)
    }
}

/// The error function.
pub fn erf(x: f64) -> f64 {
    if x.is_nan() {
        f64::NAN
    } else if x.abs() < SERIES_LIMIT {
        erf_series(x)
    } else if x > 0.0 {
        1.0 - erfc_continued_fraction(x)
    } else {
        erfc_continued_fraction(-x) - 1.0
    }
}

/// `P(a < Z < b)` for a standard normal `Z`, computed from whichever tail
/// keeps it free of cancellation (both bounds in the same tail would
/// otherwise subtract two numbers close to 1).
pub fn normal_interval(a: f64, b: f64) -> f64 {
    let ordered = b > a; // false for NaN too
    if !ordered {
        return 0.0;
    }
    let upper_tail = |t: f64| 0.5 * erfc(t / SQRT_2); // P(Z > t)
    let p = if a >= 0.0 {
        upper_tail(a) - upper_tail(b)
    } else if b <= 0.0 {
        upper_tail(-b) - upper_tail(-a)
    } else {
        1.0 - upper_tail(-a) - upper_tail(b)
    };
    p.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from CPython's `math.erfc` / `math.erf` (correctly
    /// rounded to within 1 ulp in this range), printed with `repr`.
    const ERFC: [(f64, f64); 14] = [
        (-3.0, 1.9999779095030015),
        (-1.5, 1.9661051464753108),
        (-0.2, 1.2227025892104786),
        (0.0, 1.0),
        (1e-09, 0.9999999988716208),
        (0.3, 0.6713732405408726),
        (1.0, 0.15729920705028513),
        (1.9999, 0.004679802092970608),
        (2.0, 0.004677734981047265),
        (2.5, 0.0004069520174449589),
        (3.7, 1.6715105790914596e-07),
        (5.0, 1.5374597944280351e-12),
        (10.0, 2.088487583762545e-45),
        (26.0, 5.663192408856143e-296),
    ];

    const ERF: [(f64, f64); 5] = [
        (1e-12, 1.1283791670955126e-12),
        (0.5, 0.5204998778130465),
        (-1.2, -0.9103139782296353),
        (1.9999, 0.9953201979070294),
        (3.0, 0.9999779095030014),
    ];

    #[test]
    fn erfc_matches_reference() {
        // Tolerance: a sweep of [-6, 26] in steps of 0.01 against CPython
        // measured at most 2.7e-15 relative; 1e-14 leaves room for the
        // reference's own last-ulp rounding.
        for (x, want) in ERFC {
            let got = erfc(x);
            assert!(((got - want) / want).abs() < 1e-14, "erfc({x}) = {got}, want {want}");
        }
    }

    #[test]
    fn erf_matches_reference() {
        for (x, want) in ERF {
            let got = erf(x);
            assert!(((got - want) / want).abs() < 1e-14, "erf({x}) = {got}, want {want}");
        }
        assert!(erf(f64::NAN).is_nan() && erfc(f64::NAN).is_nan());
        assert_eq!(erfc(40.0), 0.0);
        assert_eq!(erfc(-40.0), 2.0);
    }

    #[test]
    fn normal_interval_is_consistent() {
        // Whole line, symmetric halves, and a far tail without cancellation.
        assert!((normal_interval(-40.0, 40.0) - 1.0).abs() < 1e-15);
        assert!((normal_interval(-40.0, 0.0) - 0.5).abs() < 1e-15);
        let far = normal_interval(7.0, 8.0);
        let want = 0.5 * (erfc(7.0 / SQRT_2) - erfc(8.0 / SQRT_2));
        assert!(far > 0.0 && ((far - want) / want).abs() < 1e-14);
        assert_eq!(normal_interval(1.0, 1.0), 0.0);
        assert_eq!(normal_interval(2.0, 1.0), 0.0);
    }
}
