//! An explicit per-step schedule of link sets: each entry holds from its
//! step until the next entry's.

use protocol::{AgentId, Step};
use serde::Serialize;

use super::LinkSet;

/// The links from step `from` on, until the next entry.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ScheduleEntry {
    pub from: Step,
    /// Directed links `[from, to]`.
    pub links: Vec<[AgentId; 2]>,
}

/// A schedule; serialises (inside [`super::Network`]) as
/// `"schedule": [{"from": 1, "links": [[0, 1], [1, 0]]}, ...]`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Schedule {
    /// Strictly ascending `from`; the config makes the first one step 1.
    pub schedule: Vec<ScheduleEntry>,
}

impl Schedule {
    /// The entry in force at `step`: the last whose `from <= step`. `None`
    /// before the first.
    pub fn entry_at(&self, step: Step) -> Option<&ScheduleEntry> {
        let after = self.schedule.partition_point(|e| e.from <= step);
        after.checked_sub(1).map(|i| &self.schedule[i])
    }

    /// The links up during `step` over `n` robots; none before the first
    /// entry.
    ///
    /// # Panics
    /// If an entry names a robot outside `0..n` (the config refuses that).
    pub fn links_at(&self, step: Step, n: usize) -> LinkSet {
        let mut l = LinkSet::new(n);
        for &[a, b] in self.entry_at(step).map_or(&[][..], |e| &e.links) {
            l.add(a, b);
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_entry_holds_until_the_next() {
        let s = Schedule {
            schedule: vec![
                ScheduleEntry { from: 1, links: vec![[0, 1], [1, 0]] },
                ScheduleEntry { from: 10, links: vec![[1, 2]] },
                ScheduleEntry { from: 12, links: vec![] },
            ],
        };
        assert!(s.links_at(0, 3).is_empty(), "nothing before the first entry");
        for k in 1..10 {
            assert_eq!(s.links_at(k, 3).edges(), vec![(0, 1), (1, 0)], "step {k}");
        }
        assert_eq!(s.links_at(10, 3).edges(), vec![(1, 2)]);
        assert_eq!(s.links_at(11, 3).edges(), vec![(1, 2)]);
        assert!(s.links_at(12, 3).is_empty());
        assert!(s.links_at(1000, 3).is_empty());
        assert_eq!(s.entry_at(11).map(|e| e.from), Some(10));
    }
}
