//! `report/summary.md`: the run's facts and one row per estimator, with
//! error and entropy relative to CF, and the figures listed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::metrics::EstimatorFacts;
use record::summary::LostAgent;
use record::Loaded;
use super::CF;

/// Events that every healthy run has; the summary counts the others.
const ROUTINE_EVENTS: [&str; 2] = ["agent_start", "agent_ready"];

/// Renders the summary of `records` (one, or the trials of a folder):
/// `table` is their (averaged) facts, `bound` the Corollary 4 bound drawn
/// in `cb_size.svg`, `figures` (file name, what it shows) in order.
pub fn render(
    records: &[Loaded],
    table: &[EstimatorFacts],
    bound: Option<u64>,
    figures: &[(String, String)],
) -> String {
    let mut out = String::new();
    let Some(first) = records.first() else { return out };
    let name = &first.run.name;
    let _ = writeln!(out, "# Report: {name}\n");
    facts(&mut out, records, bound);
    estimators(&mut out, records, table);
    super::plan_summary::render(&mut out, records);
    super::people::render(&mut out, &records.iter().map(|r| r.dir.as_path()).collect::<Vec<_>>());
    super::tasks_summary::render(&mut out, records);
    events(&mut out, records);
    let _ = writeln!(out, "## Figures\n");
    for (file, what) in figures {
        let _ = writeln!(out, "- [{file}]({file}): {what}");
    }
    out
}

fn facts(out: &mut String, records: &[Loaded], bound: Option<u64>) {
    let first = &records[0];
    let run = &first.run;
    let _ = writeln!(out, "| fact | value |\n|---|---|");
    let _ = writeln!(out, "| scenario | {} |", run.name);
    if records.len() > 1 {
        let _ = writeln!(out, "| trials | {} (seeds {}) |", records.len(), join(records.iter().map(|r| r.run.seed)));
    } else {
        let _ = writeln!(out, "| seed | {} |", run.seed);
    }
    let completed = records.iter().map(|r| r.summary.as_ref().map_or(r.last_step(), |s| s.steps_completed));
    let _ = writeln!(out, "| steps | {} completed of {} |", join(distinct(completed)), run.steps);
    let _ = writeln!(out, "| agents | {} (estimators {}) |", run.agents.len(), first.estimators().join(", "));
    let _ = writeln!(out, "| targets | {} |", run.targets.len());
    let _ = writeln!(
        out,
        "| grid | {} x {} cells over [{}, {}] x [{}, {}] m |",
        run.grid.nx, run.grid.ny, run.grid.x_min, run.grid.x_max, run.grid.y_min, run.grid.y_max
    );
    let mut any_lost = false;
    for (i, r) in records.iter().enumerate() {
        let who = if records.len() > 1 { format!(" (trial {i})") } else { String::new() };
        let lost = match &r.summary {
            None => "unknown: no summary.json (the run did not finish)".to_owned(),
            Some(s) if s.agents_lost.is_empty() => continue,
            Some(s) => s.agents_lost.iter().map(lost_text).collect::<Vec<_>>().join("; "),
        };
        any_lost = true;
        let _ = writeln!(out, "| agents lost{who} | {lost} |");
    }
    if !any_lost {
        let _ = writeln!(out, "| agents lost | none |");
    }
    let topo: Vec<_> = records.iter().filter_map(|r| r.summary.as_ref()?.topology.clone()).collect();
    if !topo.is_empty() {
        let t_u = distinct(topo.iter().map(|t| t.interval_bound_t_u));
        let fjsc = topo.iter().all(|t| t.frequently_jointly_strongly_connected == Some(true));
        let _ = writeln!(
            out,
            "| T_u | {} ({}frequently jointly strongly connected) |",
            join(t_u.iter().map(|v| or_none(*v))),
            if fjsc { "" } else { "not always " }
        );
        let n_t_u = distinct(topo.iter().map(|t| t.dissemination_bound_n_t_u));
        let _ = writeln!(
            out,
            "| N T_u (Theorem 2: steps for a pair to reach every robot) | {} |",
            join(n_t_u.iter().map(|v| or_none(*v)))
        );
    }
    if let Some(b) = bound {
        let _ = writeln!(out, "| 2N(N-1)T_u (Corollary 4: CB size bound) | {b} pairs |");
    }
    if let [r] = records {
        if let Some(m) = r.summary.as_ref().and_then(|s| s.messages.as_ref()) {
            let _ = writeln!(
                out,
                "| messages | {} accepted, {} dropped (link down), {} rejected{} |",
                m.accepted,
                m.dropped_link_down,
                m.rejected,
                if m.never_came > 0 { format!(", {} never came", m.never_came) } else { String::new() }
            );
        }
        if let Some(w) = r.summary.as_ref().and_then(|s| s.wall_time_s) {
            let _ = writeln!(out, "| wall time | {w:.2} s |");
        }
    }
    out.push('\n');
}

fn lost_text(l: &LostAgent) -> String {
    let how = match (l.code, l.signal) {
        (_, Some(s)) => format!("killed by signal {s}"),
        (Some(c), None) => format!("exit code {c}"),
        (None, None) => "no exit status".to_owned(),
    };
    format!("agent {} at step {} ({how})", l.agent, l.step)
}

fn estimators(out: &mut String, records: &[Loaded], table: &[EstimatorFacts]) {
    let _ = writeln!(out, "## Estimators\n");
    let last = records.iter().map(Loaded::last_step).max().unwrap_or(0);
    let _ = writeln!(
        out,
        "Final values are at step {last}, the mean over the agents that reported it (each agent's \
         mean over targets){}. Ratios are to CF (1 is as good as centralised fusion). Bytes per \
         link per step: all bytes sent over all agent-links up, as in summary.json.\n",
        if records.len() > 1 {
            format!(", then over {} trials; peak CB pairs is the peak over trials", records.len())
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "| estimator | final mean error [m] | error / CF | final mean entropy [nats] | entropy / CF | bytes per link per step | peak CB pairs |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|");
    let cf = table.iter().find(|f| f.estimator == CF);
    for f in table {
        let ratio = |v: f64, c: Option<f64>| match c {
            Some(c) if c > 0.0 && v.is_finite() => format!("{:.2}", v / c),
            _ => "-".to_owned(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            f.estimator,
            fixed(f.final_error),
            ratio(f.final_error, cf.map(|c| c.final_error)),
            fixed(f.final_entropy),
            ratio(f.final_entropy, cf.map(|c| c.final_entropy)),
            f.bytes_per_link_step.map_or("-".to_owned(), |b| format!("{b:.1}")),
            f.peak_cb_pairs.map_or("-".to_owned(), |p| p.to_string()),
        );
    }
    out.push('\n');
}

fn fixed(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".to_owned()
    }
}

fn events(out: &mut String, records: &[Loaded]) {
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    for e in records.iter().flat_map(|r| &r.events) {
        let kind = e.get("event").and_then(|v| v.as_str()).unwrap_or("(no kind)");
        let clean_exit = kind == "agent_exit"
            && e.get("code").and_then(serde_json::Value::as_i64) == Some(0)
            && e.get("lost").and_then(serde_json::Value::as_bool) != Some(true);
        if !ROUTINE_EVENTS.contains(&kind) && !clean_exit {
            *kinds.entry(kind.to_owned()).or_default() += 1;
        }
    }
    let _ = writeln!(out, "## Events\n");
    if kinds.is_empty() {
        let _ = writeln!(out, "Nothing but agents starting and exiting cleanly (events.jsonl).\n");
    } else {
        let _ = writeln!(out, "Beyond agents starting and exiting cleanly (events.jsonl):\n");
        let _ = writeln!(out, "| event | count |\n|---|---:|");
        for (k, n) in kinds {
            let _ = writeln!(out, "| {k} | {n} |");
        }
        out.push('\n');
    }
}

fn join<T: std::fmt::Display>(items: impl IntoIterator<Item = T>) -> String {
    items.into_iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")
}

/// The distinct values, sorted, so ten trials of 50 steps say "50" once.
fn distinct<T: Ord>(v: impl IntoIterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = v.into_iter().collect();
    v.sort();
    v.dedup();
    v
}

fn or_none(v: Option<usize>) -> String {
    v.map_or("none".to_owned(), |v| v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(name: &str, error: f64, bytes: Option<f64>) -> EstimatorFacts {
        EstimatorFacts {
            estimator: name.into(),
            final_error: error,
            final_entropy: 2.0 * error,
            bytes_per_link_step: bytes,
            peak_cb_pairs: bytes.map(|_| 7),
            agents_at_final_step: 6,
        }
    }

    #[test]
    fn the_table_has_a_row_per_estimator_with_ratios_to_cf() {
        let mut out = String::new();
        estimators(&mut out, &[], &[f("fifo", 2.0, Some(100.0)), f("cf", 1.0, None)]);
        assert!(out.contains("| fifo | 2.000 | 2.00 | 4.000 | 2.00 | 100.0 | 7 |"), "{out}");
        assert!(out.contains("| cf | 1.000 | 1.00 | 2.000 | 1.00 | - | - |"), "{out}");
    }

    #[test]
    fn lost_agents_say_how() {
        let l = LostAgent { agent: 3, step: 20, code: None, signal: Some(9) };
        assert_eq!(lost_text(&l), "agent 3 at step 20 (killed by signal 9)");
    }
}
