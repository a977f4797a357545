//! The particle filter's random numbers: a pure function of the run seed,
//! the robot, the estimator, the target, the time and the phase of the
//! step, never of the wall clock or of how often a time was recomputed.
//!
//! Why one fresh generator per (target, time, phase) rather than one stream
//! consumed step by step: FIFO recomputes the times after its stored belief
//! whenever a late pair arrives, and may or may not reuse a cached belief
//! (its replay cache, chain.rs). A time's draws must therefore not depend on
//! how many draws came before it in this process, or a cached and a
//! recomputed run would differ, and so would a trimmed and an untrimmed one
//! (Theorem 3). Recomputing a time with more pairs reuses its noise (common
//! random numbers), which also keeps replays from jittering the estimate.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use protocol::{AgentId, Step, TargetId};

use crate::sensor::agent_rng;

/// Which draw of a time a generator is for: each gets its own stream, so
/// that, say, whether prediction resampled does not shift the update's
/// noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Phase {
    /// Sampling the prior (time 0).
    Prior = 0,
    /// The motion noise of `x + drift + N(0, sigma^2 I)`.
    Predict = 1,
    /// Resampling after prediction dropped particles that left the field.
    PredictResample = 2,
    /// Resampling after an update.
    UpdateResample = 3,
}

/// The key of one robot's particle-filter estimator: the first word of the
/// agent stream of `(seed ^ stream, agent)`.
///
/// `stream` tells the estimators of one robot apart (LIFO-PF and FIFO-PF
/// must not share noise). It is a 64-bit constant with no structure, so the
/// key of run seed `s` is the sensor stream of run seed `s ^ stream` only:
/// run seeds are small integers in configs, and never meet it.
pub(crate) fn stream_key(seed: u64, agent: AgentId, stream: u64) -> u64 {
    agent_rng(seed ^ stream, agent).random::<u64>()
}

/// The generator of `phase` at `time` for `target`. The 32-byte ChaCha key
/// is the tuple itself, laid out without overlap, so distinct tuples get
/// independent streams.
pub(super) fn step_rng(key: u64, target: TargetId, time: Step, phase: Phase) -> StdRng {
    let mut seed = [0u8; 32];
    seed[..8].copy_from_slice(&key.to_le_bytes());
    seed[8..12].copy_from_slice(&time.to_le_bytes());
    seed[12..14].copy_from_slice(&target.to_le_bytes());
    seed[14] = phase as u8;
    StdRng::from_seed(seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(mut r: StdRng) -> Vec<u64> {
        (0..4).map(|_| r.random::<u64>()).collect()
    }

    #[test]
    fn same_tuple_same_stream_and_every_field_matters() {
        let base = words(step_rng(7, 1, 5, Phase::Predict));
        assert_eq!(base, words(step_rng(7, 1, 5, Phase::Predict)));
        for other in [
            step_rng(8, 1, 5, Phase::Predict),
            step_rng(7, 2, 5, Phase::Predict),
            step_rng(7, 1, 6, Phase::Predict),
            step_rng(7, 1, 5, Phase::UpdateResample),
        ] {
            assert_ne!(words(other), base);
        }
        assert_eq!(stream_key(3, 2, 11), stream_key(3, 2, 11));
        assert_ne!(stream_key(3, 2, 11), stream_key(3, 2, 12));
        assert_ne!(stream_key(3, 2, 11), stream_key(3, 1, 11));
    }
}
