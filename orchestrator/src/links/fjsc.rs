//! Is a recorded sequence of link sets frequently jointly strongly
//! connected, and how quickly does it spread a measurement?
//!
//! The dissertation (section 3.4.1, Definition 1) calls `G_1, G_2, ...`
//! frequently jointly strongly connected when the steps can be cut into
//! contiguous, non-empty intervals of bounded length whose unions are each
//! strongly connected; Theorem 2 then bounds the time any robot's pair
//! needs to reach any other by `N T_u`, `T_u` the longest interval. On a
//! finite record `G_1..G_K` we use the sliding form, which needs no choice
//! of cut:
//!
//! > `T_u` is the smallest `T` such that for every start `s` with
//! > `s + T - 1 <= K`, the union `G_s ∪ ... ∪ G_{s+T-1}` is strongly
//! > connected. If no `T <= K` works (the union of the whole record is not
//! > strongly connected), the record is not FJSC.
//!
//! The two agree up to a factor of two: cutting the record into blocks of
//! `T_u` steps gives Definition 1 with bound `T_u`; conversely intervals of
//! length at most `L` put a whole interval inside every window of `2L - 1`
//! steps, so `T_u <= 2L - 1`. With the sliding form a set of reached robots
//! gains a new member in every window of `T_u` steps, so a pair reaches
//! everyone within `(N - 1) T_u <= N T_u` steps of being made, provided the
//! windows fit in the record ([`dissemination_bound`], [`availability`]).
//!
//! Whether a union of `T` steps is strongly connected is monotone in `T`
//! (a longer window contains a shorter one), so `T_u` is found by a binary
//! search over `T`, each probe a sliding window with per-link counts:
//! `O(K (E + N) log K)` for `K` steps of at most `E` links.

use std::collections::HashMap;

use protocol::{AgentId, Step};

use super::LinkSet;

/// `T_u` of `seq` (`seq[0]` is the link set of step 1), or `None` if the
/// sequence is not frequently jointly strongly connected (including an
/// empty one). A sequence of strongly connected graphs (any sequence over
/// one robot) has `T_u = 1`.
///
/// # Panics
/// If the link sets are not all over the same number of robots.
pub fn interval_bound(seq: &[LinkSet]) -> Option<usize> {
    let k = seq.len();
    let n = seq.first()?.n();
    assert!(seq.iter().all(|l| l.n() == n), "link sets over different teams");
    if !every_window_connected(seq, k) {
        return None;
    }
    // Invariant: windows of `hi` steps are all connected; of `lo`, not all
    // (0 stands for "not all" by convention).
    let (mut lo, mut hi) = (0, k);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if every_window_connected(seq, mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Whether `seq` is frequently jointly strongly connected (in the sliding
/// sense of this module).
pub fn is_fjsc(seq: &[LinkSet]) -> bool {
    interval_bound(seq).is_some()
}

/// Theorem 2's bound `N T_u` on the steps a robot's pair needs to reach
/// every other robot, or `None` if the sequence is not FJSC.
pub fn dissemination_bound(seq: &[LinkSet]) -> Option<usize> {
    interval_bound(seq).map(|t| seq[0].n() * t)
}

/// Whether the union of every `t` consecutive link sets of `seq` (that fit
/// in it) is strongly connected. True for `t > seq.len()` (no window fits)
/// and false for `t == 0`.
pub fn every_window_connected(seq: &[LinkSet], t: usize) -> bool {
    if t == 0 {
        return false;
    }
    let Some(first) = seq.first() else { return true };
    if t > seq.len() {
        return true;
    }
    let mut window = Window { union: LinkSet::new(first.n()), count: HashMap::new() };
    for g in &seq[..t] {
        window.add(g);
    }
    if !window.union.is_strongly_connected() {
        return false;
    }
    for s in t..seq.len() {
        window.add(&seq[s]);
        window.remove(&seq[s - t]);
        if !window.union.is_strongly_connected() {
            return false;
        }
    }
    true
}

/// The union of the link sets in a window, with how many of them carry
/// each link so that sliding the window off a set removes only the links
/// no other set in it has.
struct Window {
    union: LinkSet,
    count: HashMap<(AgentId, AgentId), u32>,
}

impl Window {
    fn add(&mut self, g: &LinkSet) {
        for (a, b) in g.edges() {
            let c = self.count.entry((a, b)).or_insert(0);
            *c += 1;
            if *c == 1 {
                self.union.add(a, b);
            }
        }
    }

    fn remove(&mut self, g: &LinkSet) {
        for (a, b) in g.edges() {
            let c = self.count.get_mut(&(a, b)).expect("removed a link never added");
            *c -= 1;
            if *c == 0 {
                self.count.remove(&(a, b));
                self.union.remove(a, b);
            }
        }
    }
}

/// When the pair robot `from` makes at step `start` is available to each
/// robot under FIFO (ALGORITHMS.md section 1): `Some(start)` for `from` itself,
/// `Some(s + 1)` for a robot first reached by a link up at step `s` from a
/// robot that held it, `None` for one the record never reaches. `seq[0]`
/// is step 1; a step outside the record reaches no one.
pub fn availability(seq: &[LinkSet], from: AgentId, start: Step) -> Vec<Option<Step>> {
    let n = seq.first().map_or(0, LinkSet::n);
    let mut at: Vec<Option<Step>> = vec![None; n];
    let Some(own) = at.get_mut(usize::from(from)) else { return at };
    *own = Some(start);
    let first = usize::try_from(start.max(1)).expect("u32 fits usize") - 1;
    for (offset, g) in seq.iter().enumerate().skip(first) {
        let s = Step::try_from(offset + 1).expect("a record's length fits a step");
        // Hops of step s leave from robots that held the pair at step s;
        // whoever they reach holds it from s + 1 (one hop per step).
        let holders: Vec<AgentId> = (0..n)
            .filter(|&i| at[i].is_some_and(|a| a <= s))
            .map(|i| AgentId::try_from(i).expect("LinkSet bounds n"))
            .collect();
        for h in holders {
            for to in g.out_neighbours(h) {
                at[usize::from(to)].get_or_insert(s + 1);
            }
        }
        if at.iter().all(Option::is_some) {
            break;
        }
    }
    at
}

/// The longest any robot's pair of step `start` takes to reach any other
/// robot, in steps; `None` if some pair never arrives within the record.
pub fn worst_delay(seq: &[LinkSet], start: Step) -> Option<Step> {
    let n = seq.first().map_or(0, LinkSet::n);
    let mut worst = 0;
    for from in 0..n {
        let from = AgentId::try_from(from).expect("LinkSet bounds n");
        for a in availability(seq, from, start) {
            worst = worst.max(a? - start);
        }
    }
    Some(worst)
}

#[cfg(test)]
#[path = "fjsc_tests.rs"]
mod tests;
