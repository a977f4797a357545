//! `[[actions]]`: faults and commands scheduled at steps, each the same
//! [`Action`] a live `swarm ctl` sends, and `for` expanded into the action
//! that undoes it.

use std::collections::BTreeMap;

use protocol::control::Action;
use protocol::{AgentId, Step};

use super::check::{self, Checked};
use super::key::Key;
use super::network::Team;
use super::raw::RawAction;
use super::MAX_STEPS;
use crate::links::{control, LinkSet};
use crate::scenario::ScheduledAction;

const ACTIONS: [&str; 10] = [
    "link-down",
    "link-up",
    "isolate",
    "partition",
    "heal",
    "loss",
    "kill",
    "restart",
    "pause",
    "resume",
];

/// The config's actions, in the order they take effect: by step, and at
/// one step the undoing of earlier actions first (so that "link 1-2 down
/// for 10" followed by a new link-down at the step it ends does not undo
/// the new one), then the config's entries in file order.
/// `possible`: every link the topology can have (`None`: any pair), so that
/// a link-down of a link that never exists is refused here, as live.
pub(crate) fn actions(
    key: &Key,
    raw: &[RawAction],
    team: &Team,
    possible: Option<&LinkSet>,
) -> Checked<Vec<ScheduledAction>> {
    // (step, 0 for an undoing / 1 for an entry, entry index) -> action.
    let mut timeline = BTreeMap::new();
    for (i, r) in raw.iter().enumerate() {
        let k = key.index(i);
        let Some((at, action, undo)) = entry(&k, r, team)? else { continue };
        control::check_exists(&action, possible).map_err(|e| k.field("link").problem(e.to_string()))?;
        if let Some((end, undo)) = undo {
            timeline.insert((end, 0, i), undo);
        }
        timeline.insert((at, 1, i), action);
    }
    Ok(timeline.into_iter().map(|((at, _, _), action)| ScheduledAction { at, action }).collect())
}

/// One entry: its step, its action and, with `for`, the undoing and its
/// step. `None` for an entry past a `--steps` cut; an undoing past the cut
/// is dropped likewise.
#[allow(clippy::type_complexity)]
fn entry(
    key: &Key,
    r: &RawAction,
    team: &Team,
) -> Checked<Option<(Step, Action, Option<(Step, Action)>)>> {
    let kind = r.what.as_str();
    let what = "action";
    let takes: &[&str] = match kind {
        "link-down" => &["link", "oneway", "for"],
        "link-up" => &["link", "oneway"],
        "isolate" => &["agent", "for"],
        "partition" => &["groups", "for"],
        "loss" => &["p", "link", "oneway", "for"],
        "kill" => &["agent", "for"],
        "restart" => &["agent"],
        "heal" | "pause" | "resume" => &[],
        _ => return Err(check::unknown(&key.field("do"), "action", kind, &ACTIONS)),
    };
    check::only(
        key,
        what,
        kind,
        &[
            ("link", r.link.is_some()),
            ("oneway", r.oneway.is_some()),
            ("for", r.duration.is_some()),
            ("agent", r.agent.is_some()),
            ("groups", r.groups.is_some()),
            ("p", r.p.is_some()),
        ],
        takes,
    )?;
    if team.steps_overridden && r.at > i64::from(team.steps) {
        return Ok(None);
    }
    let at = to_u32(check::int_in(&key.field("at"), r.at, 1, i64::from(team.steps))?);
    let n = team.n;
    let oneway = r.oneway.unwrap_or(false);
    let link = |r: &RawAction| -> Checked<(AgentId, AgentId)> {
        let [a, b] =
            check::link(&key.field("link"), check::need(key, "link", what, kind, r.link)?, n)?;
        Ok((a, b))
    };
    let agent = |r: &RawAction| -> Checked<AgentId> {
        check::robot(&key.field("agent"), check::need(key, "agent", what, kind, r.agent)?, n)
    };
    let (action, undo) = match kind {
        "link-down" => {
            let (a, b) = link(r)?;
            (Action::LinkDown { a, b, oneway }, Some(Action::LinkUp { a, b, oneway }))
        }
        "link-up" => {
            let (a, b) = link(r)?;
            (Action::LinkUp { a, b, oneway }, None)
        }
        "isolate" => (Action::Isolate { agent: agent(r)? }, Some(Action::Heal)),
        "partition" => {
            let groups = check::need(key, "groups", what, kind, r.groups.as_ref())?;
            (
                Action::Partition { groups: partition(&key.field("groups"), groups, n)? },
                Some(Action::Heal),
            )
        }
        "loss" => {
            let p = check::need(key, "p", what, kind, r.p)?;
            let p = check::probability(&key.field("p"), p)?;
            let target = match r.link {
                Some(_) => Some(link(r)?),
                None if r.oneway.is_some() => {
                    return Err(key
                        .field("oneway")
                        .problem("needs `link`: a loss on every link has no direction"))
                }
                None => None,
            };
            (
                Action::Loss { p, link: target, oneway },
                Some(Action::Loss { p: 0.0, link: target, oneway }),
            )
        }
        "kill" => {
            let agent = agent(r)?;
            (Action::Kill { agent }, Some(Action::Restart { agent }))
        }
        "restart" => (Action::Restart { agent: agent(r)? }, None),
        "heal" => (Action::Heal, None),
        "pause" => (Action::Pause, None),
        _ => (Action::Resume, None),
    };
    // Everything was checked key by key above; this keeps the config and
    // the control plane from ever disagreeing on what is valid.
    control::check(&action, n).map_err(|e| key.problem(e.to_string()))?;
    let undo = match r.duration {
        None => None,
        Some(d) => {
            let k = key.field("for");
            let d = check::int_in(&k, d, 1, i64::from(MAX_STEPS))?;
            let end = i64::from(at) + d;
            if end > i64::from(team.steps) {
                if !team.steps_overridden {
                    return Err(k.problem(format!(
                        "{kind} at step {at} for {d} steps ends at step {end}, after the last step {} \
                         (leave `for` out to keep it to the end of the run)",
                        team.steps
                    )));
                }
                None
            } else {
                let undo = undo.expect("only actions with an undoing take `for`");
                Some((to_u32(end), undo))
            }
        }
    };
    Ok(Some((at, action, undo)))
}

/// Non-empty, disjoint groups of existing robots.
fn partition(key: &Key, groups: &[Vec<i64>], n: usize) -> Checked<Vec<Vec<AgentId>>> {
    if groups.is_empty() {
        return Err(key.problem("must list at least one group, e.g. [[0, 1, 2], [3, 4, 5]]"));
    }
    let mut group_of = BTreeMap::new();
    let mut out = Vec::with_capacity(groups.len());
    for (g, members) in groups.iter().enumerate() {
        let gk = key.index(g);
        if members.is_empty() {
            return Err(gk.problem("is an empty group"));
        }
        let mut group = Vec::with_capacity(members.len());
        for (j, &m) in members.iter().enumerate() {
            let mk = gk.index(j);
            let agent = check::robot(&mk, m, n)?;
            if let Some(first) = group_of.insert(agent, g) {
                return Err(mk.problem(format!("robot {agent} is already in group {first}")));
            }
            group.push(agent);
        }
        out.push(group);
    }
    Ok(out)
}

fn to_u32(v: i64) -> u32 {
    u32::try_from(v).expect("range-checked to fit u32")
}
