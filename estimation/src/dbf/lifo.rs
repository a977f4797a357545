//! The LIFO communication buffer (Algorithm 2, ALGORITHMS.md section 3): for every robot
//! at most one pair, the latest one known. Sending the whole buffer every
//! step costs O(N) pairs and still reaches every robot along shortest paths
//! (Proposition 1).

use protocol::agent_to_agent::Pair;
use protocol::AgentId;

pub use super::error::BufferError;

/// The CB of one robot in a swarm of `N`: slot `j` holds robot `j`'s latest
/// pair known here, if any.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LifoBuffer {
    slots: Vec<Option<Pair>>,
}

impl LifoBuffer {
    /// An empty buffer for `n` robots (Algorithm 2, step 1).
    pub fn new(n: usize) -> LifoBuffer {
        LifoBuffer { slots: vec![None; n] }
    }

    /// Number of robots the buffer has room for.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// Number of robots with an entry.
    pub fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.is_some()).count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn check(&self, agent: AgentId) -> Result<usize, BufferError> {
        let i = usize::from(agent);
        if i < self.slots.len() {
            Ok(i)
        } else {
            Err(BufferError { agent, n: self.slots.len() })
        }
    }

    /// Puts the robot's own pair of this step in its slot, replacing what
    /// was there (the observation step: the own pair is always the newest).
    pub fn set_own(&mut self, pair: Pair) -> Result<(), BufferError> {
        let i = self.check(pair.agent)?;
        self.slots[i] = Some(pair);
        Ok(())
    }

    /// Merges a received CB: per robot, the entry with the larger step wins;
    /// on a tie the entry already held stays. All or nothing: if any pair
    /// names an unknown robot, nothing is merged.
    pub fn merge(&mut self, pairs: &[Pair]) -> Result<(), BufferError> {
        for p in pairs {
            self.check(p.agent)?;
        }
        for p in pairs {
            let slot = &mut self.slots[usize::from(p.agent)];
            if slot.as_ref().is_none_or(|held| p.step > held.step) {
                *slot = Some(p.clone());
            }
        }
        Ok(())
    }

    /// The entry of robot `agent`, if any.
    pub fn get(&self, agent: AgentId) -> Option<&Pair> {
        self.slots.get(usize::from(agent)).and_then(Option::as_ref)
    }

    /// Entries in agent order.
    pub fn iter(&self) -> impl Iterator<Item = &Pair> {
        self.slots.iter().flatten()
    }

    /// The CB to send: every entry, sorted by agent, so two robots with the
    /// same knowledge send the same bytes.
    pub fn pairs(&self) -> Vec<Pair> {
        self.iter().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Pose;

    fn pair(agent: AgentId, step: u32) -> Pair {
        Pair { agent, step, pose: Pose::default(), readings: Vec::new() }
    }

    #[test]
    fn keeps_the_latest_pair_per_robot() {
        let mut b = LifoBuffer::new(3);
        assert!(b.is_empty());
        b.set_own(pair(0, 1)).expect("in range");
        b.merge(&[pair(1, 4), pair(2, 2)]).expect("in range");
        b.merge(&[pair(1, 3), pair(2, 5), pair(0, 0)]).expect("in range");
        assert_eq!(b.len(), 3);
        assert_eq!(b.get(0).map(|p| p.step), Some(1));
        assert_eq!(b.get(1).map(|p| p.step), Some(4));
        assert_eq!(b.get(2).map(|p| p.step), Some(5));
        let steps: Vec<_> = b.pairs().iter().map(|p| (p.agent, p.step)).collect();
        assert_eq!(steps, vec![(0, 1), (1, 4), (2, 5)]);
    }

    #[test]
    fn tie_keeps_the_held_entry() {
        let mut b = LifoBuffer::new(2);
        let mut held = pair(1, 3);
        held.pose.x = 1.0;
        b.merge(&[held.clone()]).expect("in range");
        b.merge(&[pair(1, 3)]).expect("in range");
        assert_eq!(b.get(1), Some(&held));
    }

    #[test]
    fn unknown_robot_rejects_the_whole_cb() {
        let mut b = LifoBuffer::new(2);
        assert_eq!(b.merge(&[pair(1, 2), pair(2, 1)]), Err(BufferError { agent: 2, n: 2 }));
        assert!(b.is_empty());
        assert!(b.set_own(pair(5, 1)).is_err());
    }
}
