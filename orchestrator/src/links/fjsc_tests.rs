use proptest::prelude::*;

use super::*;
use crate::links::draw;
use crate::links::switching::{fig3_12, Order, Switching};
use crate::links::topology;

fn links(n: usize, edges: &[(AgentId, AgentId)]) -> LinkSet {
    let mut l = LinkSet::new(n);
    for &(a, b) in edges {
        l.add(a, b);
    }
    l
}

fn id(i: usize) -> AgentId {
    AgentId::try_from(i).unwrap()
}

fn fig_sequence(order: Order, steps: Step) -> Vec<LinkSet> {
    let s = Switching { preset: None, graphs: fig3_12(), dwell: 1, order, seed: 17 };
    (1..=steps).map(|k| s.links_at(k, 6)).collect()
}

#[test]
fn fixed_connected_graph_has_interval_one() {
    let seq = vec![topology::ring(6); 30];
    assert_eq!(interval_bound(&seq), Some(1));
    assert_eq!(dissemination_bound(&seq), Some(6));
    // On a ring of six the farthest robot is three hops away.
    assert_eq!(worst_delay(&seq, 1), Some(3));
}

#[test]
fn degenerate_sequences() {
    assert_eq!(interval_bound(&[]), None);
    assert_eq!(interval_bound(&vec![LinkSet::new(1); 3]), Some(1), "one robot is always connected");
    assert!(!is_fjsc(&vec![LinkSet::new(2); 5]));
    assert!(every_window_connected(&[], 3));
    assert!(!every_window_connected(&[topology::ring(3)], 0));
}

#[test]
fn fig3_12_in_turn_needs_all_four() {
    let seq = fig_sequence(Order::Cycle, 40);
    // Every graph is needed, so three consecutive steps never suffice.
    assert_eq!(interval_bound(&seq), Some(4));
    assert_eq!(dissemination_bound(&seq), Some(24));
    for start in 1..=16 {
        let d = worst_delay(&seq, start).unwrap();
        assert!(d as usize <= 5 * 4, "start {start}: {d}");
    }
}

#[test]
fn fig3_12_shuffled_meets_its_guarantee() {
    let seq = fig_sequence(Order::Shuffled, 200);
    let t = interval_bound(&seq).unwrap();
    assert!((4..=7).contains(&t), "{t}");
}

#[test]
fn availability_follows_time_respecting_paths() {
    // Fig. 3.9-like: 0 -> 1 at step 1, 1 -> 2 at step 2, 2 -> 0 at step 4.
    let seq = vec![links(3, &[(0, 1)]), links(3, &[(1, 2)]), LinkSet::new(3), links(3, &[(2, 0)])];
    assert_eq!(availability(&seq, 0, 1), vec![Some(1), Some(2), Some(3)]);
    // Made at step 2, robot 0's pair missed the 0 -> 1 link of step 1.
    assert_eq!(availability(&seq, 0, 2), vec![Some(2), None, None]);
    // Robot 1's pair of step 1 reaches 2 at step 3 and 0 at step 5 (the
    // 2 -> 0 link of step 4 delivers at 5, just past the record).
    assert_eq!(availability(&seq, 1, 1), vec![Some(5), Some(1), Some(3)]);
    // One hop per step: 0 -> 1 and 1 -> 2 in the same step do not chain.
    let same = vec![links(3, &[(0, 1), (1, 2)]); 2];
    assert_eq!(availability(&same, 0, 1), vec![Some(1), Some(2), Some(3)]);
    assert_eq!(worst_delay(&seq, 1), None);
    assert_eq!(availability(&seq, 7, 1), vec![None; 3], "no such robot");
}

/// A sequence built by Definition 1: blocks of at most `max_len` steps, the
/// links of a strongly connected graph (a random Hamiltonian cycle plus
/// extras) scattered over each block's steps, plus noise links.
fn interval_construction(n: usize, blocks: usize, max_len: usize, seed: u64) -> Vec<LinkSet> {
    let mut seq = Vec::new();
    for b in 0..blocks {
        let b64 = b as u64;
        let len = 1 + draw::index(seed, &[b64, 0], max_len);
        let mut steps = vec![LinkSet::new(n); len];
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, draw::index(seed, &[b64, 1, i as u64], i + 1));
        }
        let mut edges: Vec<(usize, usize)> =
            (0..n).map(|i| (order[i], order[(i + 1) % n])).collect();
        for e in 0..n {
            let (a, c) = (
                draw::index(seed, &[b64, 2, e as u64], n),
                draw::index(seed, &[b64, 3, e as u64], n),
            );
            edges.push((a, c));
        }
        for (e, &(a, c)) in edges.iter().enumerate() {
            if a != c {
                steps[draw::index(seed, &[b64, 4, e as u64], len)].add(id(a), id(c));
            }
        }
        seq.extend(steps);
    }
    seq
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Intervals of at most L steps give T_u <= 2L - 1, and every pair
    /// whose windows fit in the record spreads within (N - 1) T_u <= N T_u.
    #[test]
    fn interval_construction_meets_its_bound(
        n in 2usize..8, blocks in 1usize..12, max_len in 1usize..5, seed in any::<u64>(),
    ) {
        let seq = interval_construction(n, blocks, max_len, seed);
        let t = interval_bound(&seq);
        prop_assert!(t.is_some(), "not FJSC");
        let t = t.unwrap();
        prop_assert!(t < 2 * max_len, "T_u {} for intervals of at most {}", t, max_len);
        prop_assert!(every_window_connected(&seq, t));
        prop_assert!(t == 1 || !every_window_connected(&seq, t - 1), "T_u is the smallest");
        let k = seq.len();
        for start in 1..=k {
            if start + (n - 1) * t - 1 > k {
                break;
            }
            let d = worst_delay(&seq, Step::try_from(start).unwrap());
            prop_assert!(d.is_some_and(|d| d as usize <= (n - 1) * t), "start {}: {:?}", start, d);
            prop_assert!(d.is_some_and(|d| d as usize <= dissemination_bound(&seq).unwrap()));
        }
    }

    /// If robots 0..m never send to the rest, the rest never hear them.
    #[test]
    fn a_silent_group_is_not_fjsc(
        n in 3usize..8, m in 1usize..7, steps in 1usize..40, seed in any::<u64>(),
    ) {
        let m = m.min(n - 1);
        let seq: Vec<LinkSet> = (0..steps)
            .map(|k| {
                let mut l = LinkSet::new(n);
                for a in 0..n {
                    for b in 0..n {
                        let speaks = draw::unit(seed, &[k as u64, a as u64, b as u64]) < 0.6;
                        if a != b && speaks && !(a < m && b >= m) {
                            l.add(id(a), id(b));
                        }
                    }
                }
                l
            })
            .collect();
        prop_assert_eq!(interval_bound(&seq), None);
        prop_assert_eq!(dissemination_bound(&seq), None);
    }

    /// A strongly connected graph held fixed has T_u = 1.
    #[test]
    fn fixed_strongly_connected_graph(n in 2usize..10, steps in 1usize..30, seed in any::<u64>()) {
        let g = interval_construction(n, 1, 1, seed).remove(0);
        prop_assert!(g.is_strongly_connected());
        let seq = vec![g; steps];
        prop_assert_eq!(interval_bound(&seq), Some(1));
        prop_assert_eq!(dissemination_bound(&seq), Some(n));
    }
}
