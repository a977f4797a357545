//! summary.md's planning section: PLANNING.md's measures, one row per
//! planned robot (per trial, for a folder of trials: "never detected"
//! does not average).

use std::fmt::Write as _;

use super::plan_facts;
use record::load::Plans;
use record::summary::PlanAgentSummary;
use record::Loaded;

/// Appends the section when any record has planned robots.
pub fn render(out: &mut String, records: &[Loaded]) {
    let with: Vec<(usize, &Plans)> =
        records.iter().enumerate().filter_map(|(i, r)| Some((i, r.plans.as_ref()?))).collect();
    if with.is_empty() {
        return;
    }
    let trials = records.len() > 1;
    let _ = writeln!(out, "## Planning\n");
    let source = if with.iter().all(|(_, p)| p.summary.as_ref().is_some_and(|s| !s.is_empty())) {
        "summary.json's `planning`"
    } else {
        "plans.csv where the run wrote no summary"
    };
    let _ = writeln!(
        out,
        "Per planned robot ({source}): the first step its sensor detected the target, the step its \
         estimate was localised, the fraction of steps with the target detected from the first \
         detection on, the least distance to an obstacle's boundary, the solver's time per step \
         (median and 99th percentile), the fallbacks taken, and the final error of the planner's own \
         estimate.\n"
    );
    let trial_col = if trials { "| trial " } else { "" };
    let _ = writeln!(
        out,
        "{trial_col}| robot | planner | first detection | localised | in view after detection | min clearance [m] | solve median [us] | solve p99 [us] | fallbacks | final error [m] |"
    );
    let _ = writeln!(out, "{}|---|---|---:|---:|---:|---:|---:|---:|---:|---:|", if trials { "|---:" } else { "" });
    for (i, plans) in with {
        for f in plan_facts::facts(plans) {
            let planner = plans.rows.iter().find(|r| r.agent == f.agent).map_or("-", |r| r.planner.as_str());
            let trial = if trials { format!("| {i} ") } else { String::new() };
            let _ = writeln!(out, "{trial}{}", row(&f, planner));
        }
    }
    out.push('\n');
}

/// One robot's cells, from "| robot |" on.
fn row(f: &PlanAgentSummary, planner: &str) -> String {
    let step = |s: Option<u32>| s.map_or_else(|| "never".to_owned(), |s| s.to_string());
    let opt = |v: Option<f64>, fmt: fn(f64) -> String| v.filter(|v| v.is_finite()).map_or_else(|| "-".to_owned(), fmt);
    let us = |v: Option<u32>| v.map_or_else(|| "-".to_owned(), |v| v.to_string());
    format!(
        "| {} | {planner} | {} | {} | {} | {} | {} | {} | {} | {} |",
        f.agent,
        step(f.first_detection),
        step(f.localised_at),
        opt(f.in_view_after_detection, |v| format!("{:.0}%", 100.0 * v)),
        opt(f.min_clearance, |v| format!("{v:.3}")),
        us(f.solve_us_median),
        us(f.solve_us_p99),
        f.fallbacks,
        opt(f.final_error, |v| format!("{v:.3}")),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_says_never_and_dash_for_what_did_not_happen() {
        let f = PlanAgentSummary {
            agent: 1,
            first_detection: Some(12),
            localised_at: None,
            in_view_after_detection: Some(0.875),
            min_clearance: None,
            solve_us_median: Some(900),
            solve_us_p99: Some(4100),
            fallbacks: 2,
            final_error: Some(0.5),
        };
        assert_eq!(row(&f, "tracking"), "| 1 | tracking | 12 | never | 88% | - | 900 | 4100 | 2 | 0.500 |");
    }
}
