//! The numbers the plots and the summary show, computed from a record's
//! rows, and their average over trials. Every curve is a map from step to
//! value, so records of different lengths (a trial cut short, an agent
//! lost) average step by step over the records that have that step. The
//! summary's final figures are `record::figures`'s, as `summary.json`'s.

use std::collections::BTreeMap;

use record::figures::Tally;
use record::Loaded;

use super::CF;

/// A curve of one record: step -> value.
pub type Curve = BTreeMap<u32, f64>;

/// One agent's estimator, or CF (`agent == -1`, estimator `cf`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct AgentKey {
    pub estimator: String,
    pub agent: i64,
}

impl AgentKey {
    pub fn is_cf(&self) -> bool {
        self.estimator == CF
    }

    /// The legend text: "fifo 0", "lifo 3" or "CF".
    pub fn label(&self) -> String {
        if self.is_cf() {
            "CF".to_owned()
        } else {
            format!("{} {}", self.estimator, self.agent)
        }
    }
}

/// What is plotted against the step for each agent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// MAP error [m].
    Error,
    /// Entropy of the PDF [nats].
    Entropy,
}

/// `metric` of every agent's estimator and of CF, per step: of `target`
/// alone, or (None) the mean over the targets, as `summary.json` averages.
pub fn per_agent(record: &Loaded, metric: Metric, target: Option<u16>) -> BTreeMap<AgentKey, Curve> {
    // (sum, count) per key per step.
    let mut acc: BTreeMap<AgentKey, BTreeMap<u32, (f64, f64)>> = BTreeMap::new();
    for e in record.estimates.iter().filter(|e| target.is_none_or(|t| e.target == t)) {
        let v = match metric {
            Metric::Error => e.error,
            Metric::Entropy => e.entropy,
        };
        let key = AgentKey { estimator: e.estimator.clone(), agent: e.agent };
        let cell = acc.entry(key).or_default().entry(e.step).or_default();
        cell.0 += v;
        cell.1 += 1.0;
    }
    acc.into_iter().map(|(k, c)| (k, c.into_iter().map(|(s, (sum, n))| (s, sum / n)).collect())).collect()
}

/// The buffer figures of one (step, agent, estimator). Every target's row
/// carries the same ones, so the first row stands for all.
struct Buffer {
    cb_pairs: u32,
    sent_bytes: u32,
}

fn buffers(record: &Loaded) -> BTreeMap<(String, u32, i64), Buffer> {
    let mut out = BTreeMap::new();
    for e in record.estimates.iter().filter(|e| e.estimator != CF) {
        out.entry((e.estimator.clone(), e.step, e.agent))
            .or_insert(Buffer { cb_pairs: e.cb_pairs, sent_bytes: e.sent_bytes });
    }
    out
}

/// Out-degree of each agent at each step, from `topology.csv`.
pub fn out_degrees(record: &Loaded) -> BTreeMap<(u32, i64), u32> {
    let mut out = BTreeMap::new();
    for l in &record.topology {
        *out.entry((l.step, i64::from(l.from))).or_default() += 1;
    }
    out
}

/// Bytes sent per link per step, per estimator: each agent's `sent_bytes`
/// over its out-degree at that step, averaged over the agents that had a
/// link up (with none, bytes per link is undefined, so they are left out).
pub fn bytes_per_link(record: &Loaded) -> BTreeMap<String, Curve> {
    let degrees = out_degrees(record);
    let mut acc: BTreeMap<String, BTreeMap<u32, (f64, f64)>> = BTreeMap::new();
    for ((est, step, agent), b) in buffers(record) {
        let d = degrees.get(&(step, agent)).copied().unwrap_or(0);
        let cell = acc.entry(est).or_default().entry(step).or_default();
        if d > 0 {
            cell.0 += f64::from(b.sent_bytes) / f64::from(d);
            cell.1 += 1.0;
        }
    }
    acc.into_iter()
        .map(|(k, c)| (k, c.into_iter().filter(|(_, (_, n))| *n > 0.0).map(|(s, (sum, n))| (s, sum / n)).collect()))
        .collect()
}

/// CB size in pairs per step per estimator: (max over agents, mean over
/// agents).
pub fn cb_pairs(record: &Loaded) -> (BTreeMap<String, Curve>, BTreeMap<String, Curve>) {
    let mut acc: BTreeMap<String, BTreeMap<u32, (f64, f64, f64)>> = BTreeMap::new();
    for ((est, step, _), b) in buffers(record) {
        let cell = acc.entry(est).or_default().entry(step).or_insert((f64::NEG_INFINITY, 0.0, 0.0));
        let v = f64::from(b.cb_pairs);
        cell.0 = cell.0.max(v);
        cell.1 += v;
        cell.2 += 1.0;
    }
    let mut max = BTreeMap::new();
    let mut mean = BTreeMap::new();
    for (est, steps) in acc {
        max.insert(est.clone(), steps.iter().map(|(s, c)| (*s, c.0)).collect());
        mean.insert(est, steps.iter().map(|(s, c)| (*s, c.1 / c.2)).collect());
    }
    (max, mean)
}

/// One estimator's line in the summary table.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorFacts {
    pub estimator: String,
    /// Mean over the agents that reported the last step (each agent's
    /// error averaged over targets), as in `summary.json`.
    pub final_error: f64,
    pub final_entropy: f64,
    /// Total bytes sent over total agent-link-steps, as in `summary.json`;
    /// None for CF, which sends nothing.
    pub bytes_per_link_step: Option<f64>,
    /// None for CF, which has no buffer.
    pub peak_cb_pairs: Option<u32>,
    pub agents_at_final_step: usize,
}

/// The summary table of one record: the scenario's estimators in order,
/// then CF. "Final" is the last step with an estimate.
pub fn facts(record: &Loaded) -> Vec<EstimatorFacts> {
    let last = record.last_step();
    let tally = Tally::of_rows(&record.topology, &record.estimates);
    let mut names = record.estimators();
    names.push(CF.to_owned());
    names
        .into_iter()
        .map(|name| {
            let f = tally.estimator(&name, last);
            // CF sends nothing and has no buffer; nor has an estimator
            // without rows.
            let buffered = name != CF && f.agents > 0;
            EstimatorFacts {
                final_error: f.final_mean_error.unwrap_or(f64::NAN),
                final_entropy: f.final_mean_entropy.unwrap_or(f64::NAN),
                bytes_per_link_step: buffered.then_some(f.mean_bytes_per_link_per_step),
                peak_cb_pairs: buffered.then_some(f.peak_cb_pairs),
                agents_at_final_step: f.agents_at_final_step,
                estimator: name,
            }
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The summary tables of several trials averaged, estimator by estimator
/// (peak CB pairs: the peak over trials).
pub fn average_facts(per_trial: &[Vec<EstimatorFacts>]) -> Vec<EstimatorFacts> {
    let Some(first) = per_trial.first() else { return Vec::new() };
    first
        .iter()
        .map(|f| {
            let same: Vec<&EstimatorFacts> =
                per_trial.iter().filter_map(|t| t.iter().find(|g| g.estimator == f.estimator)).collect();
            let avg = |g: fn(&EstimatorFacts) -> f64| mean(&same.iter().map(|f| g(f)).collect::<Vec<_>>());
            let bytes: Vec<f64> = same.iter().filter_map(|f| f.bytes_per_link_step).collect();
            EstimatorFacts {
                estimator: f.estimator.clone(),
                final_error: avg(|f| f.final_error),
                final_entropy: avg(|f| f.final_entropy),
                bytes_per_link_step: (!bytes.is_empty()).then(|| mean(&bytes)),
                peak_cb_pairs: same.iter().filter_map(|f| f.peak_cb_pairs).max(),
                agents_at_final_step: same.iter().map(|f| f.agents_at_final_step).min().unwrap_or(0),
            }
        })
        .collect()
}

/// A curve averaged over records: at each step, the mean and standard
/// deviation over the records that have that step.
#[derive(Debug, Clone, PartialEq)]
pub struct Averaged {
    pub steps: Vec<u32>,
    pub mean: Vec<f64>,
    /// Sample standard deviation (0 where only one record has the step).
    pub sd: Vec<f64>,
    /// The largest number of records behind any step.
    pub n: usize,
}

impl Averaged {
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.steps.iter().zip(&self.mean).map(|(s, m)| (f64::from(*s), *m))
    }
}

/// Averages, key by key, the curves of several records (one map per
/// record). A key missing from a record is left out of its mean.
pub fn average<K: Ord + Clone>(records: &[BTreeMap<K, Curve>]) -> BTreeMap<K, Averaged> {
    let mut by_key: BTreeMap<K, BTreeMap<u32, Vec<f64>>> = BTreeMap::new();
    for curves in records {
        for (k, c) in curves {
            let steps = by_key.entry(k.clone()).or_default();
            for (s, v) in c {
                steps.entry(*s).or_default().push(*v);
            }
        }
    }
    by_key
        .into_iter()
        .map(|(k, steps)| {
            let mut a = Averaged { steps: Vec::new(), mean: Vec::new(), sd: Vec::new(), n: 0 };
            for (s, vs) in steps {
                let m = mean(&vs);
                let sd = if vs.len() > 1 {
                    (vs.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (vs.len() - 1) as f64).sqrt()
                } else {
                    0.0
                };
                a.n = a.n.max(vs.len());
                a.steps.push(s);
                a.mean.push(m);
                a.sd.push(sd);
            }
            (k, a)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use record::estimates::Row as EstimateRow;
    use record::topology::Row as LinkRow;
    use record::Loaded;

    fn row(step: u32, agent: i64, estimator: &str, target: u16, error: f64, cb: u32, sent: u32) -> EstimateRow {
        EstimateRow {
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

    fn record(estimates: Vec<EstimateRow>, topology: Vec<LinkRow>) -> Loaded {
        let run = serde_json::json!({
            "name": "t", "steps": 2, "estimators": ["fifo"], "agents": [], "targets": [],
            "grid": { "x_min": 0.0, "x_max": 1.0, "y_min": 0.0, "y_max": 1.0, "nx": 1, "ny": 1 },
        });
        Loaded {
            dir: "rec".into(),
            run: serde_json::from_value(run).unwrap(),
            summary: None,
            truth: Vec::new(),
            robots: Vec::new(),
            topology,
            estimates,
            events: Vec::new(),
            pdfs: Default::default(),
            plans: None,
        }
    }

    fn link(step: u32, from: u16, to: u16) -> LinkRow {
        LinkRow { step, from, to }
    }

    #[test]
    fn per_agent_averages_targets_or_picks_one() {
        let r = record(vec![row(1, 0, "fifo", 0, 1.0, 0, 0), row(1, 0, "fifo", 1, 3.0, 0, 0)], vec![]);
        let key = AgentKey { estimator: "fifo".into(), agent: 0 };
        assert_eq!(per_agent(&r, Metric::Error, None)[&key][&1], 2.0);
        assert_eq!(per_agent(&r, Metric::Error, Some(1))[&key][&1], 3.0);
        assert_eq!(per_agent(&r, Metric::Entropy, Some(0))[&key][&1], 10.0);
    }

    #[test]
    fn bytes_per_link_divides_by_out_degree_and_skips_isolated_agents() {
        // Step 1: agent 0 sends 100 bytes on two links, agent 1 sends 30 on
        // one, agent 2 has no link. Per link: 50 and 30, mean 40.
        let r = record(
            vec![
                row(1, 0, "fifo", 0, 0.0, 0, 100),
                row(1, 0, "fifo", 1, 0.0, 0, 100), // second target: same buffer
                row(1, 1, "fifo", 0, 0.0, 0, 30),
                row(1, 2, "fifo", 0, 0.0, 0, 0),
            ],
            vec![link(1, 0, 1), link(1, 0, 2), link(1, 1, 0)],
        );
        assert_eq!(bytes_per_link(&r)["fifo"][&1], 40.0);
        // The summary's figure: 130 bytes over 3 agent-links.
        let f = &facts(&r)[0];
        assert_eq!(f.bytes_per_link_step, Some(130.0 / 3.0));
    }

    #[test]
    fn cb_pairs_max_and_mean_over_agents() {
        let r = record(vec![row(1, 0, "fifo", 0, 0.0, 4, 0), row(1, 1, "fifo", 0, 0.0, 2, 0)], vec![]);
        let (max, mean) = cb_pairs(&r);
        assert_eq!(max["fifo"][&1], 4.0);
        assert_eq!(mean["fifo"][&1], 3.0);
    }

    #[test]
    fn facts_take_the_last_step_and_put_cf_last() {
        let r = record(
            vec![
                row(1, 0, "fifo", 0, 9.0, 1, 10),
                row(2, 0, "fifo", 0, 1.0, 5, 10),
                row(2, 1, "fifo", 0, 3.0, 2, 10),
                row(2, -1, "cf", 0, 0.5, 0, 0),
            ],
            vec![],
        );
        let f = facts(&r);
        assert_eq!(f.iter().map(|f| f.estimator.as_str()).collect::<Vec<_>>(), ["fifo", "cf"]);
        assert_eq!(f[0].final_error, 2.0);
        assert_eq!(f[0].agents_at_final_step, 2);
        assert_eq!(f[0].peak_cb_pairs, Some(5));
        assert_eq!(f[1].final_error, 0.5);
        assert_eq!(f[1].bytes_per_link_step, None);
        assert_eq!(f[1].peak_cb_pairs, None);
    }

    #[test]
    fn average_is_per_step_over_the_records_that_have_it() {
        let a: BTreeMap<&str, Curve> = [("x", [(1, 1.0), (2, 2.0)].into())].into();
        let b: BTreeMap<&str, Curve> = [("x", [(1, 3.0)].into())].into();
        let avg = average(&[a, b]);
        let x = &avg["x"];
        assert_eq!(x.steps, [1, 2]);
        assert_eq!(x.mean, [2.0, 2.0]);
        // Sample s.d. of {1, 3} is sqrt(2); one value has none.
        assert!((x.sd[0] - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(x.sd[1], 0.0);
        assert_eq!(x.n, 2);
    }

    #[test]
    fn labels() {
        assert_eq!(AgentKey { estimator: "lifo".into(), agent: 3 }.label(), "lifo 3");
        assert_eq!(AgentKey { estimator: "cf".into(), agent: -1 }.label(), "CF");
    }
}
