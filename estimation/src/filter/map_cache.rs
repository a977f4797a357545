//! Per time, the summed log-likelihoods of the pairs fused at that time,
//! kept for the replays that fuse them again.
//!
//! FIFO-DBF re-runs the filter from its stored time every step, and LIFO-DBF
//! re-runs its temporary chain: a time is fused again at every step until
//! it is stored for good, each time with the pairs it had plus those that
//! arrived since. Its sum ([`LogSum`], exact, so the same bits in any
//! order) is kept with the keys of the pairs in it; a replay adds only the
//! new pairs' maps, each computed once, and a time whose set did not change
//! costs no addition at all. A set that is not a superset of the kept one
//! (never in FIFO or LIFO, whose sets per time only grow) is summed anew.
//!
//! Bounded: at most [`DEFAULT_BYTES`] per target (two arrays per time:
//! 160 KB for 100 x 100 cells, 4 MB for 500 x 500). When a new sum does
//! not fit, the oldest times go first: a replay never goes back before the
//! stored time, so they are the first no longer needed. Over the bound
//! nothing changes but time: an evicted sum is made again, to the same
//! bits.

use std::collections::BTreeMap;

use protocol::sensor::{Reading, SensorModel, SensorSpec};
use protocol::{Pose, Step};

use super::log_sum::LogSum;

/// The cache's bound per target: 4 MiB, the sums of 26 times of a
/// 100 x 100 grid (twice the default replay depth), one of 500 x 500.
pub const DEFAULT_BYTES: usize = 4 << 20;

/// An observation's bits: equal keys, equal maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct ObservationKey([u64; 17]);

impl ObservationKey {
    pub(crate) fn of(spec: &SensorSpec, pose: Pose, reading: &Reading) -> ObservationKey {
        let mut k = [0u64; 17];
        let (tag, params): (u64, [f64; 5]) = match spec.model {
            SensorModel::Range { sigma } => (0, [sigma, 0.0, 0.0, 0.0, 0.0]),
            SensorModel::Bearing { sigma } => (1, [sigma, 0.0, 0.0, 0.0, 0.0]),
            SensorModel::RangeBearing { cov: [a, b, c, d] } => (2, [a, b, c, d, 0.0]),
            SensorModel::LinearFov { cov: [a, b, c, d] } => (3, [a, b, c, d, 0.0]),
            SensorModel::Binary { det_cov: [a, b, c, d], peak } => (4, [a, b, c, d, peak]),
        };
        k[0] = tag;
        for (slot, v) in k[1..6].iter_mut().zip(params) {
            *slot = v.to_bits();
        }
        let d = &spec.domain;
        let option = |v: Option<f64>| v.map_or((0, 0), |v| (1, v.to_bits()));
        (k[6], k[7]) = option(d.max_range);
        (k[8], k[9]) = option(d.fov);
        k[10] = d.p_detect.to_bits();
        (k[11], k[12], k[13]) = (pose.x.to_bits(), pose.y.to_bits(), pose.theta.to_bits());
        (k[14], k[15], k[16]) = match *reading {
            Reading::Miss => (0, 0, 0),
            Reading::Scalar(z) => (1, z.to_bits(), 0),
            Reading::Planar(z) => (2, z.x.to_bits(), z.y.to_bits()),
        };
        ObservationKey(k)
    }
}

/// Sums by time, within a byte bound.
#[derive(Debug, Default)]
pub(crate) struct MapCache {
    sums: BTreeMap<Step, (Vec<ObservationKey>, LogSum)>,
    limit: usize,
}

/// Bytes of one sum of `cells` cells.
pub(crate) fn sum_bytes(cells: usize) -> usize {
    2 * cells * std::mem::size_of::<f64>()
}

impl MapCache {
    pub(crate) fn new(limit: usize) -> MapCache {
        MapCache { sums: BTreeMap::new(), limit }
    }

    /// Sums held, and their bytes.
    pub(crate) fn size(&self) -> (usize, usize) {
        (self.sums.len(), self.sums.values().map(|(_, s)| sum_bytes(s.cells())).sum())
    }

    /// The sum of the maps of the observations with `keys` (sorted) fused
    /// at `time`; `fill(i, sum)` adds the map of observation `i` to `sum`,
    /// for those not in it yet. The one sum asked for is always held,
    /// whatever the bound.
    pub(crate) fn sum(
        &mut self,
        time: Step,
        keys: &[ObservationKey],
        cells: usize,
        mut fill: impl FnMut(usize, &mut LogSum),
    ) -> &LogSum {
        let (held, mut sum) = match self.sums.remove(&time) {
            Some((held, sum)) if sum.cells() == cells && is_subset(&held, keys) => (held, sum),
            _ => (Vec::new(), LogSum::zeros(cells)),
        };
        // keys minus held, as multisets (a reading repeated is one more term).
        let mut was_held = held.iter().peekable();
        let missing: Vec<usize> =
            (0..keys.len()).filter(|&i| was_held.next_if(|k| **k == keys[i]).is_none()).collect();
        for i in missing {
            fill(i, &mut sum);
        }
        while !self.sums.is_empty() && self.size().1 + sum_bytes(cells) > self.limit {
            self.sums.pop_first();
        }
        &self.sums.entry(time).or_insert((keys.to_vec(), sum)).1
    }
}

/// Whether `small` is in `big` as multisets; both sorted.
fn is_subset(small: &[ObservationKey], big: &[ObservationKey]) -> bool {
    let mut rest = big.iter();
    small.iter().all(|k| rest.by_ref().any(|b| b == k))
}
