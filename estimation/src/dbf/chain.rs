//! Algorithm 5, step 2: the Bayes filter run from the stored PDF through
//! every time after it up to the current step, and what is remembered of
//! the last run so that the next step redoes only the times whose pairs
//! changed.
//!
//! The run at time `xi` depends only on the stored PDF and the sets of
//! pairs at the times up to `xi`. So a PDF computed for `xi` in an earlier
//! step is still the right one as long as no pair of a time `<= xi` has
//! arrived since, and reusing it gives bit-for-bit what recomputing would.
//! The beliefs are of any type `B`: a grid PDF, or a particle set, whose
//! steps are just as much a function of (belief, pairs, time) because their
//! noise is drawn per time (`filter/particle/rng.rs`), so the cache is used
//! for particles too.
//! Nothing else is cached: in particular nothing about times at or before
//! the stored time, the only ones trimming touches, so trimmed and
//! untrimmed runs fuse the same sets the same way (Theorem 3).

use std::collections::{BTreeMap, VecDeque};

use protocol::Step;

/// What one step's run must do, decided from the CB alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Plan {
    /// The stored time before this step.
    pub(crate) stored_time: Step,
    /// The stored time after it (`>= stored_time`): the last of the
    /// contiguous times that are complete, or that must be passed anyway
    /// (window, restart catch-up).
    pub(crate) advance_to: Step,
    /// The current step, the time of the estimate.
    pub(crate) k: Step,
    /// The earliest time after `stored_time` whose set of pairs changed
    /// since the last run.
    pub(crate) dirty: Step,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Chain<B> {
    /// How many of the latest times keep their beliefs (0: no reuse).
    /// Memory is `depth * targets` beliefs: `cells` floats each on the
    /// grid, `3 * particles + cells` for a particle set; two more sets at
    /// most are kept spare, for their memory.
    depth: usize,
    /// The beliefs (one per target) after the update at each time, for
    /// contiguous times after the stored time, oldest first.
    cached: VecDeque<(Step, Vec<B>)>,
    /// Per time after the stored time, per target: whether its predict or
    /// update diverged when it was last computed. Kept for every such time
    /// (a few bytes each), so that a step reports the same divergence
    /// whether it reused PDFs or recomputed them.
    diverged: BTreeMap<Step, Vec<bool>>,
    /// Belief sets no longer cached, whose memory the next ones reuse.
    spare: Spare<B>,
}

/// Dropped belief sets kept for their allocations (a grid's worth each):
/// not part of what a chain is, so every two compare equal and a clone
/// starts with none.
#[derive(Debug)]
struct Spare<B>(Vec<Vec<B>>);

impl<B> Clone for Spare<B> {
    fn clone(&self) -> Self {
        Spare(Vec::new())
    }
}

impl<B> PartialEq for Spare<B> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl<B: Clone> Spare<B> {
    /// Sets kept at most: a run drops one set for each it pushes past the
    /// depth, before the next push, so two are enough to reuse all.
    const MAX: usize = 2;

    fn put(&mut self, beliefs: Vec<B>) {
        if self.0.len() < Self::MAX {
            self.0.push(beliefs);
        }
    }

    /// A copy of `beliefs`, into a spare set's memory when there is one.
    fn copy_of(&mut self, beliefs: &[B]) -> Vec<B> {
        let mut copy = self.0.pop().unwrap_or_default();
        copy.truncate(beliefs.len());
        let n = copy.len();
        copy.clone_from_slice(&beliefs[..n]);
        copy.extend_from_slice(&beliefs[n..]);
        copy
    }
}

impl<B: Clone> Chain<B> {
    pub(crate) fn new(depth: usize) -> Chain<B> {
        Chain { depth, cached: VecDeque::new(), diverged: BTreeMap::new(), spare: Spare(Vec::new()) }
    }

    /// Empties the cache, keeping its memory.
    fn drop_cached(&mut self) {
        for (_, beliefs) in self.cached.drain(..) {
            self.spare.put(beliefs);
        }
    }

    pub(crate) fn depth(&self) -> usize {
        self.depth
    }

    pub(crate) fn set_depth(&mut self, depth: usize) {
        self.depth = depth;
        while self.cached.len() > depth {
            self.cached.pop_front();
        }
    }

    /// Forgets everything: the stored PDF was replaced, not advanced.
    pub(crate) fn clear(&mut self) {
        self.drop_cached();
        self.diverged.clear();
    }

    /// Runs `plan`: from `stored` (the PDFs of `plan.stored_time`) through
    /// `plan.k`, calling `fuse(xi, pdfs)` to predict and update every
    /// target at time `xi` (it returns per target whether that diverged).
    /// Leaves in `stored` the PDFs of `plan.advance_to`. Returns the
    /// estimates at `k` and, per target, whether any time after the old
    /// stored time diverged.
    pub(crate) fn run(
        &mut self,
        plan: Plan,
        stored: &mut Vec<B>,
        mut fuse: impl FnMut(Step, &mut [B]) -> Vec<bool>,
    ) -> (Vec<B>, Vec<bool>) {
        let Plan { stored_time, advance_to, k, dirty } = plan;
        let dirty = dirty.max(stored_time + 1);
        while self.cached.back().is_some_and(|(t, _)| *t >= dirty) {
            if let Some((_, beliefs)) = self.cached.pop_back() {
                self.spare.put(beliefs);
            }
        }
        self.diverged.split_off(&dirty);
        // The cache covers [first, last]; it is usable if the stored PDF
        // stays put or moves to a time the cache has or will compute.
        let first = self.cached.front().map(|(t, _)| *t);
        let resume = match (first, self.cached.back()) {
            (Some(first), Some((last, _))) if advance_to == stored_time || advance_to >= first => {
                Some(*last)
            }
            _ => None,
        };
        let (mut tmp, start) = match (resume, self.cached.back()) {
            (Some(last), Some((_, pdfs))) => (self.spare.copy_of(pdfs), last + 1),
            _ => {
                self.drop_cached();
                (self.spare.copy_of(stored), stored_time + 1)
            }
        };
        if advance_to > stored_time && advance_to < start {
            if let Some((_, pdfs)) = self.cached.iter().find(|(t, _)| *t == advance_to) {
                stored.clone_from(pdfs);
            }
        }
        for xi in start..=k {
            let flags = fuse(xi, &mut tmp);
            self.diverged.insert(xi, flags);
            if xi == advance_to {
                stored.clone_from(&tmp);
            }
            if ((k - xi) as usize) < self.depth {
                self.push(xi, &tmp);
            }
        }
        let mut any = vec![false; tmp.len()];
        for flags in self.diverged.range(stored_time + 1..=k).map(|(_, f)| f) {
            for (a, f) in any.iter_mut().zip(flags) {
                *a |= f;
            }
        }
        while self.cached.front().is_some_and(|(t, _)| *t <= advance_to) {
            if let Some((_, beliefs)) = self.cached.pop_front() {
                self.spare.put(beliefs);
            }
        }
        self.diverged = self.diverged.split_off(&(advance_to + 1));
        (tmp, any)
    }

    /// Remembers the PDFs of `xi`, keeping the cache contiguous and at
    /// most `depth` long.
    fn push(&mut self, xi: Step, pdfs: &[B]) {
        if self.cached.back().is_some_and(|(t, _)| t + 1 != xi) {
            self.drop_cached();
        }
        let copy = self.spare.copy_of(pdfs);
        self.cached.push_back((xi, copy));
        while self.cached.len() > self.depth {
            if let Some((_, beliefs)) = self.cached.pop_front() {
                self.spare.put(beliefs);
            }
        }
    }

    /// Times whose PDFs are cached.
    #[cfg(test)]
    pub(crate) fn cached_times(&self) -> impl Iterator<Item = Step> + '_ {
        self.cached.iter().map(|(t, _)| *t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::{Grid, Pdf};
    use protocol::GridSpec;

    /// A stand-in filter: every time multiplies cell 0 by `1 + xi * w(xi)`,
    /// so the result depends on every time's input, in order.
    fn fuse_with<'a>(
        weights: &'a BTreeMap<Step, f64>,
        calls: &'a mut Vec<Step>,
    ) -> impl FnMut(Step, &mut [Pdf]) -> Vec<bool> + 'a {
        let grid =
            Grid::new(GridSpec { x_min: 0.0, x_max: 2.0, y_min: 0.0, y_max: 1.0, nx: 2, ny: 1 })
                .expect("valid grid");
        move |xi, pdfs| {
            calls.push(xi);
            let w = weights.get(&xi).copied().unwrap_or(1.0);
            for p in pdfs.iter_mut() {
                let m = p.as_slice().to_vec();
                *p = Pdf::from_weights(&grid, vec![m[0] * (1.0 + f64::from(xi) * w), m[1]])
                    .expect("positive");
            }
            vec![w < 0.5]
        }
    }

    fn prior() -> Vec<Pdf> {
        let grid =
            Grid::new(GridSpec { x_min: 0.0, x_max: 2.0, y_min: 0.0, y_max: 1.0, nx: 2, ny: 1 })
                .expect("valid grid");
        vec![Pdf::uniform(&grid)]
    }

    #[test]
    fn reuse_gives_what_recomputing_gives() {
        let mut weights = BTreeMap::from([(1, 0.3), (2, 2.0), (3, 0.7), (4, 1.5), (5, 0.9)]);
        let (mut cached, mut fresh) = (Chain::new(8), Chain::new(0));
        let (mut s_cached, mut s_fresh) = (prior(), prior());
        let mut calls = Vec::new();
        // Step 4: nothing complete; step 5: only time 5 is new; step 6: a
        // pair of time 3 arrived and time 1 completes.
        let plans = [
            Plan { stored_time: 0, advance_to: 0, k: 4, dirty: 1 },
            Plan { stored_time: 0, advance_to: 0, k: 5, dirty: 5 },
            Plan { stored_time: 0, advance_to: 1, k: 6, dirty: 3 },
        ];
        for (i, plan) in plans.into_iter().enumerate() {
            if i == 2 {
                weights.insert(3, 0.2);
            }
            calls.clear();
            let a = cached.run(plan, &mut s_cached, fuse_with(&weights, &mut calls));
            let redone = calls.clone();
            let b = fresh.run(plan, &mut s_fresh, fuse_with(&weights, &mut calls));
            assert_eq!(a, b, "plan {plan:?}");
            assert_eq!(s_cached, s_fresh);
            match i {
                0 => assert_eq!(redone, vec![1, 2, 3, 4]),
                1 => assert_eq!(redone, vec![5]),
                _ => assert_eq!(redone, vec![3, 4, 5, 6]),
            }
        }
        assert_eq!(cached.cached_times().collect::<Vec<_>>(), vec![2, 3, 4, 5, 6]);
    }

    #[test]
    fn a_shallow_cache_falls_back_to_the_stored_pdf() {
        let weights = BTreeMap::from([(1, 0.3), (2, 2.0)]);
        let (mut shallow, mut fresh) = (Chain::new(2), Chain::new(0));
        let (mut s1, mut s2) = (prior(), prior());
        let mut calls = Vec::new();
        shallow.run(
            Plan { stored_time: 0, advance_to: 0, k: 6, dirty: 1 },
            &mut s1,
            fuse_with(&weights, &mut calls),
        );
        fresh.run(
            Plan { stored_time: 0, advance_to: 0, k: 6, dirty: 1 },
            &mut s2,
            fuse_with(&weights, &mut calls),
        );
        // A forced advance to 3: time 3 is older than the cache holds.
        let plan = Plan { stored_time: 0, advance_to: 3, k: 7, dirty: 7 };
        calls.clear();
        let a = shallow.run(plan, &mut s1, fuse_with(&weights, &mut calls));
        assert_eq!(calls, (1..=7).collect::<Vec<_>>());
        let b = fresh.run(plan, &mut s2, fuse_with(&weights, &mut calls));
        assert_eq!((a, s1), (b, s2));
    }
}
