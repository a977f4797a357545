//! What goes into and comes out of one [`FifoDbf::step`](super::FifoDbf::step).

use protocol::agent_to_agent::{Pair, TrackRow};

/// One received FIFO payload.
#[derive(Debug, Clone, Copy)]
pub struct Incoming<'a> {
    pub pairs: &'a [Pair],
    pub track_list: &'a [TrackRow],
}

/// Pairs that will never be in this robot's stored PDF. Without a window
/// and without a restart FIFO loses none (Theorem 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FifoLosses {
    /// Missing when the window (Remark 3) forced the stored PDF past their
    /// time.
    pub windowed: u64,
    /// Of the times a restarted agent skipped to catch up with what the
    /// others say its previous incarnation had fused.
    pub restart: u64,
}

impl FifoLosses {
    pub fn total(&self) -> u64 {
        self.windowed + self.restart
    }
}

/// What happened in one [`FifoDbf::step`](super::FifoDbf::step).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FifoOutcome {
    /// Per target: a filter stage of a time after the stored time found no
    /// consistent cell (or lost all mass) and was skipped.
    pub diverged: Vec<bool>,
    /// Pairs new to the CB this step (the own one included).
    pub fresh_pairs: usize,
    /// Received payloads dropped whole: a pair of an unknown robot, of step
    /// 0 or not before this step, or a TL that does not fit the swarm or
    /// claims a time after this step.
    pub rejected_buffers: usize,
    /// Pairs removed by trimming this step.
    pub trimmed: usize,
    /// Pairs removed by the window this step.
    pub windowed: usize,
}
