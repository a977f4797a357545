//! `[network]`: the topology with its keys, and random loss on top.

use std::collections::BTreeSet;

use protocol::{AgentId, Step};

use super::check::{self, Checked};
use super::key::Key;
use super::raw::{RawGraphs, RawNetwork, RawScheduleEntry};
use super::MAX_STEPS;
use crate::links::draw::{self, tag};
use crate::links::loss::RandomLoss;
use crate::links::schedule::{Schedule, ScheduleEntry};
use crate::links::switching::{self, Order, Switching};
use crate::links::{Network, Topology};

const TOPOLOGIES: [&str; 9] = [
    "ring",
    "line",
    "star",
    "complete",
    "grid",
    "random_geometric",
    "explicit",
    "switching",
    "schedule",
];

/// What the network is checked against.
pub(crate) struct Team {
    /// Robots, `1..=MAX_ROBOTS`.
    pub n: usize,
    pub steps: Step,
    /// `--steps` was given: schedule entries past the end are dropped.
    pub steps_overridden: bool,
    /// Seeds the defaults of `seed` and `loss_seed`.
    pub run_seed: u64,
}

pub(crate) fn network(key: &Key, raw: &RawNetwork, team: &Team) -> Checked<Network> {
    let kind = raw.topology.as_str();
    let what = "topology";
    let takes: &[&str] = match kind {
        "ring" | "line" | "complete" => &[],
        "star" => &["hub"],
        "grid" => &["cols"],
        "random_geometric" => &["radius"],
        "explicit" => &["links", "directed"],
        "switching" => &["graphs", "dwell", "order", "seed", "directed"],
        "schedule" => &["schedule", "directed"],
        _ => return Err(check::unknown(&key.field("topology"), "topology", kind, &TOPOLOGIES)),
    };
    let takes: Vec<&str> = takes.iter().chain(&["loss", "loss_seed"]).copied().collect();
    check::only(
        key,
        what,
        kind,
        &[
            ("hub", raw.hub.is_some()),
            ("cols", raw.cols.is_some()),
            ("radius", raw.radius.is_some()),
            ("links", raw.links.is_some()),
            ("directed", raw.directed.is_some()),
            ("graphs", raw.graphs.is_some()),
            ("dwell", raw.dwell.is_some()),
            ("order", raw.order.is_some()),
            ("seed", raw.seed.is_some()),
            ("schedule", raw.schedule.is_some()),
        ],
        &takes,
    )?;
    let n = team.n;
    let directed = raw.directed.unwrap_or(false);
    let topology = match kind {
        "ring" => Topology::Ring,
        "line" => Topology::Line,
        "complete" => Topology::Complete,
        "star" => Topology::Star { hub: check::robot(&key.field("hub"), raw.hub.unwrap_or(0), n)? },
        "grid" => {
            let cols = check::need(key, "cols", what, kind, raw.cols)?;
            let last = i64::try_from(n).expect("robot count is capped");
            let cols = check::int_in(&key.field("cols"), cols, 1, last)?;
            Topology::Grid { cols: u16::try_from(cols).expect("at most the robot count") }
        }
        "random_geometric" => {
            let radius = check::need(key, "radius", what, kind, raw.radius)?;
            Topology::RandomGeometric { radius: check::positive(&key.field("radius"), radius)? }
        }
        "explicit" => {
            let list = check::need(key, "links", what, kind, raw.links.as_ref())?;
            Topology::Explicit {
                links: link_list(&key.field("links"), list, n, directed)?,
                directed,
            }
        }
        "switching" => Topology::Switching(switching_net(key, raw, team)?),
        _ => {
            let entries = check::need(key, "schedule", what, kind, raw.schedule.as_ref())?;
            Topology::Schedule(schedule(&key.field("schedule"), entries, directed, team)?)
        }
    };
    let loss = match raw.loss {
        None if raw.loss_seed.is_some() => {
            return Err(key.field("loss_seed").problem("is only used with `loss`"))
        }
        None => None,
        Some(p) => Some(RandomLoss {
            p: check::probability(&key.field("loss"), p)?,
            seed: raw.loss_seed.unwrap_or_else(|| draw::derive(team.run_seed, tag::LOSS)),
        }),
    };
    Ok(Network { topology, loss })
}

fn switching_net(key: &Key, raw: &RawNetwork, team: &Team) -> Checked<Switching> {
    let graphs_key = key.field("graphs");
    let given = check::need(key, "graphs", "topology", "switching", raw.graphs.as_ref())?;
    let directed = raw.directed.unwrap_or(false);
    let (preset, graphs) = match given {
        RawGraphs::Preset(name) => {
            let known: Vec<&str> = switching::PRESETS.iter().map(|(name, _)| *name).collect();
            let (_, size) = switching::PRESETS
                .iter()
                .find(|(p, _)| p == name)
                .ok_or_else(|| check::unknown(&graphs_key, "graph preset", name, &known))?;
            if *size != team.n {
                return Err(graphs_key.problem(format!(
                    "preset \"{name}\" is drawn for {size} robots; this team has {}",
                    team.n
                )));
            }
            if raw.directed.is_some() {
                return Err(key.field("directed").problem(format!(
                    "is not used with preset \"{name}\" (its graphs set their own directions)"
                )));
            }
            (Some(name.clone()), switching::preset(name).expect("a listed preset"))
        }
        RawGraphs::List(list) => {
            if list.is_empty() {
                return Err(graphs_key.problem("must list at least one graph"));
            }
            let mut graphs = Vec::with_capacity(list.len());
            for (i, g) in list.iter().enumerate() {
                let links = link_list(&graphs_key.index(i), g, team.n, directed)?;
                graphs.push(directions(&links, directed));
            }
            (None, graphs)
        }
    };
    let dwell = match raw.dwell {
        None => 1,
        Some(d) => to_u32(check::int_in(&key.field("dwell"), d, 1, i64::from(MAX_STEPS))?),
    };
    let order = match raw.order.as_deref() {
        None => Order::Shuffled,
        Some(name) => Order::from_name(name)
            .ok_or_else(|| check::unknown(&key.field("order"), "order", name, &Order::NAMES))?,
    };
    let seed = raw.seed.unwrap_or_else(|| draw::derive(team.run_seed, tag::SWITCHING));
    Ok(Switching { preset, graphs, dwell, order, seed })
}

fn schedule(key: &Key, raw: &[RawScheduleEntry], directed: bool, team: &Team) -> Checked<Schedule> {
    if raw.is_empty() {
        return Err(key.problem("must list at least one entry ({ from = 1, links = [...] })"));
    }
    let mut entries: Vec<ScheduleEntry> = Vec::with_capacity(raw.len());
    for (i, e) in raw.iter().enumerate() {
        let k = key.index(i);
        if team.steps_overridden && e.from > i64::from(team.steps) {
            break;
        }
        let from = to_u32(check::int_in(&k.field("from"), e.from, 1, i64::from(team.steps))?);
        match entries.last() {
            None if from != 1 => {
                return Err(k.field("from").problem(format!(
                    "must be 1 in the first entry (every step needs its links), got {from}"
                )))
            }
            Some(prev) if from <= prev.from => {
                return Err(k.field("from").problem(format!(
                    "must be later than the previous entry's {}, got {from}",
                    prev.from
                )))
            }
            _ => {}
        }
        let links = link_list(&k.field("links"), &e.links, team.n, directed)?;
        entries.push(ScheduleEntry { from, links: directions(&links, directed) });
    }
    Ok(Schedule { schedule: entries })
}

/// Links as written, each between two robots of `n`, none listed twice
/// (`[a, b]` and `[b, a]` are the same link unless `directed`).
fn link_list(key: &Key, list: &[[i64; 2]], n: usize, directed: bool) -> Checked<Vec<[AgentId; 2]>> {
    let mut seen = BTreeSet::new();
    let mut links = Vec::with_capacity(list.len());
    for (i, &l) in list.iter().enumerate() {
        let k = key.index(i);
        let [a, b] = check::link(&k, l, n)?;
        let id = if directed { (a, b) } else { (a.min(b), a.max(b)) };
        if !seen.insert(id) {
            return Err(k.problem(format!("link {a}-{b} is listed twice")));
        }
        links.push([a, b]);
    }
    Ok(links)
}

/// Links as directed ones: both directions of each unless `directed`.
fn directions(links: &[[AgentId; 2]], directed: bool) -> Vec<[AgentId; 2]> {
    if directed {
        return links.to_vec();
    }
    links.iter().flat_map(|&[a, b]| [[a, b], [b, a]]).collect()
}

fn to_u32(v: i64) -> u32 {
    u32::try_from(v).expect("range-checked to fit u32")
}
