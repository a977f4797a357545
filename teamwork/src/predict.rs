//! t-predictability (section 6.3.2) on the open travelling-salesman task
//! of the dissertation's study: a robot at `start` visits every target
//! once; a plan is an order; its cost is the path length.
//!
//! With the Boltzmann model of Eq. 6.4 and a separable cost, Eq. 6.5: the
//! t-predictability of `u` is
//! `exp(-beta c(rest of u)) / sum over remainders r from u's t-th target of exp(-beta c(r))`,
//! so the prefix's own cost cancels, and for any prefix the best remainder
//! is its most predictable completion. The t-predictable planner is the
//! argmax over prefixes of that. Exact: every remainder is summed. The
//! l-best approximation sums only the `l` cheapest remainders, found by
//! branch and bound (depth first, a remainder's partial cost plus a lower
//! bound on the rest pruned against the `l`-th best so far).

use crate::exhaustive::permutations;
use crate::geom::P2;
use crate::value::log_sum_exp;

/// t-predictabilities this close are a tie.
pub const TIE: f64 = 1e-6;

/// A TSP layout: the robot's start and its targets.
#[derive(Debug, Clone, PartialEq)]
pub struct Tour {
    pub start: P2,
    pub targets: Vec<P2>,
}

/// How the denominator of Eq. 6.5 is summed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sum {
    Exact,
    /// The `l` cheapest remainders only.
    LBest(usize),
}

/// The t-predictable plan and its (exact or approximate) t-predictability.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictable {
    pub order: Vec<usize>,
    pub p: f64,
}

impl Tour {
    fn at(&self, i: usize) -> P2 {
        self.targets[i]
    }

    fn from(&self, here: Option<usize>) -> P2 {
        here.map_or(self.start, |i| self.at(i))
    }

    /// The path length of visiting `order` from `here` (`None`: the start).
    pub fn cost_from(&self, here: Option<usize>, order: &[usize]) -> f64 {
        let mut p = self.from(here);
        let mut c = 0.0;
        for &i in order {
            c += p.dist(self.at(i));
            p = self.at(i);
        }
        c
    }

    /// Every remainder's cost: the targets not in `prefix`, in every order,
    /// from the prefix's last target.
    pub fn remainder_costs(&self, prefix: &[usize]) -> Vec<(Vec<usize>, f64)> {
        let mut rest: Vec<usize> = (0..self.targets.len())
            .filter(|i| !prefix.contains(i))
            .collect();
        let here = prefix.last().copied();
        let mut out = Vec::new();
        permutations(&mut rest, &mut |r| {
            out.push((r.to_vec(), self.cost_from(here, r)))
        });
        out
    }

    /// The `l` cheapest remainders after `prefix`, cheapest first (ties: the
    /// lexicographically first order), by branch and bound.
    pub fn l_best(&self, prefix: &[usize], l: usize) -> Vec<(Vec<usize>, f64)> {
        let n = self.targets.len();
        let rest: Vec<usize> = (0..n).filter(|i| !prefix.contains(i)).collect();
        let mut best: Vec<(Vec<usize>, f64)> = Vec::new();
        let mut path = Vec::with_capacity(rest.len());
        let mut used = vec![false; n];
        for &i in prefix {
            used[i] = true;
        }
        self.branch(
            prefix.last().copied(),
            0.0,
            &rest,
            &mut used,
            &mut path,
            l,
            &mut best,
        );
        best
    }

    /// A lower bound on finishing from `here` through the unvisited: each
    /// unvisited target still needs an edge into it, at least its nearest
    /// neighbour among the unvisited and `here`.
    fn bound(&self, here: Option<usize>, rest: &[usize], used: &[bool]) -> f64 {
        let h = self.from(here);
        rest.iter()
            .filter(|&&j| !used[j])
            .map(|&j| {
                let mut m = h.dist(self.at(j));
                for &k in rest {
                    if k != j && !used[k] {
                        m = m.min(self.at(k).dist(self.at(j)));
                    }
                }
                m
            })
            .sum()
    }

    #[allow(clippy::too_many_arguments)]
    fn branch(
        &self,
        here: Option<usize>,
        cost: f64,
        rest: &[usize],
        used: &mut [bool],
        path: &mut Vec<usize>,
        l: usize,
        best: &mut Vec<(Vec<usize>, f64)>,
    ) {
        if path.len() == rest.len() {
            let pos = best
                .iter()
                .position(|b| cost < b.1 - 1e-12)
                .unwrap_or(best.len());
            if pos < l {
                best.insert(pos, (path.clone(), cost));
                best.truncate(l);
            }
            return;
        }
        if best.len() == l && cost + self.bound(here, rest, used) >= best[l - 1].1 - 1e-12 {
            return;
        }
        for &j in rest {
            if used[j] {
                continue;
            }
            used[j] = true;
            path.push(j);
            let c = cost + self.from(here).dist(self.at(j));
            self.branch(Some(j), c, rest, used, path, l, best);
            path.pop();
            used[j] = false;
        }
    }

    /// The t-predictability of `order` (Eq. 6.5), exact or approximate.
    pub fn t_predictability(&self, order: &[usize], t: usize, beta: f64, sum: Sum) -> f64 {
        let prefix = &order[..t.min(order.len())];
        let own = -beta * self.cost_from(prefix.last().copied(), &order[prefix.len()..]);
        let mut terms: Vec<f64> = match sum {
            Sum::Exact => self
                .remainder_costs(prefix)
                .iter()
                .map(|r| -beta * r.1)
                .collect(),
            Sum::LBest(l) => self.l_best(prefix, l).iter().map(|r| -beta * r.1).collect(),
        };
        if let Sum::LBest(_) = sum {
            // A remainder outside the l best still counts itself.
            let rest = &order[prefix.len()..];
            if !self.l_best(prefix, terms.len()).iter().any(|r| r.0 == rest) {
                terms.push(own);
            }
        }
        (own - log_sum_exp(&terms)).exp()
    }

    /// The t-predictable plan: over every prefix of `t` targets, the
    /// prefix's cheapest remainder and its t-predictability; the best.
    /// Plans within [`TIE`] of each other's t-predictability are equally
    /// predictable, and the shorter wins (as the t-predictability of a
    /// clear remainder saturates at 1, which of several such plans the
    /// rounding favours would otherwise decide).
    pub fn plan(&self, t: usize, beta: f64, sum: Sum) -> Predictable {
        let n = self.targets.len();
        let t = t.min(n);
        let mut best: Option<(Predictable, f64)> = None;
        let mut consider = |prefix: &[usize]| {
            let (rem, p) = match sum {
                Sum::Exact => {
                    let all = self.remainder_costs(prefix);
                    let terms: Vec<f64> = all.iter().map(|r| -beta * r.1).collect();
                    let z = log_sum_exp(&terms);
                    let (r, c) = all
                        .iter()
                        .fold(None::<(&Vec<usize>, f64)>, |acc, (r, c)| match acc {
                            Some((_, bc)) if bc <= *c + 1e-12 => acc,
                            _ => Some((r, *c)),
                        })
                        .map(|(r, c)| (r.clone(), c))
                        .unwrap_or_default();
                    (r, (-beta * c - z).exp())
                }
                Sum::LBest(l) => {
                    let lb = self.l_best(prefix, l.max(1));
                    let terms: Vec<f64> = lb.iter().map(|r| -beta * r.1).collect();
                    let z = log_sum_exp(&terms);
                    (lb[0].0.clone(), (-beta * lb[0].1 - z).exp())
                }
            };
            let mut order = prefix.to_vec();
            order.extend(rem);
            let cost = self.cost_from(None, &order);
            let better = match &best {
                None => true,
                Some((b, bc)) => p > b.p + TIE || (p >= b.p - TIE && cost < bc - 1e-12),
            };
            if better {
                best = Some((Predictable { order, p }, cost));
            }
        };
        prefixes(n, t, &mut Vec::new(), &mut consider);
        best.map(|b| b.0).unwrap_or(Predictable {
            order: Vec::new(),
            p: 1.0,
        })
    }
}

/// Every ordered choice of `t` of `n` targets, in lexicographic order.
fn prefixes(n: usize, t: usize, cur: &mut Vec<usize>, f: &mut impl FnMut(&[usize])) {
    if cur.len() == t {
        f(cur);
        return;
    }
    for i in 0..n {
        if !cur.contains(&i) {
            cur.push(i);
            prefixes(n, t, cur, f);
            cur.pop();
        }
    }
}
