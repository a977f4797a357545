//! Switching networks: a random sequence over a set of graphs, each held
//! for `dwell` steps (dissertation section 3.4.6, Fig. 3.12). The graph of
//! a step is a pure function of `(seed, step)`, so the clock, a replay and a
//! test all see the same sequence without keeping any state.

use protocol::{AgentId, Step};
use serde::Serialize;

use super::{draw, LinkSet};

/// A graph as a list of directed links `[from, to]`.
pub type Graph = Vec<[AgentId; 2]>;

/// The named graph sets a config can ask for (`graphs = "fig3.12"`), with
/// the team size each is drawn for.
pub const PRESETS: [(&str, usize); 1] = [("fig3.12", 6)];

/// How the graph of each block of `dwell` steps is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Rounds of every graph once, each round in a fresh random order.
    /// Every graph recurs within two rounds, so if their union is strongly
    /// connected the sequence is frequently jointly strongly connected with
    /// `T_u <= (2m - 1) * dwell` for `m` graphs (see
    /// [`Switching::guaranteed_interval`]). The default: Fig. 3.12's
    /// sequence is random and yet jointly strongly connected throughout.
    Shuffled,
    /// Each block's graph drawn uniformly and independently: a graph can be
    /// missing for any number of blocks, so no interval bound is promised.
    Random,
    /// `0, 1, ..., m-1, 0, 1, ...`: no randomness (for tests and demos).
    Cycle,
}

impl Order {
    pub const NAMES: [&'static str; 3] = ["shuffled", "random", "cycle"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "shuffled" => Some(Order::Shuffled),
            "random" => Some(Order::Random),
            "cycle" => Some(Order::Cycle),
            _ => None,
        }
    }
}

/// A network that switches between `graphs`.
///
/// Serialises (inside [`super::Network`]) as `"preset"` (if the graphs came
/// from one), `"graphs"` (directed links), `"dwell"`, `"order"`, `"seed"`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Switching {
    /// The preset the graphs came from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// At least one; links are directed and name robots of the team.
    pub graphs: Vec<Graph>,
    /// Steps each chosen graph is held for, at least 1.
    pub dwell: u32,
    pub order: Order,
    /// The sequence's own seed (the config's, or one derived from the run
    /// seed).
    pub seed: u64,
}

impl Switching {
    /// Which of `graphs` is up during `step`. Steps are 1-based; step 0 is
    /// taken as step 1.
    pub fn graph_index(&self, step: Step) -> usize {
        let m = self.graphs.len();
        let block = u64::from(step.saturating_sub(1) / self.dwell.max(1));
        let m64 = u64::try_from(m).expect("usize fits u64");
        let (round, pos) = (block / m64, to_usize(block % m64));
        match self.order {
            Order::Cycle => pos,
            Order::Random => draw::index(self.seed, &[block], m),
            Order::Shuffled => {
                // Fisher-Yates over 0..m with draws named by (round, slot):
                // the permutation of a round is the same whenever asked.
                let mut perm: Vec<usize> = (0..m).collect();
                for i in (1..m).rev() {
                    let j = draw::index(self.seed, &[round, to_u64(i)], i + 1);
                    perm.swap(i, j);
                }
                perm[pos]
            }
        }
    }

    /// The links up during `step` over `n` robots.
    ///
    /// # Panics
    /// If a graph names a robot outside `0..n` (the config refuses that).
    pub fn links_at(&self, step: Step, n: usize) -> LinkSet {
        let mut l = LinkSet::new(n);
        for &[a, b] in &self.graphs[self.graph_index(step)] {
            l.add(a, b);
        }
        l
    }

    /// The union of every graph over `n` robots (Fig. 3.12e).
    pub fn union(&self, n: usize) -> LinkSet {
        let mut l = LinkSet::new(n);
        for &[a, b] in self.graphs.iter().flatten() {
            l.add(a, b);
        }
        l
    }

    /// An interval bound `T` the construction guarantees: every `T`
    /// consecutive steps see every graph, so if their union over `n` robots
    /// is strongly connected the sequence is frequently jointly strongly
    /// connected with `T_u <= T` (see [`super::fjsc`]). `None` for
    /// [`Order::Random`] or a union that is not strongly connected.
    pub fn guaranteed_interval(&self, n: usize) -> Option<u64> {
        if !self.union(n).is_strongly_connected() {
            return None;
        }
        let (m, d) = (to_u64(self.graphs.len()), u64::from(self.dwell.max(1)));
        match self.order {
            // A window of m*d steps covers m consecutive blocks, or parts
            // of m+1 whose two ends are the same graph.
            Order::Cycle => Some(m * d),
            // A round boundary falls within any m*d - 1 steps, and the round
            // after it takes m*d more.
            Order::Shuffled => Some(2 * m * d - 1),
            Order::Random => None,
        }
    }
}

/// The graphs of a preset, or `None` for an unknown name.
pub fn preset(name: &str) -> Option<Vec<Graph>> {
    match name {
        "fig3.12" => Some(fig3_12()),
        _ => None,
    }
}

/// Four sparse topologies of six robots in the spirit of Fig. 3.12(a)-(d)
/// (the figure's own drawings are not in the text we have):
///
/// ```text
/// (a) 0 <-> 1, 2 <-> 3        (b) 1 <-> 2, 4 <-> 5
/// (c) 3 -> 4, 0 -> 2          (d) 5 -> 0, 4 -> 1
/// ```
///
/// None is connected, even weakly; their union is strongly connected
/// (0-1-2-3 -> 4-5 -> 0), and it stops being so without any one of them:
/// only (c) leads from {0..3} to {4, 5}, only (d) back, only (a) into 3 and
/// only (b) into 5. So a sequence is jointly strongly connected exactly over
/// the intervals in which all four types appear (Fig. 3.12e).
pub fn fig3_12() -> Vec<Graph> {
    vec![
        vec![[0, 1], [1, 0], [2, 3], [3, 2]],
        vec![[1, 2], [2, 1], [4, 5], [5, 4]],
        vec![[3, 4], [0, 2]],
        vec![[5, 0], [4, 1]],
    ]
}

fn to_usize(v: u64) -> usize {
    usize::try_from(v).expect("below the number of graphs, a usize")
}

fn to_u64(v: usize) -> u64 {
    u64::try_from(v).expect("usize fits u64")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig(order: Order, dwell: u32, seed: u64) -> Switching {
        Switching { preset: Some("fig3.12".into()), graphs: fig3_12(), dwell, order, seed }
    }

    fn graph(links: &[[AgentId; 2]]) -> LinkSet {
        let mut l = LinkSet::new(6);
        for &[a, b] in links {
            l.add(a, b);
        }
        l
    }

    /// Weakly connected: connected once every link is taken both ways.
    fn weakly_connected(l: &LinkSet) -> bool {
        let mut u = l.clone();
        for (a, b) in l.edges() {
            u.add(b, a);
        }
        u.is_strongly_connected()
    }

    #[test]
    fn fig3_12_graphs_need_each_other() {
        let graphs = fig3_12();
        let s = fig(Order::Cycle, 1, 0);
        assert!(s.union(6).is_strongly_connected());
        for (i, g) in graphs.iter().enumerate() {
            assert!(!weakly_connected(&graph(g)), "graph {i} alone is connected");
            let rest: Graph = graphs
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .flat_map(|(_, g)| g.clone())
                .collect();
            assert!(!graph(&rest).is_strongly_connected(), "the union without graph {i} suffices");
        }
    }

    #[test]
    fn sequence_is_pure_and_holds_for_dwell() {
        let s = fig(Order::Shuffled, 3, 42);
        let seq: Vec<usize> = (1..=60).map(|k| s.graph_index(k)).collect();
        let again: Vec<usize> = (1..=60).rev().map(|k| s.graph_index(k)).collect();
        assert_eq!(seq, again.into_iter().rev().collect::<Vec<_>>(), "asked in any order");
        for block in seq.chunks(3) {
            assert!(block.iter().all(|&g| g == block[0]), "{seq:?}");
        }
        assert_eq!(s.graph_index(0), s.graph_index(1));
        assert_ne!(
            seq,
            (1..=60).map(|k| fig(Order::Shuffled, 3, 43).graph_index(k)).collect::<Vec<_>>()
        );
        assert_eq!(s.links_at(5, 6), graph(&fig3_12()[seq[4]]));
    }

    #[test]
    fn shuffled_rounds_hold_every_graph() {
        let s = fig(Order::Shuffled, 1, 9);
        for round in 0..50 {
            let mut seen: Vec<usize> = (1..=4).map(|i| s.graph_index(round * 4 + i)).collect();
            seen.sort_unstable();
            assert_eq!(seen, vec![0, 1, 2, 3], "round {round}");
        }
        assert_eq!(s.guaranteed_interval(6), Some(7));
        assert_eq!(fig(Order::Shuffled, 2, 9).guaranteed_interval(6), Some(15));
    }

    #[test]
    fn cycle_and_random() {
        let c = fig(Order::Cycle, 2, 0);
        let seq: Vec<usize> = (1..=10).map(|k| c.graph_index(k)).collect();
        assert_eq!(seq, vec![0, 0, 1, 1, 2, 2, 3, 3, 0, 0]);
        assert_eq!(c.guaranteed_interval(6), Some(8));
        let r = fig(Order::Random, 1, 5);
        assert_eq!(r.guaranteed_interval(6), None);
        let mut counts = [0; 4];
        for k in 1..=4000 {
            counts[r.graph_index(k)] += 1;
        }
        assert!(counts.iter().all(|&c| (850..=1150).contains(&c)), "{counts:?}");
    }

    #[test]
    fn a_disconnected_union_guarantees_nothing() {
        let s = Switching {
            preset: None,
            graphs: vec![vec![[0, 1]], vec![[1, 0]]],
            dwell: 1,
            order: Order::Cycle,
            seed: 0,
        };
        assert_eq!(s.guaranteed_interval(2), Some(2));
        assert_eq!(s.guaranteed_interval(3), None, "robot 2 never hears anyone");
    }

    #[test]
    fn presets_are_named() {
        for (name, n) in PRESETS {
            let graphs = preset(name).unwrap();
            assert!(graphs.iter().flatten().all(|l| l.iter().all(|&r| usize::from(r) < n)));
        }
        assert!(preset("fig9").is_none());
        assert_eq!(Order::from_name("cycle"), Some(Order::Cycle));
        assert!(Order::NAMES.iter().all(|n| Order::from_name(n).is_some()));
    }
}
