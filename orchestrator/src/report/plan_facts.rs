//! The numbers of the planning figures and table: tr(P) and clearance
//! against the step per planned robot, and PLANNING.md's measures per
//! robot (from `summary.json`, or from `plans.csv` when the run wrote no
//! summary), computed as the scorer does.

use std::collections::BTreeMap;

use super::metrics::Curve;
use record::load::Plans;
use record::plans::Row as PlanRow;
use record::summary::PlanAgentSummary;
use crate::score::planning::percentile;

/// tr(P) per tracking robot, at the steps it has one.
pub fn trace_p(plans: &Plans) -> BTreeMap<u16, Curve> {
    curves(plans, |r| r.tr_p)
}

/// Distance to the nearest obstacle per planned robot, at the steps it has
/// one (none without obstacles).
pub fn clearance(plans: &Plans) -> BTreeMap<u16, Curve> {
    curves(plans, |r| r.clearance)
}

fn curves(plans: &Plans, value: impl Fn(&PlanRow) -> Option<f64>) -> BTreeMap<u16, Curve> {
    let mut out: BTreeMap<u16, Curve> = BTreeMap::new();
    for r in &plans.rows {
        if let Some(v) = value(r).filter(|v| v.is_finite()) {
            out.entry(r.agent).or_default().insert(r.step, v);
        }
    }
    out
}

/// The measures per planned robot: the run's own (`summary.json`) when it
/// wrote them, else computed from `plans.csv`.
pub fn facts(plans: &Plans) -> Vec<PlanAgentSummary> {
    match &plans.summary {
        Some(s) if !s.is_empty() => s.clone(),
        _ => compute(plans),
    }
}

/// The measures from `plans.csv`: first step detected and localised, the
/// fraction of steps detected from the first detection on, the least
/// clearance, nearest-rank median and p99 of the solve time, and the
/// fallbacks by the last step. The final error needs the planner's own
/// estimate against the truth, which `plans.csv` does not hold.
pub fn compute(plans: &Plans) -> Vec<PlanAgentSummary> {
    let mut rows: BTreeMap<u16, Vec<&PlanRow>> = BTreeMap::new();
    for r in &plans.rows {
        rows.entry(r.agent).or_default().push(r);
    }
    rows.into_iter()
        .map(|(agent, mut rs)| {
            rs.sort_by_key(|r| r.step);
            let first_detection = rs.iter().find(|r| r.detected).map(|r| r.step);
            let after: Vec<_> = rs.iter().filter(|r| first_detection.is_some_and(|f| r.step >= f)).collect();
            let in_view =
                (!after.is_empty()).then(|| after.iter().filter(|r| r.detected).count() as f64 / after.len() as f64);
            let mut us: Vec<u32> = rs.iter().map(|r| r.solve_us).collect();
            us.sort_unstable();
            PlanAgentSummary {
                agent,
                first_detection,
                localised_at: rs.iter().find(|r| r.localised).map(|r| r.step),
                in_view_after_detection: in_view,
                min_clearance: rs.iter().filter_map(|r| r.clearance).reduce(f64::min),
                solve_us_median: percentile(&us, 0.5),
                solve_us_p99: percentile(&us, 0.99),
                fallbacks: rs.last().map_or(0, |r| r.fallbacks),
                final_error: None,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(step: u32, agent: u16, detected: bool, clearance: f64, localised: bool) -> PlanRow {
        PlanRow {
            step,
            agent,
            planner: "search".into(),
            solve_us: 100 * step,
            fallbacks: step / 3,
            clearance: Some(clearance),
            detected,
            tr_p: None,
            localised,
            ..PlanRow::default()
        }
    }

    fn plans(rows: Vec<PlanRow>) -> Plans {
        Plans { rows, ..Plans::default() }
    }

    #[test]
    fn computed_measures_match_the_scorer() {
        // The scorer's own test case (score/planning.rs), rows out of order.
        let mut rows = vec![
            row(1, 2, false, 5.0, false),
            row(2, 2, true, 4.0, false),
            row(3, 2, false, 2.5, false),
            row(4, 2, true, 3.0, false),
            row(5, 2, true, 6.0, true),
        ];
        rows.reverse();
        let f = compute(&plans(rows));
        assert_eq!(f.len(), 1);
        let f = &f[0];
        assert_eq!(f.agent, 2);
        assert_eq!(f.first_detection, Some(2));
        assert_eq!(f.localised_at, Some(5));
        assert_eq!(f.in_view_after_detection, Some(0.75));
        assert_eq!(f.min_clearance, Some(2.5));
        assert_eq!(f.solve_us_median, Some(300));
        assert_eq!(f.solve_us_p99, Some(500));
        assert_eq!(f.fallbacks, 1);
    }

    #[test]
    fn never_detected_has_no_view_fraction() {
        let f = compute(&plans(vec![row(1, 0, false, 1.0, false), row(2, 0, false, 0.5, false)]));
        assert_eq!(f[0].first_detection, None);
        assert_eq!(f[0].in_view_after_detection, None);
        assert_eq!(f[0].localised_at, None);
        assert_eq!(f[0].min_clearance, Some(0.5));
    }

    #[test]
    fn the_summary_wins_over_computing() {
        let mut p = plans(vec![row(1, 0, true, 1.0, false)]);
        p.summary = Some(vec![PlanAgentSummary { agent: 0, final_error: Some(0.25), ..Default::default() }]);
        assert_eq!(facts(&p)[0].final_error, Some(0.25));
        p.summary = None;
        assert_eq!(facts(&p)[0].first_detection, Some(1));
    }

    #[test]
    fn curves_skip_empty_values() {
        let mut a = row(1, 0, false, 1.0, false);
        a.tr_p = Some(200.0);
        let mut b = row(2, 0, false, 2.0, false);
        b.clearance = None;
        let c = row(1, 1, false, 3.0, false);
        let p = plans(vec![a, b, c]);
        assert_eq!(trace_p(&p), [(0, [(1, 200.0)].into())].into());
        assert_eq!(clearance(&p), [(0, [(1, 1.0)].into()), (1, [(1, 3.0)].into())].into());
    }
}
