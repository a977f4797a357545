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
//! A sum holds the maps only over the cells some replay's prior held (per
//! row, the columns from its first to its last cell with mass): the others
//! cannot hold the posterior. A later prior that holds more of a row
//! extends that row, with every pair's map.
//!
//! The DBF drops the sums of times it has stored for good
//! ([`MapCache::forget_through`]); what is left is further bounded: at most [`DEFAULT_BYTES`] per target (two arrays per time and
//! a column range per row: 162 KB for 100 x 100 cells, 4 MB for 500 x 500). When a new sum does
//! not fit, the oldest times go first: a replay never goes back before the
//! stored time, so they are the first no longer needed. Over the bound
//! nothing changes but time: an evicted sum is made again, to the same
//! bits.

use std::collections::BTreeMap;
use std::ops::Range;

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
    sums: BTreeMap<Step, Held>,
    limit: usize,
}

/// A time's sum: the maps of `keys`, over the columns `done[iy]` of each
/// row `iy` (elsewhere the sum is 0 and means nothing).
#[derive(Debug)]
struct Held {
    keys: Vec<ObservationKey>,
    sum: LogSum,
    done: Vec<Range<usize>>,
}

/// Bytes of one sum of `cells` cells in `rows` rows.
pub(crate) fn sum_bytes(cells: usize, rows: usize) -> usize {
    2 * cells * std::mem::size_of::<f64>() + rows * std::mem::size_of::<Range<usize>>()
}

impl MapCache {
    pub(crate) fn new(limit: usize) -> MapCache {
        MapCache { sums: BTreeMap::new(), limit }
    }

    /// Sums held, and their bytes.
    pub(crate) fn size(&self) -> (usize, usize) {
        let bytes = self.sums.values().map(|h| sum_bytes(h.sum.cells(), h.done.len())).sum();
        (self.sums.len(), bytes)
    }

    /// Drops the sums of `time` and before: a replay never goes back past
    /// its stored time, so they would only wait for the bound.
    pub(crate) fn forget_through(&mut self, time: Step) {
        self.sums = self.sums.split_off(&time.saturating_add(1));
    }

    /// The sum of the maps of the observations with `keys` (sorted) fused
    /// at `time`, over at least the columns `need[iy]` of each row `iy`;
    /// `fill(i, iy, cols, sum)` adds the map of observation `i` there, for
    /// the parts not in the sum yet. The one sum asked for is always held,
    /// whatever the bound.
    pub(crate) fn sum(
        &mut self,
        time: Step,
        keys: &[ObservationKey],
        cells: usize,
        need: &[Range<usize>],
        fill: impl FnMut(usize, usize, Range<usize>, &mut LogSum),
    ) -> &LogSum {
        let rows = need.len();
        let kept = self.sums.remove(&time).filter(|h| {
            h.sum.cells() == cells && h.done.len() == rows && is_subset(&h.keys, keys)
        });
        // The oldest go first. A new sum is fresh zeroed memory, not an
        // evicted one's: the pages of the cells no prior holds are then
        // never touched, and a swarm of agents is megabytes smaller.
        while !self.sums.is_empty() && self.size().1 + sum_bytes(cells, rows) > self.limit {
            self.sums.pop_first();
        }
        let (held, mut sum, mut done) = match kept {
            Some(h) => (h.keys, h.sum, h.done),
            None => (Vec::new(), LogSum::zeros(cells), vec![0..0; rows]),
        };
        // keys minus held, as multisets (a reading repeated is one more term).
        let mut was_held = held.iter().peekable();
        let missing: Vec<usize> =
            (0..keys.len()).filter(|&i| was_held.next_if(|k| **k == keys[i]).is_none()).collect();
        extend(&mut sum, &mut done, keys.len(), &missing, need, fill);
        &self.sums.entry(time).or_insert(Held { keys: keys.to_vec(), sum, done }).sum
    }
}

/// Brings `sum`, which holds the maps of all `n` observations but those in
/// `missing` over the columns `done[iy]` of each row, to all `n` over at
/// least `need[iy]`: the missing ones over what is done, then every one
/// over what `need` adds (`done` grows to the hull of both). The sum is
/// exact, so the order of the parts changes no bit.
pub(crate) fn extend(
    sum: &mut LogSum,
    done: &mut [Range<usize>],
    n: usize,
    missing: &[usize],
    need: &[Range<usize>],
    mut fill: impl FnMut(usize, usize, Range<usize>, &mut LogSum),
) {
    for (iy, (done, need)) in done.iter_mut().zip(need).enumerate() {
        let nothing_done = done.start >= done.end;
        if !nothing_done {
            missing.iter().for_each(|&i| fill(i, iy, done.clone(), sum));
        }
        if need.is_empty() || (done.start <= need.start && need.end <= done.end) {
            continue;
        }
        let hull = if nothing_done {
            need.clone()
        } else {
            done.start.min(need.start)..done.end.max(need.end)
        };
        for i in 0..n {
            if nothing_done {
                fill(i, iy, hull.clone(), sum);
            } else {
                fill(i, iy, hull.start..done.start, sum);
                fill(i, iy, done.end..hull.end, sum);
            }
        }
        *done = hull;
    }
}

/// Whether `small` is in `big` as multisets; both sorted.
fn is_subset(small: &[ObservationKey], big: &[ObservationKey]) -> bool {
    let mut rest = big.iter();
    small.iter().all(|k| rest.by_ref().any(|b| b == k))
}
