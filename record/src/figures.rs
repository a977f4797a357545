//! The final figures of a run, computed from its rows (`estimates.csv`
//! and `topology.csv`): per agent and estimator its latest error and
//! entropy, bytes sent and link-steps, peak CB pairs; per estimator the
//! final mean error and entropy, mean bytes per link per step, peak CB
//! pairs. The live score (`summary.json`) and the report both feed their
//! rows through [`Tally`], so each figure has one definition, and the same
//! rows give the same bits either way (sums run in row order).

use std::collections::BTreeMap;

use crate::{estimates, topology};

/// One agent's estimator so far (CF: agent -1, no links, no bytes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentTally {
    /// The latest step it reported.
    pub step: u32,
    /// Its error and entropy at that step, each the mean over its targets.
    pub error: f64,
    pub entropy: f64,
    /// All the `sent_bytes` it reported.
    pub sent_bytes: u64,
    /// The (link up out of it, step) pairs of the steps it reported.
    pub link_steps: u64,
    pub peak_cb_pairs: u32,
}

impl AgentTally {
    /// Its bytes per link per step; None without a link-step.
    pub fn bytes_per_link_step(&self) -> Option<f64> {
        (self.link_steps > 0).then(|| self.sent_bytes as f64 / self.link_steps as f64)
    }
}

/// One estimator's final figures (`summary.json`'s per-estimator object).
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorFigures {
    /// Mean over the agents that reported `final_step` of their error
    /// (each averaged over targets); None if none did.
    pub final_mean_error: Option<f64>,
    pub final_mean_entropy: Option<f64>,
    /// All bytes sent over all link-steps of its agents; 0 without any.
    pub mean_bytes_per_link_per_step: f64,
    /// The largest `cb_pairs` of any agent at any step; 0 without rows.
    pub peak_cb_pairs: u32,
    pub agents_at_final_step: usize,
    /// Agents with any row of this estimator.
    pub agents: usize,
}

/// The figures so far, fed one step's rows at a time.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// Keyed by (estimator, agent).
    agents: BTreeMap<(String, i64), AgentTally>,
}

/// Links out of each agent among `links`.
pub fn out_degrees(links: &[topology::Row]) -> BTreeMap<i64, u64> {
    let mut out = BTreeMap::new();
    for l in links {
        *out.entry(i64::from(l.from)).or_default() += 1;
    }
    out
}

/// One (estimator, agent)'s rows of a step, summed in row order.
#[derive(Default)]
struct StepSum<'a> {
    error: f64,
    entropy: f64,
    n: f64,
    /// Its first row: every target's row carries the same buffer figures.
    first: Option<&'a estimates::Row>,
}

impl Tally {
    /// Adds step `step`: the links up during it and estimate rows of it
    /// (one per target of each agent's estimator; an (estimator, agent)
    /// must come in one call per step).
    pub fn step<'a>(&mut self, step: u32, links: &[topology::Row], rows: impl IntoIterator<Item = &'a estimates::Row>) {
        let mut sums: BTreeMap<(&str, i64), StepSum<'a>> = BTreeMap::new();
        for r in rows {
            let s = sums.entry((r.estimator.as_str(), r.agent)).or_default();
            s.error += r.error;
            s.entropy += r.entropy;
            s.n += 1.0;
            s.first.get_or_insert(r);
        }
        let degrees = out_degrees(links);
        for ((estimator, agent), s) in sums {
            let Some(first) = s.first else { continue };
            let a = self.agents.entry((estimator.to_owned(), agent)).or_default();
            a.step = step;
            a.error = s.error / s.n;
            a.entropy = s.entropy / s.n;
            a.sent_bytes += u64::from(first.sent_bytes);
            a.link_steps += degrees.get(&agent).copied().unwrap_or(0);
            a.peak_cb_pairs = a.peak_cb_pairs.max(first.cb_pairs);
        }
    }

    /// The tally of a whole record's rows, step by step (rows of a step
    /// in file order).
    pub fn of_rows(topology: &[topology::Row], estimates: &[estimates::Row]) -> Self {
        let mut links: BTreeMap<u32, Vec<topology::Row>> = BTreeMap::new();
        for l in topology {
            links.entry(l.step).or_default().push(*l);
        }
        let mut rows: BTreeMap<u32, Vec<&estimates::Row>> = BTreeMap::new();
        for r in estimates {
            rows.entry(r.step).or_default().push(r);
        }
        let mut tally = Self::default();
        for (step, rows) in rows {
            tally.step(step, links.get(&step).map_or(&[][..], Vec::as_slice), rows);
        }
        tally
    }

    /// Every (estimator, agent) so far, by estimator name then agent.
    pub fn agents(&self) -> impl Iterator<Item = (&str, i64, &AgentTally)> {
        self.agents.iter().map(|((e, a), t)| (e.as_str(), *a, t))
    }

    /// The final figures of `estimator`, "final" being `final_step`.
    pub fn estimator(&self, estimator: &str, final_step: u32) -> EstimatorFigures {
        let rows: Vec<&AgentTally> = self.agents().filter(|(e, _, _)| *e == estimator).map(|(_, _, t)| t).collect();
        let fin: Vec<&AgentTally> = rows.iter().copied().filter(|t| t.step == final_step).collect();
        let mean = |f: fn(&AgentTally) -> f64| {
            (!fin.is_empty()).then(|| fin.iter().map(|t| f(t)).sum::<f64>() / fin.len() as f64)
        };
        let sent: u64 = rows.iter().map(|t| t.sent_bytes).sum();
        let link_steps: u64 = rows.iter().map(|t| t.link_steps).sum();
        EstimatorFigures {
            final_mean_error: mean(|t| t.error),
            final_mean_entropy: mean(|t| t.entropy),
            mean_bytes_per_link_per_step: if link_steps > 0 { sent as f64 / link_steps as f64 } else { 0.0 },
            peak_cb_pairs: rows.iter().map(|t| t.peak_cb_pairs).max().unwrap_or(0),
            agents_at_final_step: fin.len(),
            agents: rows.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(step: u32, agent: i64, estimator: &str, target: u16, error: f64, cb: u32, sent: u32) -> estimates::Row {
        estimates::Row {
            step,
            agent,
            estimator: estimator.into(),
            target,
            entropy: error * 10.0,
            error,
            cb_pairs: cb,
            sent_bytes: sent,
            ..Default::default()
        }
    }

    fn link(step: u32, from: u16, to: u16) -> topology::Row {
        topology::Row { step, from, to }
    }

    #[test]
    fn bytes_are_all_sent_over_all_link_steps() {
        // Step 1: agent 0 sends 100 bytes on two links, agent 1 sends 30 on
        // one, agent 2 has no link: 130 bytes over 3 link-steps.
        let rows = [
            row(1, 0, "fifo", 0, 0.0, 0, 100),
            row(1, 0, "fifo", 1, 0.0, 0, 100), // second target: same buffer
            row(1, 1, "fifo", 0, 0.0, 0, 30),
            row(1, 2, "fifo", 0, 0.0, 0, 0),
        ];
        let t = Tally::of_rows(&[link(1, 0, 1), link(1, 0, 2), link(1, 1, 0)], &rows);
        assert_eq!(t.estimator("fifo", 1).mean_bytes_per_link_per_step, 130.0 / 3.0);
        let per_agent: Vec<Option<f64>> = t.agents().map(|(_, _, a)| a.bytes_per_link_step()).collect();
        assert_eq!(per_agent, [Some(50.0), Some(30.0), None]);
        assert_eq!(t.estimator("cf", 1).mean_bytes_per_link_per_step, 0.0);
    }

    #[test]
    fn finals_are_of_the_agents_at_the_final_step_each_averaged_over_targets() {
        let rows = [
            row(1, 0, "fifo", 0, 9.0, 1, 10),
            row(2, 0, "fifo", 0, 1.0, 5, 10),
            row(2, 0, "fifo", 1, 3.0, 5, 10),
            row(2, 1, "fifo", 0, 4.0, 2, 10),
            row(1, 2, "fifo", 0, 7.0, 9, 10), // lost after step 1
            row(2, -1, "cf", 0, 0.5, 0, 0),
        ];
        let t = Tally::of_rows(&[], &rows);
        let f = t.estimator("fifo", 2);
        assert_eq!(f.final_mean_error, Some(3.0));
        assert_eq!(f.final_mean_entropy, Some(30.0));
        assert_eq!((f.agents_at_final_step, f.agents, f.peak_cb_pairs), (2, 3, 9));
        assert_eq!(t.estimator("cf", 2).final_mean_error, Some(0.5));
        let none = t.estimator("fifo", 3);
        assert_eq!((none.final_mean_error, none.agents_at_final_step), (None, 0));
        assert_eq!(t.estimator("lifo", 2).peak_cb_pairs, 0);
    }

    #[test]
    fn a_step_at_a_time_is_the_whole_at_once() {
        let rows = [row(1, 0, "lifo", 0, 0.1, 1, 3), row(1, 0, "lifo", 1, 0.2, 1, 3), row(2, 0, "lifo", 0, 0.7, 4, 6)];
        let links = [link(1, 0, 1), link(2, 0, 1), link(2, 0, 2)];
        let whole = Tally::of_rows(&links, &rows);
        let mut live = Tally::default();
        live.step(1, &links[..1], &rows[..2]);
        live.step(2, &links[1..], &rows[2..]);
        assert_eq!(whole.agents().collect::<Vec<_>>(), live.agents().collect::<Vec<_>>());
        let a = live.agents().next().map(|(_, _, a)| a.clone());
        let want = AgentTally { step: 2, error: 0.7, entropy: 7.0, sent_bytes: 9, link_steps: 3, peak_cb_pairs: 4 };
        assert_eq!(a, Some(want));
    }
}
