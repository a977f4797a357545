//! Who can talk to whom: the directed link set of one step ([`LinkSet`]),
//! the fixed graphs a scenario can name ([`topology`]), time-varying ones
//! ([`switching`], [`schedule`], random [`loss`]), the scenario's
//! [`Network`], which gives the base link set of every step, what live and
//! scheduled actions do on top of it ([`control`]), and the check that a
//! recorded sequence is frequently jointly strongly connected ([`fjsc`]).
//!
//! Links are directed because the filters are written for directed graphs
//! (dissertation section 3.4, ALGORITHMS.md section 4); an undirected link is two directed ones, and
//! `topology.csv` lists it as two rows.

pub mod control;
pub(crate) mod draw;
pub mod fjsc;
pub mod loss;
mod network;
pub mod schedule;
pub mod switching;
pub mod topology;

use std::collections::{BTreeSet, VecDeque};

use protocol::AgentId;

pub use network::{Network, Topology};

/// The directed links that are up during one step, over robots
/// `0..n`. A link `from -> to` means a message `from` sends at the end of
/// this step reaches `to` at the next one.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LinkSet {
    /// `out[i]`: the robots `i` reaches. Sets keep neighbour lists sorted
    /// and duplicate-free, so ticks and `topology.csv` are deterministic.
    out: Vec<BTreeSet<AgentId>>,
    /// `inn[i]`: the robots that reach `i`; the mirror of `out`, kept so
    /// that in-neighbour queries (every tick's `links_in`) are not O(n^2).
    inn: Vec<BTreeSet<AgentId>>,
}

impl LinkSet {
    /// No links between `n` robots.
    ///
    /// # Panics
    /// If `n` does not fit the agent id space (`n > u16::MAX`; the last id
    /// is reserved for the orchestrator).
    pub fn new(n: usize) -> Self {
        assert!(n <= usize::from(u16::MAX), "{n} robots do not fit in agent ids");
        Self { out: vec![BTreeSet::new(); n], inn: vec![BTreeSet::new(); n] }
    }

    /// The number of robots (nodes), linked or not.
    pub fn n(&self) -> usize {
        self.out.len()
    }

    /// Puts up `from -> to`; returns whether it was down before.
    ///
    /// # Panics
    /// If either id is not a robot of this set, or `from == to` (a robot
    /// always knows its own measurements; a self-link means nothing).
    pub fn add(&mut self, from: AgentId, to: AgentId) -> bool {
        self.check(from, to);
        self.inn[usize::from(to)].insert(from);
        self.out[usize::from(from)].insert(to)
    }

    /// Puts up `a -> b` and `b -> a`.
    ///
    /// # Panics
    /// As [`LinkSet::add`].
    pub fn add_undirected(&mut self, a: AgentId, b: AgentId) {
        self.add(a, b);
        self.add(b, a);
    }

    /// Takes down `from -> to`; returns whether it was up. Ids outside the
    /// set are links that were never up.
    pub fn remove(&mut self, from: AgentId, to: AgentId) -> bool {
        if !self.is_up(from, to) {
            return false;
        }
        self.inn[usize::from(to)].remove(&from);
        self.out[usize::from(from)].remove(&to)
    }

    /// Takes down both directions between `a` and `b`.
    pub fn remove_undirected(&mut self, a: AgentId, b: AgentId) {
        self.remove(a, b);
        self.remove(b, a);
    }

    /// Keeps only the links for which `keep(from, to)` holds (for faults:
    /// a partition, an isolated robot, random loss).
    pub fn retain(&mut self, mut keep: impl FnMut(AgentId, AgentId) -> bool) {
        for (from, to) in self.edges() {
            if !keep(from, to) {
                self.remove(from, to);
            }
        }
    }

    /// Whether `from -> to` is up; false for ids outside the set.
    pub fn is_up(&self, from: AgentId, to: AgentId) -> bool {
        self.out.get(usize::from(from)).is_some_and(|s| s.contains(&to))
    }

    /// The robots whose messages reach `i`, ascending. Empty for an id
    /// outside the set.
    pub fn in_neighbours(&self, i: AgentId) -> Vec<AgentId> {
        self.inn.get(usize::from(i)).map(|s| s.iter().copied().collect()).unwrap_or_default()
    }

    /// The robots `i`'s messages reach, ascending. Empty for an id outside
    /// the set.
    pub fn out_neighbours(&self, i: AgentId) -> Vec<AgentId> {
        self.out.get(usize::from(i)).map(|s| s.iter().copied().collect()).unwrap_or_default()
    }

    /// Every link that is up, sorted by `(from, to)`: the rows of
    /// `topology.csv` for one step.
    pub fn edges(&self) -> Vec<(AgentId, AgentId)> {
        self.out
            .iter()
            .enumerate()
            .flat_map(|(from, tos)| tos.iter().map(move |&to| (to_id(from), to)))
            .collect()
    }

    /// The number of directed links that are up.
    pub fn len(&self) -> usize {
        self.out.iter().map(BTreeSet::len).sum()
    }

    /// Whether no link is up.
    pub fn is_empty(&self) -> bool {
        self.out.iter().all(BTreeSet::is_empty)
    }

    /// Whether every link is matched by its reverse (the graph is
    /// undirected).
    pub fn is_symmetric(&self) -> bool {
        self.edges().into_iter().all(|(from, to)| self.is_up(to, from))
    }

    /// Hops along links (in their direction) from `from` to every robot:
    /// `d[j]` is the number of steps a message of `from` needs to reach
    /// `j` if the links stay as they are; `Some(0)` for `from` itself, `None`
    /// for robots it never reaches. All `None` if `from` is not in the set.
    pub fn hop_distances(&self, from: AgentId) -> Vec<Option<u32>> {
        bfs(&self.out, from)
    }

    /// Whether every robot reaches every other one along directed links.
    /// True for zero or one robot.
    pub fn is_strongly_connected(&self) -> bool {
        if self.n() <= 1 {
            return true;
        }
        // Strongly connected iff robot 0 reaches everyone and everyone
        // reaches robot 0 (a search on the reversed graph).
        let all = |d: Vec<Option<u32>>| d.iter().all(Option::is_some);
        all(bfs(&self.out, 0)) && all(bfs(&self.inn, 0))
    }

    fn check(&self, from: AgentId, to: AgentId) {
        let n = self.n();
        assert!(
            usize::from(from) < n && usize::from(to) < n,
            "link {from} -> {to} outside robots 0..{n}"
        );
        assert_ne!(from, to, "self-link at robot {from}");
    }
}

/// Breadth-first hop counts over an adjacency list.
fn bfs(adjacency: &[BTreeSet<AgentId>], from: AgentId) -> Vec<Option<u32>> {
    let mut dist = vec![None; adjacency.len()];
    let Some(start) = dist.get_mut(usize::from(from)) else {
        return dist;
    };
    *start = Some(0);
    let mut queue = VecDeque::from([(from, 0u32)]);
    while let Some((node, d)) = queue.pop_front() {
        for &next in &adjacency[usize::from(node)] {
            let slot = &mut dist[usize::from(next)];
            if slot.is_none() {
                *slot = Some(d + 1);
                queue.push_back((next, d + 1));
            }
        }
    }
    dist
}

/// An index known to be below `LinkSet::n`, which `new` bounds by
/// `u16::MAX`.
fn to_id(i: usize) -> AgentId {
    AgentId::try_from(i).expect("LinkSet::new bounds n by u16::MAX")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_remove_and_queries() {
        let mut l = LinkSet::new(4);
        assert!(l.is_empty());
        assert!(l.add(0, 1));
        assert!(!l.add(0, 1), "second add of the same link is a no-op");
        l.add_undirected(2, 3);
        l.add(3, 1);
        assert_eq!(l.len(), 4);
        assert!(l.is_up(0, 1) && !l.is_up(1, 0));
        assert_eq!(l.in_neighbours(1), vec![0, 3]);
        assert_eq!(l.out_neighbours(3), vec![1, 2]);
        assert_eq!(l.edges(), vec![(0, 1), (2, 3), (3, 1), (3, 2)]);
        assert!(!l.is_symmetric());
        assert!(l.remove(3, 1));
        assert!(!l.remove(3, 1));
        assert!(!l.remove(9, 1), "ids outside the set are never up");
        assert_eq!(l.in_neighbours(1), vec![0]);
        l.remove_undirected(2, 3);
        assert_eq!(l.edges(), vec![(0, 1)]);
        assert!(!l.is_up(7, 0));
        assert!(l.in_neighbours(7).is_empty());
    }

    #[test]
    fn retain_filters_links() {
        let mut l = topology::complete(4);
        l.retain(|from, to| from < 2 && to < 2);
        assert_eq!(l.edges(), vec![(0, 1), (1, 0)]);
        assert_eq!(l.in_neighbours(2), Vec::<AgentId>::new());
    }

    #[test]
    #[should_panic(expected = "outside robots")]
    fn add_out_of_range_panics() {
        LinkSet::new(2).add(0, 2);
    }

    #[test]
    #[should_panic(expected = "self-link")]
    fn self_link_panics() {
        LinkSet::new(2).add(1, 1);
    }

    #[test]
    fn hop_distances_follow_direction() {
        // 0 -> 1 -> 2, and 3 isolated.
        let mut l = LinkSet::new(4);
        l.add(0, 1);
        l.add(1, 2);
        assert_eq!(l.hop_distances(0), vec![Some(0), Some(1), Some(2), None]);
        assert_eq!(l.hop_distances(2), vec![None, None, Some(0), None]);
        assert_eq!(l.hop_distances(9), vec![None; 4]);
    }

    #[test]
    fn strong_connectivity() {
        assert!(LinkSet::new(0).is_strongly_connected());
        assert!(LinkSet::new(1).is_strongly_connected());
        assert!(!LinkSet::new(2).is_strongly_connected());
        // A directed cycle is strongly connected; a directed path is not.
        let mut l = LinkSet::new(3);
        l.add(0, 1);
        l.add(1, 2);
        assert!(!l.is_strongly_connected());
        l.add(2, 0);
        assert!(l.is_strongly_connected());
    }
}
