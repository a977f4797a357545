//! Scoring against the truth as the run goes: what `summary.json` and the
//! final table say. The figures are `record::figures`'s, fed the same rows
//! the record holds, so the report computes them from the files alike.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use protocol::agent_to_orchestrator::{Estimate, Inbox, Report};
use protocol::{AgentId, Step};
use record::figures::Tally;
use record::summary::{EstimatorSummary, LostAgent, MessageSummary, PlanningSummary, Summary, TopologySummary};
use record::{estimates, topology, EstimateRow};
use serde_json::Value;

pub mod planning;

use crate::links::{fjsc, LinkSet};
use record::{CF, CF_AGENT};
use crate::scenario::Scenario;
use crate::world::WorldState;

#[derive(Debug, Clone)]
pub struct Lost {
    pub agent: AgentId,
    pub step: Step,
    pub code: Option<i32>,
    pub signal: Option<i32>,
}

#[derive(Debug, Clone, Default)]
pub struct Scoreboard {
    /// Every agent's estimators and CF, from the rows the record holds.
    tally: Tally,
    lost: Vec<Lost>,
    estimators: Vec<String>,
    /// What the agents' inboxes did with every message, summed.
    inbox: Inbox,
    /// The link set of every step, for the connectivity figures.
    links: Vec<LinkSet>,
    /// Planned robots' measures.
    pub plans: planning::PlanScores,
}

/// The `estimates.csv` rows of `estimates` of one agent (or CF) at `k`,
/// those of a target without a truth left out.
fn rows<'a>(
    k: Step,
    agent: i64,
    estimates: impl Iterator<Item = &'a Estimate>,
    state: &WorldState,
) -> Vec<estimates::Row> {
    estimates
        .filter_map(|e| {
            let truth = *state.targets.get(usize::from(e.target))?;
            Some(EstimateRow::new(k, agent, e.estimator.name(), e, truth).row())
        })
        .collect()
}

impl Scoreboard {
    pub fn new(scenario: &Scenario) -> Self {
        let mut estimators: Vec<String> = scenario.estimators.iter().map(|e| e.name().to_owned()).collect();
        estimators.push(CF.to_owned());
        Self { estimators, ..Self::default() }
    }

    pub fn step(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, state: &WorldState, links: &LinkSet) {
        self.links.push(links.clone());
        let mut step_rows = Vec::new();
        for (agent, report) in reports {
            let i = &report.inbox;
            self.inbox.accepted += i.accepted;
            self.inbox.link_down += i.link_down;
            self.inbox.undecodable += i.undecodable;
            self.inbox.foreign_swarm += i.foreign_swarm;
            self.inbox.wrong_sender += i.wrong_sender;
            self.inbox.wrong_step += i.wrong_step;
            self.inbox.invalid += i.invalid;
            self.inbox.never_came += i.never_came;
            // The scenario's estimators only, as the summary lists them.
            let listed = report.estimates.iter().filter(|e| self.estimators.iter().any(|n| n == e.estimator.name()));
            step_rows.extend(rows(k, i64::from(*agent), listed, state));
        }
        let link_rows: Vec<topology::Row> =
            links.edges().into_iter().map(|(from, to)| topology::Row { step: k, from, to }).collect();
        self.tally.step(k, &link_rows, &step_rows);
    }

    pub fn cf(&mut self, k: Step, estimates: &[Estimate], state: &WorldState) {
        let mut cf = rows(k, CF_AGENT, estimates.iter(), state);
        // CF's estimates are recorded under the name `cf`.
        for r in &mut cf {
            r.estimator = CF.to_owned();
        }
        self.tally.step(k, &[], &cf);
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
        self.summary_record(steps_completed, wall_time_s).to_json()
    }

    /// [`Self::summary`] as its type.
    pub fn summary_record(&self, steps_completed: Step, wall_time_s: f64) -> Summary {
        let estimators = self
            .estimators
            .iter()
            .map(|name| (name.clone(), EstimatorSummary::from(&self.tally.estimator(name, steps_completed))))
            .collect();
        let agents_lost = self
            .lost
            .iter()
            .map(|l| LostAgent { agent: l.agent, step: l.step, code: l.code, signal: l.signal })
            .collect();
        Summary {
            estimators,
            wall_time_s: Some(wall_time_s),
            steps_completed,
            agents_lost,
            // Definition 1: the smallest T such that the union of every T
            // consecutive link sets is strongly connected.
            topology: Some(TopologySummary {
                frequently_jointly_strongly_connected: Some(fjsc::is_fjsc(&self.links)),
                interval_bound_t_u: fjsc::interval_bound(&self.links),
                dissemination_bound_n_t_u: fjsc::dissemination_bound(&self.links),
            }),
            messages: Some(MessageSummary {
                accepted: u64::from(self.inbox.accepted),
                dropped_link_down: u64::from(self.inbox.link_down),
                rejected: u64::from(self.inbox.rejected()),
                never_came: u64::from(self.inbox.never_came),
            }),
            planning: (!self.plans.is_empty()).then(|| PlanningSummary { agents: self.plans.summary_agents() }),
        }
    }

    /// The table printed at the end of a run.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:>6}  {:<10} {:>6} {:>15} {:>16} {:>16} {:>14}",
            "agent", "estimator", "step", "MAP error [m]", "entropy [nats]", "bytes/link/step", "peak CB pairs"
        );
        let mut rows: Vec<(&str, i64, &record::figures::AgentTally)> = self.tally.agents().collect();
        // Agents in id order, each with its estimators; CF last.
        rows.sort_by_key(|(name, agent, _)| (*agent == CF_AGENT, *agent, name.to_string()));
        for (name, agent, l) in rows {
            let who = if agent == CF_AGENT { "CF".to_owned() } else { agent.to_string() };
            let bytes = match l.bytes_per_link_step() {
                Some(b) if agent != CF_AGENT => format!("{b:.1}"),
                _ => "-".to_owned(),
            };
            let cb = if agent == CF_AGENT { "-".to_owned() } else { l.peak_cb_pairs.to_string() };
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
