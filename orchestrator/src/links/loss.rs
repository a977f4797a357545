//! Random link loss: each directed link is down at a step with some
//! probability, decided by a counter-based draw named by `(seed, step,
//! from, to)` so the same run loses the same links wherever it is asked.

use protocol::{AgentId, Step};
use serde::Serialize;

use super::{draw, LinkSet};

/// Whether link `from -> to` is lost at `step` under loss probability `p`
/// drawn with `seed`. `p <= 0` never loses, `p >= 1` always does.
pub fn is_lost(seed: u64, p: f64, step: Step, from: AgentId, to: AgentId) -> bool {
    draw::unit(seed, &[u64::from(step), u64::from(from), u64::from(to)]) < p
}

/// Loss on every link of a network (`loss = p` in `[network]`).
/// Serialises as `{"p": 0.1, "seed": 123}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RandomLoss {
    /// In `[0, 1]`.
    pub p: f64,
    pub seed: u64,
}

impl RandomLoss {
    /// Takes down the links of `links` lost at `step`.
    pub fn apply(&self, links: &mut LinkSet, step: Step) {
        links.retain(|from, to| !is_lost(self.seed, self.p, step, from, to));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::links::topology;

    #[test]
    fn loss_rate_and_purity() {
        let loss = RandomLoss { p: 0.3, seed: 11 };
        let full = topology::complete(10);
        let mut kept = 0;
        for k in 1..=100 {
            let mut l = full.clone();
            loss.apply(&mut l, k);
            let mut again = full.clone();
            loss.apply(&mut again, k);
            assert_eq!(l, again, "same step, same links");
            kept += l.len();
        }
        // 9000 links, each kept with probability 0.7: sd ~ 43.
        assert!((6_080..=6_520).contains(&kept), "{kept}");
        let mut never = full.clone();
        RandomLoss { p: 0.0, seed: 11 }.apply(&mut never, 3);
        assert_eq!(never, full);
        let mut always = full;
        RandomLoss { p: 1.0, seed: 11 }.apply(&mut always, 3);
        assert!(always.is_empty());
    }

    #[test]
    fn each_direction_draws_alone() {
        let differs = (1..200).any(|k| is_lost(5, 0.5, k, 0, 1) != is_lost(5, 0.5, k, 1, 0));
        assert!(differs, "the two directions of a link are independent");
    }
}
