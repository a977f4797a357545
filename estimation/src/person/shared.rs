//! Several robots on one person (issue 15 item 4): each fuses its own
//! readings and those its in-neighbours sent, over the links the run has
//! up, like the targets' state-measurement pairs.
//!
//! What is shared is the raw readings, never an estimate: a robot that
//! fused a neighbour's estimate, itself built on readings the robot had
//! already fused, would count them twice and grow overconfident. Readings
//! of step `k` reach the neighbours at step `k + 1`, so each robot keeps
//! its filters one step back ([`Shared::back`]: every reading of the steps
//! before `k - 1` that reached it), advances them at step `k` by every
//! reading of step `k - 1` (its own and its in-neighbours', sample by
//! sample, in agent order), and reports a copy that has its own readings
//! of step `k` on top. Readings are not relayed: a robot whose links are
//! cut runs on its own readings, as a robot alone does.

use super::imm::Imm;
use super::pimm::{Bank, PersonParams};

/// One robot's readings of a person over one step: one entry per sensor
/// sample, `None` where the person was out of range.
pub type Samples = Vec<Option<[f64; 2]>>;

/// The filters a follower runs: the bank of Tables 5.1-5.2 and the fast
/// uniform-motion UKF beside it (the follower's safety layer).
#[derive(Clone, Debug)]
pub struct Filters {
    pub bank: Bank,
    pub fast: Imm,
}

/// Advances `f` by one step's readings of several robots, `(agent,
/// samples)`: sample by sample, every reading of the sample in the order
/// given (one prediction, one update each, [`Imm::step_many`]). The first
/// reading ever starts the filters at it; the other robots' readings of
/// that sample are not used.
pub fn advance(
    f: &mut Option<Filters>,
    p: &PersonParams,
    fast_accel: f64,
    readings: &[(u16, Samples)],
) {
    let n = readings.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    for i in 0..n {
        let zs: Vec<[f64; 2]> =
            readings.iter().filter_map(|(_, s)| s.get(i).copied().flatten()).collect();
        match f {
            Some(f) => {
                f.bank.step_many(&zs);
                f.fast.step_many(&zs);
            }
            None => {
                if let Some(&z) = zs.first() {
                    *f =
                        Some(Filters { bank: Bank::new(p, z), fast: p.uniform_ukf(fast_accel, z) });
                }
            }
        }
    }
}

/// One robot's filters on one person, kept one step back.
#[derive(Clone, Debug)]
pub struct Shared {
    params: PersonParams,
    fast_accel: f64,
    agent: u16,
    /// Every reading of the steps before the last one this robot had.
    back: Option<Filters>,
    /// Its own readings of the last step, until the neighbours' come.
    own: Option<Samples>,
}

impl Shared {
    pub fn new(params: PersonParams, fast_accel: f64, agent: u16) -> Self {
        Self { params, fast_accel, agent, back: None, own: None }
    }

    /// The filters after every reading of the steps before the last.
    pub fn back(&self) -> Option<&Filters> {
        self.back.as_ref()
    }

    /// A step: `heard` holds the in-neighbours' readings of the step
    /// before (each robot's first only; this robot's own is ignored), `own`
    /// this robot's of this step. Returns the filters on every reading of
    /// the steps before that reached this robot and its own of this step
    /// (`None` until a first reading).
    pub fn step(&mut self, heard: &[(u16, Samples)], own: Samples) -> Option<Filters> {
        if let Some(mine) = self.own.take() {
            let mut all: Vec<(u16, Samples)> = vec![(self.agent, mine)];
            for (a, s) in heard {
                if !all.iter().any(|(b, _)| b == a) {
                    all.push((*a, s.clone()));
                }
            }
            all.sort_by_key(|(a, _)| *a);
            advance(&mut self.back, &self.params, self.fast_accel, &all);
        }
        let mut now = self.back.clone();
        advance(&mut now, &self.params, self.fast_accel, &[(self.agent, own.clone())]);
        self.own = Some(own);
        now
    }
}
