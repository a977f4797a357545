//! Scoring against the truth as the run goes: what `summary.json` and the
//! final table say.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use protocol::agent_to_orchestrator::{Estimate, Inbox, Report};
use protocol::{AgentId, Step};
use serde_json::{json, Value};

pub mod planning;

use crate::links::{fjsc, LinkSet};
use record::{CF, CF_AGENT};
use crate::scenario::Scenario;
use crate::world::WorldState;

/// The latest step one agent's estimator reported, averaged over targets.
#[derive(Debug, Clone, Default)]
struct Latest {
    step: Step,
    error: f64,
    entropy: f64,
    sent_bytes: u64,
    link_steps: u64,
    peak_cb_pairs: u32,
}

#[derive(Debug, Clone)]
pub struct Lost {
    pub agent: AgentId,
    pub step: Step,
    pub code: Option<i32>,
    pub signal: Option<i32>,
}

#[derive(Debug, Clone, Default)]
pub struct Scoreboard {
    /// Keyed by (estimator, agent); CF is agent -1.
    latest: BTreeMap<(String, i64), Latest>,
    lost: Vec<Lost>,
    estimators: Vec<String>,
    /// What the agents' inboxes did with every message, summed.
    inbox: Inbox,
    /// The link set of every step, for the connectivity figures.
    links: Vec<LinkSet>,
    /// Planned robots' measures.
    pub plans: planning::PlanScores,
}

fn mean_error_entropy<'a>(estimates: impl Iterator<Item = &'a Estimate>, state: &WorldState) -> (f64, f64) {
    let (mut error, mut entropy, mut n) = (0.0, 0.0, 0.0);
    for e in estimates {
        if let Some(truth) = state.targets.get(usize::from(e.target)) {
            error += e.map.dist(*truth);
            entropy += e.entropy;
            n += 1.0;
        }
    }
    if n > 0.0 {
        (error / n, entropy / n)
    } else {
        (f64::NAN, f64::NAN)
    }
}

impl Scoreboard {
    pub fn new(scenario: &Scenario) -> Self {
        let mut estimators: Vec<String> = scenario.estimators.iter().map(|e| e.name().to_owned()).collect();
        estimators.push(CF.to_owned());
        Self { estimators, ..Self::default() }
    }

    pub fn step(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, state: &WorldState, links: &LinkSet) {
        self.links.push(links.clone());
        for (agent, report) in reports {
            let i = &report.inbox;
            self.inbox.accepted += i.accepted;
            self.inbox.link_down += i.link_down;
            self.inbox.undecodable += i.undecodable;
            self.inbox.foreign_swarm += i.foreign_swarm;
            self.inbox.wrong_sender += i.wrong_sender;
            self.inbox.wrong_step += i.wrong_step;
            self.inbox.invalid += i.invalid;
            let out_links = links.out_neighbours(*agent).len() as u64;
            for name in self.estimators.iter().filter(|n| n.as_str() != CF) {
                let mine: Vec<&Estimate> = report.estimates.iter().filter(|e| e.estimator.name() == name).collect();
                let Some(first) = mine.first() else { continue };
                let (error, entropy) = mean_error_entropy(mine.iter().copied(), state);
                let entry = self.latest.entry((name.clone(), i64::from(*agent))).or_default();
                entry.step = k;
                entry.error = error;
                entry.entropy = entropy;
                // Every target's estimate carries the same buffer figures.
                entry.sent_bytes += u64::from(first.sent_bytes);
                entry.link_steps += out_links;
                entry.peak_cb_pairs = entry.peak_cb_pairs.max(first.cb_pairs);
            }
        }
    }

    pub fn cf(&mut self, k: Step, estimates: &[Estimate], state: &WorldState) {
        let (error, entropy) = mean_error_entropy(estimates.iter(), state);
        let entry = self.latest.entry((CF.to_owned(), CF_AGENT)).or_default();
        entry.step = k;
        entry.error = error;
        entry.entropy = entropy;
    }

    pub fn lost(&mut self, agent: AgentId, step: Step, code: Option<i32>, signal: Option<i32>) {
        self.lost.push(Lost { agent, step, code, signal });
    }

    pub fn agents_lost(&self) -> &[Lost] {
        &self.lost
    }

    /// `summary.json` (RECORD.md): per estimator the final mean error and
    /// entropy over the agents that reported the last completed step, mean
    /// bytes per link per step, peak CB pairs.
    pub fn summary(&self, steps_completed: Step, wall_time_s: f64) -> Value {
        let mut estimators = serde_json::Map::new();
        for name in &self.estimators {
            let rows: Vec<&Latest> = self
                .latest
                .iter()
                .filter(|((n, _), _)| n == name)
                .map(|(_, l)| l)
                .collect();
            let fin: Vec<&&Latest> = rows.iter().filter(|l| l.step == steps_completed).collect();
            let mean = |f: fn(&Latest) -> f64| {
                if fin.is_empty() {
                    Value::Null
                } else {
                    json!(fin.iter().map(|l| f(l)).sum::<f64>() / fin.len() as f64)
                }
            };
            let sent: u64 = rows.iter().map(|l| l.sent_bytes).sum();
            let link_steps: u64 = rows.iter().map(|l| l.link_steps).sum();
            estimators.insert(
                name.clone(),
                json!({
                    "final_mean_error": mean(|l| l.error),
                    "final_mean_entropy": mean(|l| l.entropy),
                    "mean_bytes_per_link_per_step": if link_steps > 0 { json!(sent as f64 / link_steps as f64) } else { json!(0.0) },
                    "peak_cb_pairs": rows.iter().map(|l| l.peak_cb_pairs).max().unwrap_or(0),
                    "agents_at_final_step": fin.len(),
                }),
            );
        }
        let lost: Vec<Value> = self
            .lost
            .iter()
            .map(|l| json!({ "agent": l.agent, "step": l.step, "code": l.code, "signal": l.signal }))
            .collect();
        let mut v = json!({
            "estimators": estimators,
            "wall_time_s": wall_time_s,
            "steps_completed": steps_completed,
            "agents_lost": lost,
            "topology": {
                // Definition 1: the smallest T such that the union of every
                // T consecutive link sets is strongly connected.
                "frequently_jointly_strongly_connected": fjsc::is_fjsc(&self.links),
                "interval_bound_t_u": fjsc::interval_bound(&self.links),
                "dissemination_bound_n_t_u": fjsc::dissemination_bound(&self.links),
            },
            "messages": {
                "accepted": self.inbox.accepted,
                "dropped_link_down": self.inbox.link_down,
                "rejected": self.inbox.rejected(),
            },
        });
        if !self.plans.is_empty() {
            v["planning"] = self.plans.summary();
        }
        v
    }

    /// The table printed at the end of a run.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:>6}  {:<10} {:>6} {:>15} {:>16} {:>16} {:>14}",
            "agent", "estimator", "step", "MAP error [m]", "entropy [nats]", "bytes/link/step", "peak CB pairs"
        );
        let mut rows: Vec<(&(String, i64), &Latest)> = self.latest.iter().collect();
        // Agents in id order, each with its estimators; CF last.
        rows.sort_by_key(|((name, agent), _)| (*agent == CF_AGENT, *agent, name.clone()));
        for ((name, agent), l) in rows {
            let who = if *agent == CF_AGENT { "CF".to_owned() } else { agent.to_string() };
            let bytes = if *agent == CF_AGENT || l.link_steps == 0 {
                "-".to_owned()
            } else {
                format!("{:.1}", l.sent_bytes as f64 / l.link_steps as f64)
            };
            let cb = if *agent == CF_AGENT { "-".to_owned() } else { l.peak_cb_pairs.to_string() };
            let _ = writeln!(
                out,
                "{who:>6}  {name:<10} {:>6} {:>15.3} {:>16.3} {bytes:>16} {cb:>14}",
                l.step, l.error, l.entropy
            );
        }
        for l in &self.lost {
            let how = match (l.code, l.signal) {
                (_, Some(s)) => format!("killed by signal {s}"),
                (Some(c), None) => format!("exit code {c}"),
                (None, None) => "unknown status".to_owned(),
            };
            let _ = writeln!(out, "agent {} lost at step {} ({how})", l.agent, l.step);
        }
        out.push_str(&self.plans.table());
        out
    }
}
