//! The track list (TL, Algorithms 6 and 7 as ALGORITHMS.md section 4 restates them): what
//! one robot knows of every robot's progress, so that it can drop from its
//! CB the pairs nobody needs any more.
//!
//! Row `j` of robot `i` is `(T_ij, b_ij)`: as far as `i` knows, `j` holds or
//! has fused every robot's pairs of all times before `T_ij`, and of time
//! `T_ij` holds the pairs of the robots whose bit is set. Every row is a
//! past snapshot of robot `j`'s own row, and what a row claims stays true
//! as `j` goes on (its stored time only grows and it never removes a pair
//! it has not fused), so old news is never wrong news, only late.

use protocol::agent_to_agent::TrackRow;
use protocol::{AgentId, Step};

use super::fifo::FifoBuffer;

/// A received TL that does not fit the swarm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum TrackListError {
    /// One row per robot is expected.
    #[error("track list of {found} rows in a swarm of {expected} robots")]
    Rows { found: usize, expected: usize },
    /// A row's bitmap is not `ceil(N / 8)` bytes.
    #[error("row {row} has a bitmap of {found} bytes, expected {expected}")]
    Bitmap { row: usize, found: usize, expected: usize },
}

/// The TL of one robot: one row per robot, indexed by agent id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrackList {
    own: usize,
    n: usize,
    rows: Vec<TrackRow>,
}

impl TrackList {
    /// The initial TL of robot `own` in a swarm of `n` (Algorithm 4): every
    /// row at time 1 with no bits, i.e. nothing known of anybody.
    pub fn new(n: usize, own: AgentId) -> TrackList {
        let row = TrackRow { time: 1, has: vec![0; TrackRow::bitmap_len(n)] };
        TrackList { own: usize::from(own), n, rows: vec![row; n] }
    }

    /// A TL from received rows, with `own` as its owner (a fixture, or a
    /// TL read back from the wire). Bits past robot `n - 1` are cleared.
    pub fn from_rows(own: AgentId, rows: Vec<TrackRow>) -> Result<TrackList, TrackListError> {
        let n = rows.len();
        check(&rows, n)?;
        let mut tl = TrackList { own: usize::from(own), n, rows };
        for r in &mut tl.rows {
            mask(&mut r.has, n);
        }
        Ok(tl)
    }

    /// The rows to send, indexed by agent id.
    pub fn to_rows(&self) -> Vec<TrackRow> {
        self.rows.clone()
    }

    pub fn rows(&self) -> &[TrackRow] {
        &self.rows
    }

    pub fn row(&self, robot: AgentId) -> Option<&TrackRow> {
        self.rows.get(usize::from(robot))
    }

    /// Algorithm 6 (1): the own row is `(t_s + 1, which robots' pairs of
    /// that time the own CB holds)`: the first time not yet complete here.
    pub fn set_own(&mut self, stored_time: Step, buffer: &FifoBuffer) {
        let time = stored_time.saturating_add(1);
        let mut row = TrackRow { time, has: vec![0; TrackRow::bitmap_len(self.n)] };
        for p in buffer.at(time) {
            row.set(usize::from(p.agent));
        }
        self.rows[self.own] = row;
    }

    /// Algorithm 6 (2): merges a received TL into the rows of the other
    /// robots. Per row, the later time wins; on equal times the bits are
    /// OR-ed (both are true of the same time). The own row is never taken
    /// from others: this robot knows its own state. All or nothing.
    pub fn merge(&mut self, received: &[TrackRow]) -> Result<(), TrackListError> {
        check(received, self.n)?;
        for (j, r) in received.iter().enumerate() {
            if j == self.own {
                continue;
            }
            let mine = &mut self.rows[j];
            if r.time > mine.time {
                *mine = r.clone();
                mask(&mut mine.has, self.n);
            } else if r.time == mine.time {
                for (a, b) in mine.has.iter_mut().zip(&r.has) {
                    *a |= b;
                }
                mask(&mut mine.has, self.n);
            }
        }
        Ok(())
    }

    /// `T_min = min_j T_ij`.
    pub fn t_min(&self) -> Step {
        self.rows.iter().map(|r| r.time).min().unwrap_or(1)
    }

    /// Algorithm 7 as ALGORITHMS.md section 4 restates it: the latest time `t` such that
    /// the pairs of every time `<= t` may be removed. That is `T_min - 1`,
    /// or `T_min` when every row at `T_min` has all bits set; and never
    /// past `stored_time`, so a pair this robot has not fused stays (the
    /// own row is at `stored_time + 1` and never full, so this is only a
    /// guard). 0 means nothing may go.
    pub fn trim_bound(&self, stored_time: Step) -> Step {
        let t_min = self.t_min();
        let all_full =
            self.rows.iter().filter(|r| r.time == t_min).all(|r| (0..self.n).all(|l| r.has(l)));
        let bound = if all_full { t_min } else { t_min.saturating_sub(1) };
        bound.min(stored_time)
    }

    /// Speaks for `robot`, which has no process: its row becomes this
    /// robot's own. It needs no pair, so its row, which would otherwise
    /// never move again, must not hold trimming back; and should it come
    /// back, the row tells it to skip what the others have let go (a
    /// restarted FIFO skips to what it is told it had fused).
    pub fn vouch_for(&mut self, robot: AgentId) {
        let j = usize::from(robot);
        if j != self.own && j < self.rows.len() {
            self.rows[j] = self.rows[self.own].clone();
        }
    }
}

fn check(rows: &[TrackRow], n: usize) -> Result<(), TrackListError> {
    if rows.len() != n {
        return Err(TrackListError::Rows { found: rows.len(), expected: n });
    }
    let expected = TrackRow::bitmap_len(n);
    match rows.iter().position(|r| r.has.len() != expected) {
        Some(row) => Err(TrackListError::Bitmap { row, found: rows[row].has.len(), expected }),
        None => Ok(()),
    }
}

/// Clears the padding bits past robot `n - 1`, so that a sender's garbage
/// there can never make a row look full.
fn mask(has: &mut [u8], n: usize) {
    let used = n % 8; // bits of the last byte that name robots; 0: all 8
    if let (Some(last), 1..) = (has.last_mut(), used) {
        *last &= (1u8 << used) - 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::agent_to_agent::Pair;
    use protocol::Pose;

    fn row(time: Step, bits: &[usize], n: usize) -> TrackRow {
        let mut r = TrackRow { time, has: vec![0; TrackRow::bitmap_len(n)] };
        for &l in bits {
            r.set(l);
        }
        r
    }

    fn pair(agent: AgentId, step: Step) -> Pair {
        Pair { agent, step, pose: Pose::default(), readings: Vec::new() }
    }

    #[test]
    fn own_row_is_the_first_incomplete_time_and_its_holders() {
        let mut b = FifoBuffer::new(3);
        b.merge(&[pair(0, 4), pair(2, 4), pair(1, 5)]).expect("in range");
        let mut tl = TrackList::new(3, 1);
        tl.set_own(3, &b);
        assert_eq!(tl.row(1), Some(&row(4, &[0, 2], 3)));
        assert_eq!(tl.row(0), Some(&row(1, &[], 3)), "others start knowing nothing");
    }

    #[test]
    fn merge_takes_later_rows_ors_equal_ones_and_keeps_the_own_row() {
        let n = 4;
        let mut tl = TrackList::from_rows(
            0,
            vec![row(2, &[], n), row(5, &[0], n), row(5, &[1], n), row(7, &[3], n)],
        )
        .expect("fits");
        let received =
            vec![row(9, &[0, 1, 2, 3], n), row(6, &[2], n), row(5, &[3], n), row(6, &[0], n)];
        tl.merge(&received).expect("fits");
        assert_eq!(
            tl.rows(),
            &[row(2, &[], n), row(6, &[2], n), row(5, &[1, 3], n), row(7, &[3], n)]
        );
    }

    #[test]
    fn trims_before_t_min_and_t_min_when_full_never_past_the_stored_time() {
        let n = 2;
        let tl = TrackList::from_rows(0, vec![row(6, &[0], n), row(4, &[0], n)]).expect("fits");
        assert_eq!(tl.t_min(), 4);
        assert_eq!(tl.trim_bound(10), 3);
        let full =
            TrackList::from_rows(0, vec![row(6, &[0], n), row(4, &[0, 1], n)]).expect("fits");
        assert_eq!(full.trim_bound(10), 4);
        assert_eq!(full.trim_bound(2), 2, "never a pair later than the own stored time");
        assert_eq!(TrackList::new(2, 0).trim_bound(0), 0, "nothing known, nothing trimmed");
    }

    #[test]
    fn padding_bits_never_make_a_row_full() {
        // Three robots: bits 3..8 of the one bitmap byte are padding.
        let rows = vec![TrackRow { time: 2, has: vec![0b1111_1011] }; 3];
        let tl = TrackList::from_rows(0, rows).expect("fits");
        assert_eq!(tl.row(1).map(|r| r.has.clone()), Some(vec![0b011]));
        assert_eq!(tl.trim_bound(9), 1);
    }

    #[test]
    fn round_trips_and_rejects_misfits() {
        let tl = TrackList::new(9, 3);
        assert_eq!(TrackList::from_rows(3, tl.to_rows()), Ok(tl.clone()));
        let mut other = tl.clone();
        assert_eq!(
            other.merge(&tl.to_rows()[..8]),
            Err(TrackListError::Rows { found: 8, expected: 9 })
        );
        let mut bad = tl.to_rows();
        bad[4].has = vec![0];
        assert_eq!(
            other.merge(&bad),
            Err(TrackListError::Bitmap { row: 4, found: 1, expected: 2 })
        );
        assert_eq!(other, tl, "a misfit changes nothing");
    }
}
