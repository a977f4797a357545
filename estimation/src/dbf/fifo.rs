//! The FIFO communication buffer (Algorithm 4, ALGORITHMS.md section 4): every pair known
//! here, of every robot and every time, until trimming or the window
//! removes it. Merging is set union, so a pair reaches every robot along
//! every time-respecting path, not only along the latest one as in LIFO.
//!
//! Pairs are filed by time first: everything the filter asks of the buffer
//! (the pairs of one time, whether a time is complete, removing all times up
//! to a bound) is about one time, and sending in time order makes two robots
//! with the same knowledge send the same bytes.

use std::collections::BTreeMap;

use protocol::agent_to_agent::Pair;
use protocol::{AgentId, Step};

use super::error::BufferError;

/// The pairs of one time, slot per robot.
#[derive(Debug, Clone, PartialEq)]
struct Slots {
    pairs: Vec<Option<Pair>>,
    /// Filled slots, so that completeness is O(1).
    held: usize,
}

/// The CB of one robot in a swarm of `N`: for each robot, a set of pairs
/// keyed by time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FifoBuffer {
    n: usize,
    times: BTreeMap<Step, Slots>,
    len: usize,
}

impl FifoBuffer {
    /// An empty buffer for `n` robots (Algorithm 4, initialisation).
    pub fn new(n: usize) -> FifoBuffer {
        FifoBuffer { n, times: BTreeMap::new(), len: 0 }
    }

    /// Number of robots the buffer has room for.
    pub fn capacity(&self) -> usize {
        self.n
    }

    /// Number of pairs held.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn check(&self, agent: AgentId) -> Result<usize, BufferError> {
        let j = usize::from(agent);
        if j < self.n {
            Ok(j)
        } else {
            Err(BufferError { agent, n: self.n })
        }
    }

    /// Files `pair` unless the buffer already holds a pair of that robot and
    /// time (the held one wins: a robot makes one pair per step, so two
    /// copies are the same pair). Returns whether it was new. Takes the pair
    /// by reference and clones only a new one: most of a received CB is
    /// usually held already.
    fn put(&mut self, pair: &Pair) -> bool {
        let n = self.n;
        let slots =
            self.times.entry(pair.step).or_insert_with(|| Slots { pairs: vec![None; n], held: 0 });
        let slot = &mut slots.pairs[usize::from(pair.agent)];
        if slot.is_some() {
            return false;
        }
        *slot = Some(pair.clone());
        slots.held += 1;
        self.len += 1;
        true
    }

    /// Adds the robot's own pair of this step (Algorithm 4, observation
    /// step). Returns whether it was new.
    pub fn insert_own(&mut self, pair: Pair) -> Result<bool, BufferError> {
        self.check(pair.agent)?;
        Ok(self.put(&pair))
    }

    /// Merges a received CB by set union; a pair already held wins. All or
    /// nothing: if any pair names an unknown robot, nothing is merged.
    /// Returns the times of the pairs that were new here, in the order
    /// they came, so the filter knows from which time its run changed.
    pub fn merge(&mut self, pairs: &[Pair]) -> Result<Vec<Step>, BufferError> {
        for p in pairs {
            self.check(p.agent)?;
        }
        Ok(pairs.iter().filter(|p| self.put(p)).map(|p| p.step).collect())
    }

    /// Whether the pair of `robot` at `time` is held.
    pub fn has(&self, robot: AgentId, time: Step) -> bool {
        self.get(robot, time).is_some()
    }

    pub fn get(&self, robot: AgentId, time: Step) -> Option<&Pair> {
        self.times.get(&time)?.pairs.get(usize::from(robot))?.as_ref()
    }

    /// The pairs of `time`, in agent order.
    pub fn at(&self, time: Step) -> impl Iterator<Item = &Pair> {
        self.times.get(&time).into_iter().flat_map(|s| s.pairs.iter().flatten())
    }

    /// How many robots' pairs of `time` are held.
    pub fn count_at(&self, time: Step) -> usize {
        self.times.get(&time).map_or(0, |s| s.held)
    }

    /// Whether every robot's pair of `time` is held.
    pub fn complete(&self, time: Step) -> bool {
        self.count_at(time) == self.n
    }

    /// The oldest time with a pair held.
    pub fn oldest(&self) -> Option<Step> {
        self.times.keys().next().copied()
    }

    /// Every pair, by time, then agent.
    pub fn iter(&self) -> impl Iterator<Item = &Pair> {
        self.times.values().flat_map(|s| s.pairs.iter().flatten())
    }

    /// The CB to send: every pair, by time, then agent.
    pub fn pairs(&self) -> Vec<Pair> {
        self.iter().cloned().collect()
    }

    /// Removes every pair of a time at or before `time` (trimming, the
    /// window). Returns how many pairs went.
    pub fn remove_through(&mut self, time: Step) -> usize {
        let Some(after) = time.checked_add(1) else {
            let removed = self.len;
            self.times.clear();
            self.len = 0;
            return removed;
        };
        let kept = self.times.split_off(&after);
        let removed: usize = self.times.values().map(|s| s.held).sum();
        self.times = kept;
        self.len -= removed;
        removed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::Pose;

    fn pair(agent: AgentId, step: Step) -> Pair {
        Pair { agent, step, pose: Pose::default(), readings: Vec::new() }
    }

    fn keys(b: &FifoBuffer) -> Vec<(Step, AgentId)> {
        b.pairs().iter().map(|p| (p.step, p.agent)).collect()
    }

    #[test]
    fn merge_is_set_union_in_time_then_agent_order() {
        let mut b = FifoBuffer::new(3);
        assert!(b.is_empty());
        assert_eq!(b.insert_own(pair(1, 4)), Ok(true));
        let new = b.merge(&[pair(2, 1), pair(0, 4), pair(1, 4), pair(0, 1)]).expect("in range");
        assert_eq!(new, vec![1, 4, 1], "the own pair of step 4 was held already");
        assert_eq!(b.merge(&[pair(2, 1)]), Ok(vec![]));
        assert_eq!(b.len(), 4);
        assert_eq!(keys(&b), vec![(1, 0), (1, 2), (4, 0), (4, 1)]);
        assert!(b.has(2, 1) && !b.has(1, 1));
        assert_eq!(b.at(4).map(|p| p.agent).collect::<Vec<_>>(), vec![0, 1]);
        assert_eq!(b.oldest(), Some(1));
    }

    #[test]
    fn held_pair_wins() {
        let mut b = FifoBuffer::new(2);
        let mut held = pair(1, 3);
        held.pose.x = 1.0;
        b.merge(&[held.clone()]).expect("in range");
        b.merge(&[pair(1, 3)]).expect("in range");
        assert_eq!(b.get(1, 3), Some(&held));
    }

    #[test]
    fn completeness_counts_every_robot() {
        let mut b = FifoBuffer::new(2);
        b.merge(&[pair(0, 2), pair(1, 3)]).expect("in range");
        assert!(!b.complete(2) && !b.complete(1));
        b.merge(&[pair(1, 2)]).expect("in range");
        assert!(b.complete(2));
        assert_eq!(b.count_at(3), 1);
        assert_eq!(b.count_at(9), 0);
    }

    #[test]
    fn removes_whole_times_up_to_a_bound() {
        let mut b = FifoBuffer::new(2);
        b.merge(&[pair(0, 1), pair(1, 1), pair(0, 2), pair(1, 5)]).expect("in range");
        assert_eq!(b.remove_through(0), 0);
        assert_eq!(b.remove_through(2), 3);
        assert_eq!(keys(&b), vec![(5, 1)]);
        assert_eq!(b.len(), 1);
        assert_eq!(b.remove_through(Step::MAX), 1);
        assert!(b.is_empty() && b.oldest().is_none());
    }

    #[test]
    fn unknown_robot_rejects_the_whole_cb() {
        let mut b = FifoBuffer::new(2);
        assert_eq!(b.merge(&[pair(1, 2), pair(2, 1)]), Err(BufferError { agent: 2, n: 2 }));
        assert!(b.is_empty());
        assert!(b.insert_own(pair(5, 1)).is_err());
    }
}
