//! The 1-D transition kernel along one grid axis: how the mass of one cell
//! spreads over its neighbours in one step of `x + d + N(0, s^2)`, all in
//! cell units.

use std::f64::consts::SQRT_2;
use std::ops::Range;

use super::erf::{erf, normal_interval};

/// Half-width of the Gaussian kernel, in standard deviations. The mass
/// beyond +-4 s is 6.3e-5; it is cut and the rest rescaled to 1 so that the
/// kernel moves mass without creating or destroying it.
const TRUNCATION_SIGMAS: f64 = 4.0;

/// Weights of the integer offsets `first, first + 1, ...`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Kernel {
    pub(crate) first: i64,
    pub(crate) weights: Vec<f64>,
}

impl Kernel {
    /// The kernel of a shift by `shift` cells with noise `sigma` cells, for
    /// an axis of `n` cells. Offsets that no cell of the axis could land on
    /// (|m| >= n) are left out: that mass leaves the field whatever the
    /// start. Callers pass finite `shift` and finite `sigma >= 0`.
    ///
    /// - `sigma > 0`: the `N(shift, sigma^2)` mass of each interval
    ///   `[m - 0.5, m + 0.5]`, truncated at +-4 sigma.
    /// - `sigma == 0`: linear interpolation between `floor(shift)` and
    ///   `floor(shift) + 1`, so a whole-cell shift is a single weight 1.
    pub(crate) fn new(shift: f64, sigma: f64, n: usize) -> Kernel {
        let (lo, weights) =
            if sigma > 0.0 { gaussian(shift, sigma, n) } else { interpolation(shift) };
        clip(lo, weights, n as f64 - 1.0)
    }

    /// Spreads each row of `input` (rows of `len` cells) along the row into
    /// `output` (overwritten). Returns the mass that left the field.
    ///
    /// A gather per tap, `out[i] += w * in[i - offset]`, over the cells
    /// between the row's first and last non-zero mass only: the products of
    /// the others are +0, and adding +0 changes no sum, so the bits are
    /// those of the whole row (a localised PDF is zero on much of each row).
    pub(crate) fn along_rows(&self, input: &[f64], output: &mut [f64], len: usize) -> f64 {
        let mut dropped = 0.0;
        for (src, dst) in input.chunks_exact(len).zip(output.chunks_exact_mut(len)) {
            dst.fill(0.0);
            let Some(support) = support(src) else { continue };
            for (offset, w) in self.taps() {
                let (from, _, lost) = split(len, offset);
                let from = from.start.max(support.start)..from.end.min(support.end);
                if !from.is_empty() {
                    let to = from.start.wrapping_add_signed(offset as isize)..from.end.wrapping_add_signed(offset as isize);
                    dst[to].iter_mut().zip(&src[from]).for_each(|(o, m)| *o += m * w);
                }
                let lost = lost.start.max(support.start)..lost.end.min(support.end);
                if !lost.is_empty() {
                    dropped += w * src[lost].iter().sum::<f64>();
                }
            }
        }
        dropped
    }

    /// Spreads `input` across its rows (of `len` cells) into `output`
    /// (overwritten): the same gather with whole rows as the elements, each
    /// row over its own span of non-zero masses.
    pub(crate) fn across_rows(&self, input: &[f64], output: &mut [f64], len: usize) -> f64 {
        let rows = input.len() / len;
        output.fill(0.0);
        let spans: Vec<Option<Range<usize>>> = input.chunks_exact(len).map(support).collect();
        let mut dropped = 0.0;
        for (offset, w) in self.taps() {
            let (from, to, lost) = split(rows, offset);
            for (r_to, r_from) in to.zip(from) {
                let Some(span) = &spans[r_from] else { continue };
                let dst = &mut output[r_to * len + span.start..r_to * len + span.end];
                let src = &input[r_from * len + span.start..r_from * len + span.end];
                dst.iter_mut().zip(src).for_each(|(o, m)| *o += m * w);
            }
            dropped += w * input[lost.start * len..lost.end * len].iter().sum::<f64>();
        }
        dropped
    }

    /// `(offset, weight)` per tap.
    fn taps(&self) -> impl Iterator<Item = (i64, f64)> + '_ {
        self.weights.iter().enumerate().map(|(k, &w)| (self.first + k as i64, w))
    }
}

/// The cells from the first to the last of `row` whose mass is not +0
/// (`None` if there is none). Only +0 is left out: its products with the
/// weights are +0 too, and adding +0 to a mass (never -0) changes no bit.
fn support(row: &[f64]) -> Option<Range<usize>> {
    let first = row.iter().position(|m| m.to_bits() != 0)?;
    let last = row.iter().rposition(|m| m.to_bits() != 0)?;
    Some(first..last + 1)
}

/// For a shift by `offset` along `n` items: the sources that land inside,
/// where they land, and the sources that leave (one end of the axis).
fn split(n: usize, offset: i64) -> (Range<usize>, Range<usize>, Range<usize>) {
    let shift = usize::try_from(offset.unsigned_abs()).unwrap_or(usize::MAX).min(n);
    if offset >= 0 {
        (0..n - shift, shift..n, n - shift..n)
    } else {
        (shift..n, 0..n - shift, 0..shift)
    }
}

/// Offsets and weights of the truncated, binned `N(shift, sigma^2)`.
fn gaussian(shift: f64, sigma: f64, n: usize) -> (f64, Vec<f64>) {
    let r = TRUNCATION_SIGMAS * sigma;
    // The cells whose interval meets [shift - r, shift + r]; no further out
    // than the axis is long, so a huge sigma cannot allocate a huge kernel.
    let reach = n as f64 - 1.0;
    let lo = ((shift - r - 0.5).floor() + 1.0).max(-reach - 1.0);
    let hi = ((shift + r + 0.5).ceil() - 1.0).min(reach + 1.0);
    let kept = erf(TRUNCATION_SIGMAS / SQRT_2);
    let mut weights = Vec::new();
    let mut m = lo;
    while m <= hi {
        let a = (m - 0.5).max(shift - r);
        let b = (m + 0.5).min(shift + r);
        weights.push(normal_interval((a - shift) / sigma, (b - shift) / sigma) / kept);
        m += 1.0;
    }
    (lo, weights)
}

/// Offsets and weights of a noiseless shift: linear interpolation between
/// the two whole-cell shifts around it, a single weight 1 when it is whole.
fn interpolation(shift: f64) -> (f64, Vec<f64>) {
    let base = shift.floor();
    let frac = shift - base;
    if frac == 0.0 {
        (base, vec![1.0])
    } else {
        (base, vec![1.0 - frac, frac])
    }
}

/// Drops the offsets outside `[-reach, reach]`: no cell of the axis can
/// land there. Done in f64 so that an absurd shift cannot overflow an
/// integer on the way.
fn clip(lo: f64, mut weights: Vec<f64>, reach: f64) -> Kernel {
    let skip = (-reach - lo).max(0.0).min(weights.len() as f64) as usize;
    weights.drain(..skip);
    let first = lo + skip as f64;
    let keep = (reach - first + 1.0).max(0.0).min(weights.len() as f64) as usize;
    weights.truncate(keep);
    if weights.is_empty() {
        return Kernel { first: 0, weights };
    }
    Kernel { first: first as i64, weights }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_cell_shift_is_one_weight() {
        assert_eq!(Kernel::new(3.0, 0.0, 10), Kernel { first: 3, weights: vec![1.0] });
        assert_eq!(Kernel::new(-2.0, 0.0, 10), Kernel { first: -2, weights: vec![1.0] });
    }

    #[test]
    fn fractional_shift_interpolates() {
        let k = Kernel::new(-1.25, 0.0, 10);
        assert_eq!(k.first, -2);
        assert_eq!(k.weights, vec![0.25, 0.75]);
    }

    #[test]
    fn shift_beyond_the_axis_is_empty() {
        assert!(Kernel::new(12.0, 0.0, 10).weights.is_empty());
        assert!(Kernel::new(-9.5, 0.0, 10).weights.len() == 1);
        assert!(Kernel::new(40.0, 1.0, 10).weights.is_empty());
    }

    #[test]
    fn gaussian_kernel_has_unit_mass_and_right_moments() {
        let k = Kernel::new(0.3, 1.5, 100);
        let total: f64 = k.weights.iter().sum();
        assert!((total - 1.0).abs() < 1e-14, "{total}");
        let offsets = (0..k.weights.len()).map(|i| (k.first + i as i64) as f64);
        let mean: f64 = offsets.clone().zip(&k.weights).map(|(m, w)| m * w).sum();
        assert!((mean - 0.3).abs() < 1e-4, "{mean}");
        // Binned N(0.3, 1.5^2): variance ~ sigma^2 + 1/12, less the cut tails.
        let var: f64 = offsets.zip(&k.weights).map(|(m, w)| (m - mean).powi(2) * w).sum();
        assert!((var - (2.25 + 1.0 / 12.0)).abs() < 0.01, "{var}");
    }

    /// The gather of every tap over whole rows (the first tap writes, the
    /// others add), mass leaving summed per tap over the lost cells: what
    /// the passes over each row's non-zero span must equal bit for bit.
    fn reference(k: &Kernel, input: &[f64], len: usize, along: bool) -> (Vec<u64>, u64) {
        let rows = input.len() / len;
        let mut out = vec![0.0; input.len()];
        for (t, (offset, w)) in k.taps().enumerate() {
            for r in 0..rows {
                for c in 0..len {
                    let (at, n) = if along { (c as i64, len) } else { (r as i64, rows) };
                    let from = at - offset;
                    if from < 0 || from >= n as i64 {
                        continue;
                    }
                    let src = if along { r * len + from as usize } else { from as usize * len + c };
                    let o = &mut out[r * len + c];
                    *o = if t == 0 { input[src] * w } else { *o + input[src] * w };
                }
            }
        }
        // In the order of the passes: per row then per tap along rows, per
        // tap across them.
        let mut dropped = 0.0;
        if along {
            for row in input.chunks_exact(len) {
                for (offset, w) in k.taps() {
                    dropped += w * row[split(len, offset).2].iter().sum::<f64>();
                }
            }
        } else {
            for (offset, w) in k.taps() {
                let lost = split(rows, offset).2;
                dropped += w * input[lost.start * len..lost.end * len].iter().sum::<f64>();
            }
        }
        (out.iter().map(|m| m.to_bits()).collect(), dropped.to_bits())
    }

    proptest::proptest! {
        /// Skipping the zero masses at the ends of rows, and zero rows,
        /// changes no bit of the result or of the mass that left.
        #[test]
        fn spans_give_the_bits_of_whole_rows(
            shift in -6.0..6.0f64,
            sigma in 0.0..2.5f64,
            masses in proptest::collection::vec(proptest::prop_oneof![3 => proptest::strategy::Just(0.0), 2 => 0.0..1.0f64], 48),
        ) {
            let k = Kernel::new(shift, sigma, 8);
            let (mut along, mut across) = (vec![f64::NAN; 48], vec![f64::NAN; 48]);
            let da = k.along_rows(&masses, &mut along, 8);
            let dc = k.across_rows(&masses, &mut across, 8);
            let bits = |v: &[f64]| v.iter().map(|m| m.to_bits()).collect::<Vec<u64>>();
            proptest::prop_assert_eq!((bits(&along), da.to_bits()), reference(&k, &masses, 8, true));
            proptest::prop_assert_eq!((bits(&across), dc.to_bits()), reference(&k, &masses, 8, false));
        }
    }
}
