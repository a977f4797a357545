//! `atan2` and `exp` for the cell loops: the two libm calls that dominated
//! a grid update (a bearing map is one `atan2` per cell, a posterior one
//! `exp` per cell). Written on four lanes at once (`wide`'s `f64x4`, SSE2
//! pairs on a baseline x86-64) without data-dependent branches; accurate
//! to a few units in the last place (the bounds are tested against libm
//! below), far inside any sensor's noise.
//!
//! Both are the classic Cephes reductions (S. Moshier, "Methods and
//! Programs for Mathematical Functions", 1989): `atan` on `[0, 0.66]` as
//! `x + x^3 P(x^2) / Q(x^2)` (over one denominator here), `exp` as `2^k e^r` with `|r| <= ln 2 / 2`.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, LOG2_E, PI};

use wide::{f64x4, u64x4};

const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136e2,
    -6.485_021_904_942_025e1,
];
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306e1,
    1.650_270_098_316_988_5e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

/// `atan2(y, x)` in `[-pi, pi]`, for finite arguments. `(0, 0)` gives 0,
/// as libm does for positive zeros.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    atan2_x4(f64x4::splat(y), f64x4::splat(x)).to_array()[0]
}

/// [`atan2`] of four pairs at once.
///
/// One division: the reduced argument `t = n / d` (`lo / hi`, or
/// `(lo - hi) / (lo + hi)` above 0.66) and the rational `P / Q` in `t^2`
/// are put over one denominator, with `n` and `d` first scaled by a power
/// of two (exact) so that the polynomials in them cannot overflow.
#[inline(always)]
pub fn atan2_x4(y: f64x4, x: f64x4) -> f64x4 {
    let splat = f64x4::splat;
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    // Above 0.66 use atan(a) = pi/4 + atan((a - 1) / (a + 1)).
    let big = lo.simd_gt(splat(0.66) * hi);
    let n = big.bitselect(lo - hi, lo);
    let d = big.bitselect(lo + hi, hi);
    // 2^-e for d = m 2^e: d then lies in [1, 2) and |n| <= d.
    let exponent = (d.to_bits() >> 52) & u64x4::splat(0x7ff);
    let scale = f64x4::from_bits((u64x4::splat(2046) - exponent) << 52);
    let (n, d) = (n * scale, d * scale);
    let (nn, dd) = (n * n, d * d);
    let (dd2, dd3) = (dd * dd, dd * dd * dd);
    let (dd4, dd5) = (dd2 * dd2, dd2 * dd3);
    let [p0, p1, p2, p3, p4] = ATAN_P.map(splat);
    let [q0, q1, q2, q3, q4] = ATAN_Q.map(splat);
    // t^2 P(t^2) / Q(t^2) = nn Ph / Qh, both homogeneous in (nn, dd).
    let ph = (((p0 * nn + p1 * dd) * nn + p2 * dd2) * nn + p3 * dd3) * nn + p4 * dd4;
    let qh = ((((nn + q0 * dd) * nn + q1 * dd2) * nn + q2 * dd3) * nn + q3 * dd4) * nn + q4 * dd5;
    let mut r = n * (qh + nn * ph) / (d * qh);
    r = big.bitselect(r + splat(FRAC_PI_4), r);
    r = ay.simd_gt(ax).bitselect(splat(FRAC_PI_2) - r, r);
    r = x.simd_lt(splat(0.0)).bitselect(splat(PI) - r, r);
    // The origin (0 / 0 above) is 0.
    r = hi.simd_gt(splat(0.0)).bitselect(r, splat(0.0));
    y.simd_lt(splat(0.0)).bitselect(-r, r)
}

/// Below this `exp` is subnormal; [`exp_nonpositive`] gives 0 there.
pub const EXP_FLOOR: f64 = -708.0;

/// `exp(x)` for `x <= 0`, as the posterior's `exp(l - max)` needs; 0 below
/// [`EXP_FLOOR`] (libm would give a subnormal under `2.3e-308` there, a
/// mass no estimate can see), and 0 for `-inf` and NaN. The filters use
/// the four-lane form; this one is what the tests hold to libm.
#[cfg(test)]
pub fn exp_nonpositive(x: f64) -> f64 {
    exp_nonpositive_x4(f64x4::splat(x)).to_array()[0]
}

/// [`exp_nonpositive`] of four at once.
#[inline(always)]
pub fn exp_nonpositive_x4(x: f64x4) -> f64x4 {
    let splat = f64x4::splat;
    // k = round(x / ln 2) through the 1.5 * 2^52 trick: adding it leaves k
    // in the low bits of the mantissa, with no float-to-int conversion.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    // ln 2 in two parts (Cody and Waite): `k * LN2_HI` is exact.
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let inside = x.simd_gt(splat(EXP_FLOOR)); // false for NaN
    let xc = inside.bitselect(x, splat(EXP_FLOOR));
    let shifted = xc * splat(LOG2_E) + splat(SHIFTER);
    let k = shifted - splat(SHIFTER);
    let r = (xc - k * splat(LN2_HI)) - k * splat(LN2_LO);
    // e^r on |r| <= ln 2 / 2 by its Taylor series to r^13 (remainder below
    // 4e-18 relative), in Estrin's form: a tree of depth 4 rather than a
    // chain of 13 multiply-adds.
    const C: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let (r2, r4) = (r * r, r * r * r * r);
    let r8 = r4 * r4;
    let pair = |i: usize| splat(C[i]) + splat(C[i + 1]) * r;
    let q0 = pair(0) + pair(2) * r2;
    let q1 = pair(4) + pair(6) * r2;
    let q2 = pair(8) + pair(10) * r2;
    let e = (q0 + q1 * r4) + (q2 + pair(12) * r4) * r8;
    // 2^k from k's bits: biased exponent k + 1023, with k in [-1022, 0].
    let two_k = f64x4::from_bits((shifted.to_bits() + u64x4::splat(1023)) << 52);
    inside.bitselect(e * two_k, splat(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn atan2_is_within_two_ulps_of_libm_everywhere() {
        let mut rng = StdRng::seed_from_u64(7);
        let check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            // Relative, but absolute (in units of 1e-3 rad) near 0, where an
            // angle's ulp is far below any sensor's noise.
            let bound = 2.0 * f64::EPSILON * want.abs().max(1e-3);
            assert!((got - want).abs() <= bound, "atan2({y}, {x}) = {got}, libm {want}");
        };
        for i in 0..1_000_000 {
            // Field-sized offsets, and every scale from 1e-8 to 1e8.
            let scale = if i % 2 == 0 { 100.0 } else { 10f64.powf(rng.random_range(-8.0..8.0)) };
            let (y, x): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            check(scale * y, scale * x);
        }
        // Octant and branch boundaries, axes, tiny and huge ratios.
        for &(y, x) in &[
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (0.66, 1.0),
            (0.660_000_000_1, 1.0),
            (1.0, 0.66),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (-1e-12, -5.0),
            (3.0, -1e-12),
            (0.0, 0.0),
            (1e200, 3e199),
            (-2e-200, 1e-200),
        ] {
            check(y, x);
        }
    }

    #[test]
    fn exp_is_within_two_ulps_of_libm_down_to_its_floor() {
        let mut rng = StdRng::seed_from_u64(8);
        for i in 0..1_000_000 {
            let x: f64 = if i % 2 == 0 {
                rng.random_range(-40.0..0.0)
            } else {
                rng.random_range(EXP_FLOOR..0.0)
            };
            let (got, want) = (exp_nonpositive(x), x.exp());
            assert!(
                (got - want).abs() <= 2.0 * f64::EPSILON * want,
                "exp({x}) = {got}, libm {want}"
            );
        }
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-0.0), 1.0);
        assert_eq!(exp_nonpositive(EXP_FLOOR - 1.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
        assert!(exp_nonpositive(EXP_FLOOR + 1e-9) > 0.0);
    }
}
