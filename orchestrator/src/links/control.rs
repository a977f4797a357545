//! What control actions (live `swarm ctl` commands and a scenario's
//! scheduled `[[actions]]`) do to the links: overrides kept here and laid
//! over the network's base link set each step by [`LinkControl::effective`].
//!
//! The overrides are layers, applied in this order whatever order the
//! actions came in:
//!
//! 1. forced-up links are added to the base;
//! 2. forced-down links are removed;
//! 3. links to and from isolated robots are removed;
//! 4. under a partition only links inside a group stay;
//! 5. random loss removes each remaining link with its probability.
//!
//! So isolation and partitions beat a link-up, and only `heal` lifts them
//! (it clears layers 1-4; loss stays until set to 0).
//!
//! Every action is checked against the team by [`check`] (and so by
//! [`LinkControl::apply`]), including those that are not about links
//! (`kill`, `restart`, `pause`, `resume`, `status`): one call refuses a
//! `kill 9` in a team of six as well as a `link-down 0 9`. `apply` changes
//! nothing for those; the clock and the supervisor carry them out.

use std::collections::{BTreeMap, BTreeSet};

use protocol::control::Action;
use protocol::{AgentId, Step};

use super::{draw, loss, LinkSet};

/// Why an action was refused; the run goes on unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// An id that is not one of the team's robots.
    #[error("robot {agent} does not exist (robots are 0 to {})", .n.saturating_sub(1))]
    NoSuchRobot { agent: AgentId, n: usize },
    /// A link from a robot to itself.
    #[error("a link from robot {agent} to itself is not a link")]
    SelfLink { agent: AgentId },
    /// A loss probability outside `[0, 1]`, or NaN.
    #[error("a loss probability must be a number in [0, 1], got {p}")]
    BadProbability { p: f64 },
    /// `oneway` on a loss for every link, which has no direction.
    #[error("oneway needs a link: a loss on every link has no direction")]
    OnewayWithoutLink,
    /// A partition with no groups.
    #[error("a partition needs at least one group")]
    NoGroups,
    /// A partition group with no robots.
    #[error("partition group {group} is empty")]
    EmptyGroup { group: usize },
    /// A robot in two groups, or twice in one (`first == second`).
    #[error("robot {agent} is listed twice in the partition (groups {first} and {second})")]
    InTwoGroups { agent: AgentId, first: usize, second: usize },
    /// A link the topology never has, in either direction.
    #[error("the topology has no link between robots {a} and {b}")]
    NoSuchLink { a: AgentId, b: AgentId },
}

/// Checks that the link `action` takes down (or sets a loss on) is one the
/// topology can have: `possible` holds every link it can ever have (`None`:
/// any pair, as under `random_geometric`). Forcing a link up needs no such
/// link: adding one is what it is for.
pub fn check_exists(action: &Action, possible: Option<&LinkSet>) -> Result<(), Refusal> {
    let Some(possible) = possible else { return Ok(()) };
    let pair = match action {
        Action::LinkDown { a, b, oneway } | Action::Loss { link: Some((a, b)), oneway, .. } => Some((*a, *b, *oneway)),
        _ => None,
    };
    match pair {
        Some((a, b, oneway)) if !(possible.is_up(a, b) || (!oneway && possible.is_up(b, a))) => {
            Err(Refusal::NoSuchLink { a, b })
        }
        _ => Ok(()),
    }
}

/// Checks that `action` makes sense for a team of `n` robots: every robot
/// it names exists, no link is a self-link, a probability is in `[0, 1]`,
/// a partition has non-empty, disjoint groups.
pub fn check(action: &Action, n: usize) -> Result<(), Refusal> {
    let robot = |agent: AgentId| {
        if usize::from(agent) < n {
            Ok(())
        } else {
            Err(Refusal::NoSuchRobot { agent, n })
        }
    };
    let link = |a: AgentId, b: AgentId| {
        robot(a)?;
        robot(b)?;
        if a == b {
            Err(Refusal::SelfLink { agent: a })
        } else {
            Ok(())
        }
    };
    match action {
        Action::LinkDown { a, b, .. } | Action::LinkUp { a, b, .. } => link(*a, *b),
        Action::Isolate { agent } | Action::Kill { agent } | Action::Restart { agent } => {
            robot(*agent)
        }
        Action::Partition { groups } => {
            if groups.is_empty() {
                return Err(Refusal::NoGroups);
            }
            let mut group_of = BTreeMap::new();
            for (g, members) in groups.iter().enumerate() {
                if members.is_empty() {
                    return Err(Refusal::EmptyGroup { group: g });
                }
                for &agent in members {
                    robot(agent)?;
                    if let Some(first) = group_of.insert(agent, g) {
                        return Err(Refusal::InTwoGroups { agent, first, second: g });
                    }
                }
            }
            Ok(())
        }
        Action::Loss { p, link: target, oneway } => {
            if !(0.0..=1.0).contains(p) {
                return Err(Refusal::BadProbability { p: *p });
            }
            match target {
                Some((a, b)) => link(*a, *b),
                None if *oneway => Err(Refusal::OnewayWithoutLink),
                None => Ok(()),
            }
        }
        Action::Heal | Action::Pause | Action::Resume | Action::Status => Ok(()),
    }
}

/// Whether `action` changes links (and so is carried out by
/// [`LinkControl::apply`]); the others are the supervisor's or the clock's.
pub fn is_link_action(action: &Action) -> bool {
    matches!(
        action,
        Action::LinkDown { .. }
            | Action::LinkUp { .. }
            | Action::Isolate { .. }
            | Action::Partition { .. }
            | Action::Heal
            | Action::Loss { .. }
    )
}

/// The link overrides in force. Deterministic: what it removes at a step
/// depends only on the actions applied, the seed and the step.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkControl {
    n: usize,
    /// Seeds the losses; independent of the network's own loss.
    seed: u64,
    /// Directed links forced up, even if the base lacks them.
    up: BTreeSet<(AgentId, AgentId)>,
    /// Directed links forced down.
    down: BTreeSet<(AgentId, AgentId)>,
    isolated: BTreeSet<AgentId>,
    /// `group[i]`: robot `i`'s partition group, `None` if it is in none;
    /// no partition at all if `None`.
    partition: Option<Vec<Option<usize>>>,
    /// Loss on every link.
    loss_all: f64,
    /// Loss on single directed links, on top of `loss_all`; never 0.
    loss_link: BTreeMap<(AgentId, AgentId), f64>,
}

impl LinkControl {
    /// No overrides, for a team of `n`; losses will be drawn with a seed
    /// derived from `run_seed`.
    pub fn new(n: usize, run_seed: u64) -> Self {
        Self {
            n,
            seed: draw::derive(run_seed, draw::tag::CONTROL),
            up: BTreeSet::new(),
            down: BTreeSet::new(),
            isolated: BTreeSet::new(),
            partition: None,
            loss_all: 0.0,
            loss_link: BTreeMap::new(),
        }
    }

    /// Whether no override is in force (the effective links are the base).
    pub fn is_clear(&self) -> bool {
        self.up.is_empty()
            && self.down.is_empty()
            && self.isolated.is_empty()
            && self.partition.is_none()
            && self.loss_all == 0.0
            && self.loss_link.is_empty()
    }

    /// Applies `action` after [`check`]ing it against the team (`n` must be
    /// the team size this control was made for). Actions that are not
    /// about links are checked and otherwise ignored (`Ok`).
    ///
    /// - `link-down`: the link (both ways unless `oneway`) is forced down,
    ///   and no longer forced up.
    /// - `link-up`: a link forced down is released (back to what the base
    ///   says); one that is not is forced up, added even if the base lacks
    ///   it.
    /// - `isolate`: every link to and from the robot goes down.
    /// - `partition`: replaces any earlier partition.
    /// - `heal`: clears link-downs, link-ups, isolations and partitions.
    /// - `loss`: sets the probability on every link (`link: None`) or on
    ///   one link (both ways unless `oneway`), replacing the earlier value
    ///   for that scope. The two scopes combine as independent losses.
    pub fn apply(&mut self, action: &Action, n: usize) -> Result<(), Refusal> {
        debug_assert_eq!(n, self.n, "a LinkControl is for one team");
        // Checked against the smaller team, so a wrong `n` refuses rather
        // than indexing past this control's robots.
        check(action, n.min(self.n))?;
        let directions = |a: AgentId, b: AgentId, oneway: bool| {
            if oneway {
                vec![(a, b)]
            } else {
                vec![(a, b), (b, a)]
            }
        };
        match action {
            Action::LinkDown { a, b, oneway } => {
                for l in directions(*a, *b, *oneway) {
                    self.up.remove(&l);
                    self.down.insert(l);
                }
            }
            Action::LinkUp { a, b, oneway } => {
                for l in directions(*a, *b, *oneway) {
                    if !self.down.remove(&l) {
                        self.up.insert(l);
                    }
                }
            }
            Action::Isolate { agent } => {
                self.isolated.insert(*agent);
            }
            Action::Partition { groups } => {
                let mut group = vec![None; self.n];
                for (g, members) in groups.iter().enumerate() {
                    for &agent in members {
                        group[usize::from(agent)] = Some(g);
                    }
                }
                self.partition = Some(group);
            }
            Action::Heal => {
                self.up.clear();
                self.down.clear();
                self.isolated.clear();
                self.partition = None;
            }
            Action::Loss { p, link: None, .. } => self.loss_all = *p,
            Action::Loss { p, link: Some((a, b)), oneway } => {
                for l in directions(*a, *b, *oneway) {
                    if *p == 0.0 {
                        self.loss_link.remove(&l);
                    } else {
                        self.loss_link.insert(l, *p);
                    }
                }
            }
            Action::Kill { .. }
            | Action::Restart { .. }
            | Action::Pause
            | Action::Resume
            | Action::Status => {}
        }
        Ok(())
    }

    /// The links up at `step`: `base` with the overrides laid over it in
    /// the order of the module's documentation.
    ///
    /// # Panics
    /// If `base` is not over this control's team.
    pub fn effective(&self, base: &LinkSet, step: Step) -> LinkSet {
        assert_eq!(base.n(), self.n, "base links of another team");
        let mut links = base.clone();
        for &(a, b) in &self.up {
            links.add(a, b);
        }
        links.retain(|a, b| {
            if self.down.contains(&(a, b))
                || self.isolated.contains(&a)
                || self.isolated.contains(&b)
            {
                return false;
            }
            if let Some(group) = &self.partition {
                let (ga, gb) = (group[usize::from(a)], group[usize::from(b)]);
                if ga.is_none() || ga != gb {
                    return false;
                }
            }
            let p_link = self.loss_link.get(&(a, b)).copied().unwrap_or(0.0);
            // Two independent losses: kept only if both keep it.
            let p = 1.0 - (1.0 - self.loss_all) * (1.0 - p_link);
            p <= 0.0 || !loss::is_lost(self.seed, p, step, a, b)
        });
        links
    }
}

#[cfg(test)]
#[path = "control_tests.rs"]
mod tests;
