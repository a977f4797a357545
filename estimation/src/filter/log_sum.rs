//! The sum, cell by cell, of the log-likelihood maps an update fuses, made
//! exact so that it is the same bits in any order of the maps.
//!
//! Floating-point addition is not associative: summed in arrival order,
//! two robots fusing the same pairs would hold PDFs that differ in the last
//! bits, and a replay that adds a late pair to a time's sum would differ
//! from one that sums the whole set again. Each term is therefore split
//! into a multiple of 2^-16 and a multiple of 2^-60 (the rest, below
//! 2^-60 ~ 9e-19, is rounded away), and the two parts are summed in two
//! arrays. Sums of multiples of 2^-q are exact in f64 while they stay below
//! 2^(53-q), so every sum here is exact, hence order-free, for up to
//! [`MAX_TERMS`] terms of at least [`FLOOR`] each. A term below the floor
//! is impossible (`-inf`): `e^-1.3e8` is zero next to any cell that
//! is possible at all.

/// The smallest log-likelihood kept; below it a cell is impossible.
pub const FLOOR: f64 = -134_217_728.0; // -2^27

/// Terms per sum for which the sum is exact (2^10: the high part stays
/// below 2^37, the low part below 2^-7).
pub const MAX_TERMS: usize = 1 << 10;

/// Adding then subtracting these rounds to a multiple of 2^-16 (for
/// |v| < 2^35) and of 2^-60 (for |v| < 2^-9): their ulps.
const HI_SHIFTER: f64 = 1.5 * (1u64 << 36) as f64;
const LO_SHIFTER: f64 = 1.5 / 256.0;

/// A sum of maps over the cells of a grid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LogSum {
    hi: Vec<f64>,
    lo: Vec<f64>,
}

impl LogSum {
    pub(crate) fn zeros(cells: usize) -> LogSum {
        LogSum { hi: vec![0.0; cells], lo: vec![0.0; cells] }
    }

    pub(crate) fn cells(&self) -> usize {
        self.hi.len()
    }

    /// Adds one term per cell to the cells from `start` on, one per term
    /// of `terms` (a row of a map, say); `-inf`, NaN and anything below
    /// [`FLOOR`] make the cell impossible.
    pub(crate) fn add_at(&mut self, start: usize, terms: &[f64]) {
        let end = start + terms.len();
        for ((h, l), &v) in
            self.hi[start..end].iter_mut().zip(self.lo[start..end].iter_mut()).zip(terms)
        {
            let possible = v >= FLOOR; // false for NaN
            let high = (v + HI_SHIFTER) - HI_SHIFTER;
            // Exact: v and high are within 2^-17 of each other.
            let low = ((v - high) + LO_SHIFTER) - LO_SHIFTER;
            *h += if possible { high } else { f64::NEG_INFINITY };
            *l += if possible { low } else { 0.0 };
        }
    }

    /// The two parts per cell, whose sum is the value.
    pub(crate) fn parts(&self) -> (&[f64], &[f64]) {
        (&self.hi, &self.lo)
    }

    /// The sum per cell, `-inf` where impossible.
    pub(crate) fn values(&self) -> impl Iterator<Item = f64> + Clone + '_ {
        self.hi.iter().zip(&self.lo).map(|(h, l)| h + l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sum(maps: &[Vec<f64>]) -> Vec<u64> {
        let mut s = LogSum::zeros(maps[0].len());
        maps.iter().for_each(|m| s.add_at(0, m));
        s.values().map(f64::to_bits).collect()
    }

    fn term() -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => -50.0..5.0f64,
            2 => -1e7..0.0f64,
            1 => -1e-12..1e-12f64,
            1 => Just(f64::NEG_INFINITY),
            1 => Just(-2e8), // below the floor
        ]
    }

    proptest! {
        /// Any order of the maps, the same bits; and the value is the
        /// plain sum to within its rounding.
        #[test]
        fn the_sum_is_the_same_bits_in_any_order(
            maps in prop::collection::vec(prop::collection::vec(term(), 6), 1..40),
            rotation in 0usize..40,
        ) {
            let mut shuffled = maps.clone();
            shuffled.reverse();
            let n = shuffled.len();
            shuffled.rotate_left(rotation % n);
            prop_assert_eq!(sum(&maps), sum(&shuffled));
            for (cell, bits) in sum(&maps).into_iter().enumerate() {
                let got = f64::from_bits(bits);
                let terms: Vec<f64> = maps.iter().map(|m| m[cell]).collect();
                if terms.iter().any(|&t| t.is_nan() || t < FLOOR) {
                    prop_assert_eq!(got, f64::NEG_INFINITY);
                } else {
                    let want: f64 = terms.iter().sum();
                    let scale: f64 = terms.iter().map(|t| t.abs()).sum::<f64>().max(1.0);
                    prop_assert!((got - want).abs() <= 1e-15 * scale, "{} vs {}", got, want);
                }
            }
        }
    }

    #[test]
    fn a_full_sum_of_floor_terms_is_exact() {
        let mut s = LogSum::zeros(2);
        for _ in 0..MAX_TERMS - 1 {
            s.add_at(0, &[FLOOR + 0.5, -0.1]);
        }
        let want = [(MAX_TERMS - 1) as f64 * (FLOOR + 0.5), -0.1 * (MAX_TERMS - 1) as f64];
        let got: Vec<f64> = s.values().collect();
        assert_eq!(got[0], want[0], "multiples of 2^-16: exact");
        assert!((got[1] - want[1]).abs() < 1e-12);
    }
}
