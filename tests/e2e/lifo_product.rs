//! ALGORITHMS.md section 3, checked from the record alone: for a static target on
//! a fixed graph, agent i's LIFO posterior at step K is the normalised
//! product of the likelihoods of every pair (j, t) with t <= K - d(i, j),
//! and CF's is the product of all pairs. The likelihoods are computed here,
//! independently of the agent's code, from run.json, robots.csv and
//! measurements.csv.

use std::collections::VecDeque;

use crate::common::*;
use crate::likelihood::{max_diff, StaticRecord};

/// Absolute tolerance on a cell's mass. The agents multiply step by step
/// and renormalise each time; rounding adds up to ~1e-14 relative over 50
/// steps, far below this, while any missing or extra pair moves masses by
/// orders of magnitude more.
pub const TOLERANCE: f64 = 1e-9;

fn hops(links: &[(usize, usize)], n: usize, from: usize) -> Vec<usize> {
    let mut d = vec![usize::MAX; n];
    d[from] = 0;
    let mut queue = VecDeque::from([from]);
    while let Some(u) = queue.pop_front() {
        for &(a, b) in links {
            if a == u && d[b] == usize::MAX {
                d[b] = d[u] + 1;
                queue.push_back(b);
            }
        }
    }
    d
}

#[test]
fn lifo_and_cf_posteriors_are_products_of_the_delivered_likelihoods() {
    let out = out_dir("lifo_product");
    run("ring6-static-hetero.toml", &out, &[]);
    let rec = StaticRecord::read(&out);
    let (n, k_final) = (rec.n, rec.steps);
    assert_eq!(rec.pair_log.len(), n * k_final);
    for i in 0..n {
        let d = hops(&rec.links[0], n, i);
        let expected = rec.product(|j, t| t + d[j] <= k_final);
        let (_, got) = npy(&out.join(format!("pdf/lifo/a{i}_t0_k{k_final}.npy")));
        let diff = max_diff(&expected, &got);
        assert!(diff < TOLERANCE, "agent {i}: posterior differs from the product by {diff}");
        // Not the CF product: agents far from j lack j's latest pairs.
        let all = rec.product(|_, _| true);
        assert!(max_diff(&all, &got) > 1e3 * TOLERANCE, "agent {i} has every pair, LIFO delays none?");
    }
    let (_, cf) = npy(&out.join(format!("pdf/cf/a-1_t0_k{k_final}.npy")));
    let diff = max_diff(&rec.product(|_, _| true), &cf);
    assert!(diff < TOLERANCE, "CF posterior differs from the product of all pairs by {diff}");
}
