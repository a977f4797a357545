//! The agent's random stream: a pure function of the run seed and the agent
//! id, so that a run replays exactly and no two agents draw the same noise.

use rand::rngs::StdRng;
use rand::SeedableRng;

/// SplitMix64's output function: a bijection that scatters nearby inputs
/// (seed 1 vs 2, agent 3 vs 4) to unrelated 64-bit words.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The deterministic RNG of agent `agent` in the run seeded with `seed`.
///
/// The agent id is mixed before it meets the seed, so `(seed, agent)` and
/// `(seed ^ 1, agent ^ 1)` do not collide the way a plain XOR would.
pub fn agent_rng(seed: u64, agent: u16) -> StdRng {
    let stream = splitmix64(u64::from(agent).wrapping_add(0xA5A5_0000_0000_0001));
    StdRng::seed_from_u64(splitmix64(seed ^ stream))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn first_words(seed: u64, agent: u16) -> Vec<u64> {
        let mut r = agent_rng(seed, agent);
        (0..4).map(|_| r.random::<u64>()).collect()
    }

    #[test]
    fn same_inputs_same_stream() {
        assert_eq!(first_words(42, 3), first_words(42, 3));
    }

    #[test]
    fn different_agents_and_seeds_differ() {
        let mut seen = std::collections::HashSet::new();
        for seed in 0..8 {
            for agent in 0..16 {
                assert!(seen.insert(first_words(seed, agent)), "collision at {seed}, {agent}");
            }
        }
    }
}
