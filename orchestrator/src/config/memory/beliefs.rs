//! What each estimator holds per target: its beliefs, and the grid DBFs'
//! replay sums.

use estimation::dbf::DEFAULT_REPLAY_DEPTH;
use estimation::filter::REPLAY_SUMS_BYTES;
use protocol::model::EstimatorKind;

use super::*;

impl Estimator<'_> {
    /// One estimator's beliefs, all targets: bytes and what they are.
    pub(super) fn beliefs(&self, kind: EstimatorKind) -> (u64, String) {
        let (n, t, cells) = (self.n, self.targets, self.cells);
        let grid_belief = mul(&[cells, MASS]);
        let belief = match kind {
            EstimatorKind::LifoPf | EstimatorKind::FifoPf => grid_belief + mul(&[self.particles, PARTICLE]),
            _ => grid_belief,
        };
        let of = match kind {
            EstimatorKind::LifoPf | EstimatorKind::FifoPf => {
                format!("particle sets x ({} particles x 24 bytes + {} cells x 8 bytes)", count(self.particles), count(cells))
            }
            _ => format!("PDFs x {} cells x 8 bytes", count(cells)),
        };
        let name = kind.name();
        match kind {
            EstimatorKind::Lifo | EstimatorKind::LifoPf => {
                let still = t - self.moving;
                // The rerun copies one moving target's stored belief at a time.
                let copies = still + 2 * self.moving + u64::from(self.moving > 0);
                (
                    mul(&[copies, belief]),
                    format!("{name}: {} {of} (one per static target, stored and estimate per moving one, a rerun's copy)", count(copies)),
                )
            }
            EstimatorKind::Fifo | EstimatorKind::FifoPf => {
                // Stored, estimate, the step's running copy, and the cache
                // one over its depth while a time is pushed (never more
                // times than the run has).
                let cached = to_u64(DEFAULT_REPLAY_DEPTH + 1).min(u64::from(self.s.steps));
                let per_target = 3 + cached;
                (
                    mul(&[t, per_target, belief]),
                    format!("{name}: {} targets x {per_target} {of} (stored, estimate, the step's copy, {cached} cached times)", count(t)),
                )
            }
            EstimatorKind::Cbdf => {
                let per_target = 4 + 2 * n.saturating_sub(1);
                (
                    mul(&[t, per_target, belief]),
                    format!(
                        "{name}: {} targets x {per_target} {of} (own, sum, share, encoded, and each of {} peers' round message raw and decoded)",
                        count(t),
                        count(n.saturating_sub(1))
                    ),
                )
            }
        }
    }

    /// The pairs the DBF buffers hold, in bytes, and the bytes of one
    /// step's message (every DBF payload).
    /// Samples in an agent's publisher for `subscribers`
    /// (`transport::iox::Outbox`, sized from the run's transport limits).

    /// The per-time sums a grid LIFO or FIFO keeps for its replays of a
    /// moving target (estimation's `MapCache`): its bound plus the one sum
    /// it always holds, never more times than the run has.
    pub(super) fn replay_sums(&self, kind: EstimatorKind) -> Option<(u64, String)> {
        if !matches!(kind, EstimatorKind::Lifo | EstimatorKind::Fifo) || self.moving == 0 {
            return None;
        }
        let sum = mul(&[2, self.cells, MASS]);
        let held = (to_u64(REPLAY_SUMS_BYTES) + sum).min(mul(&[u64::from(self.s.steps) + 1, sum]));
        let what = format!("{}: {} moving targets x up to {} of replay sums", kind.name(), count(self.moving), bytes(held));
        Some((mul(&[self.moving, held]), what))
    }
}
