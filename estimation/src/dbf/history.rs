//! The pairs a moving-target filter keeps beyond its stored PDF (Algorithm
//! 3): for each time after the stored time, the pair of each robot that has
//! arrived. The stored PDF has fused everything up to the stored time, so
//! nothing older is kept, and nothing is ever fused into it twice.

use std::collections::VecDeque;

use protocol::Step;

use super::intake::Fusable;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct History {
    n: usize,
    /// The time of the stored PDF (0 = the prior, before step 1).
    stored_time: Step,
    /// `times[0]` holds the pairs of `stored_time + 1`, slot per robot.
    times: VecDeque<Vec<Option<Fusable>>>,
}

impl History {
    pub(crate) fn new(n: usize) -> History {
        History { n, stored_time: 0, times: VecDeque::new() }
    }

    pub(crate) fn stored_time(&self) -> Step {
        self.stored_time
    }

    /// Keeps `f` for its time. Returns false, keeping nothing, when that
    /// time is already in the stored PDF (the pair came too late) or the
    /// robot's pair of that time is already held.
    pub(crate) fn insert(&mut self, f: Fusable) -> bool {
        if f.step <= self.stored_time || usize::from(f.agent) >= self.n {
            return false;
        }
        let index = (f.step - self.stored_time - 1) as usize;
        while self.times.len() <= index {
            self.times.push_back(vec![None; self.n]);
        }
        let slot = &mut self.times[index][usize::from(f.agent)];
        if slot.is_some() {
            return false;
        }
        *slot = Some(f);
        true
    }

    /// Whether every robot's pair of `stored_time + 1` is here.
    pub(crate) fn next_complete(&self) -> bool {
        self.times.front().is_some_and(|slots| slots.iter().all(Option::is_some))
    }

    /// Moves the stored time on by one and hands over the pairs of the new
    /// stored time (possibly not all robots', when the advance is forced).
    pub(crate) fn pop_next(&mut self) -> Vec<Fusable> {
        self.stored_time += 1;
        self.times
            .pop_front()
            .map(|slots| slots.into_iter().flatten().collect())
            .unwrap_or_default()
    }

    /// The pairs held for time `t` (none for a time at or before the stored
    /// time, or not yet heard of).
    pub(crate) fn at(&self, t: Step) -> impl Iterator<Item = &Fusable> {
        let slots = t.checked_sub(self.stored_time + 1).and_then(|i| self.times.get(i as usize));
        slots.into_iter().flatten().flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::agent_to_agent::Pair;
    use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
    use protocol::{AgentId, Pose};

    fn fusable(agent: AgentId, step: Step) -> Fusable {
        let spec = SensorSpec {
            model: SensorModel::Range { sigma: 1.0 },
            domain: SensorDomain::default(),
        };
        let pair = Pair { agent, step, pose: Pose::default(), readings: Vec::new() };
        Fusable::from_pair(&pair, &spec, 1).0
    }

    #[test]
    fn advances_only_over_what_it_holds() {
        let mut h = History::new(2);
        assert!(!h.next_complete());
        assert!(h.insert(fusable(0, 1)));
        assert!(h.insert(fusable(0, 2)));
        assert!(!h.insert(fusable(0, 2)), "one pair per robot and time");
        assert!(!h.next_complete());
        assert!(h.insert(fusable(1, 1)));
        assert!(h.next_complete());
        assert_eq!(h.at(1).count(), 2);
        assert_eq!(h.pop_next().len(), 2);
        assert_eq!(h.stored_time(), 1);
        assert!(!h.insert(fusable(1, 1)), "time 1 is in the stored PDF");
        assert_eq!(h.at(1).count(), 0);
        assert_eq!(h.at(2).count(), 1);
        // A forced advance over a time with missing pairs.
        assert_eq!(h.pop_next().len(), 1);
        assert_eq!(h.pop_next().len(), 0);
        assert_eq!(h.stored_time(), 3);
    }
}
