//! Chapter 5 end to end: the shipped follow configs over the 10 seeded
//! scenarios of a `--trials 10` run (section 5.4.1), measured from the
//! record's people files with the report's own tables
//! (`orchestrator::report::people`): the orderings of Tables 5.1-5.3, no
//! step closer than the safe distance to the person or inside an
//! obstacle, plan solve times in `plans.csv`.


use orchestrator::report::people::{mean_std, trial, Trial};

use crate::common::*;

fn trials(config: &str, test: &str) -> Vec<Trial> {
    run_trials(config, test, 10)
        .into_iter()
        .map(|dir| {
            let plans = plans(&dir);
            assert_eq!(plans.len(), 400, "{}: a plan every step", dir.display());
            assert!(plans.iter().all(|p| p.solve_us > 0));
            trial(&dir).unwrap_or_else(|| panic!("{}: no people files", dir.display()))
        })
        .collect()
}

fn mean(ts: &[Trial], f: impl Fn(&Trial) -> f64) -> f64 {
    mean_std(&ts.iter().map(f).collect::<Vec<_>>()).0
}

fn position_rms(t: &Trial, e: &str) -> f64 {
    let r = t.rms[e];
    r[0].hypot(r[1])
}

fn prediction(t: &Trial, e: &str) -> f64 {
    let p = t.prediction[e];
    p[0] + p[1]
}

#[test]
fn following_a_person_over_ten_scenarios() {
    let _cpu = cpu_exclusive();
    let with = trials("follow-person.toml", "people_prediction");
    let without = trials("follow-person-no-prediction.toml", "people_no_prediction");
    // Table 5.1: IMM-UKF's position and velocity error at most each single model's, on average.
    for e in ["ukf-uniform", "ukf-turn"] {
        let (imm, single) = (mean(&with, |t| position_rms(t, "imm-ukf")), mean(&with, |t| position_rms(t, e)));
        assert!(imm <= single, "position RMS: IMM-UKF {imm} vs {e} {single}");
        let v = |t: &Trial, e: &str| t.rms[e][2].hypot(t.rms[e][3]);
        let (imm, single) = (mean(&with, |t| v(t, "imm-ukf")), mean(&with, |t| v(t, e)));
        assert!(imm <= single, "velocity RMS: IMM-UKF {imm} vs {e} {single}");
    }
    // Table 5.2: PIMM-UKF's prediction error at most IMM-UKF's (the
    // mismatch noise 1e-4 /s; docs/ALGORITHMS.md has it over 40 scenarios).
    let (imm, pimm) = (mean(&with, |t| prediction(t, "imm-ukf")), mean(&with, |t| prediction(t, "pimm-ukf")));
    assert!(pimm <= imm, "prediction: PIMM-UKF {pimm} vs IMM-UKF {imm}");
    // Table 5.3: with prediction the mean distance is nearer the comfort
    // distance (2.8 m) than without, in the mean and on most scenarios.
    let (dw, dn) = (mean(&with, |t| t.distance), mean(&without, |t| t.distance));
    assert!((dw - 2.8).abs() < (dn - 2.8).abs(), "distance with prediction {dw}, without {dn}");
    let nearer = with.iter().zip(&without).filter(|(a, b)| (a.distance - 2.8).abs() < (b.distance - 2.8).abs()).count();
    assert!(nearer >= 8, "nearer the comfort distance on {nearer} of 10 scenarios");
    // Never closer than the safe distance (1 m) to the person, never
    // inside an obstacle (the true geometry), on any scenario, with
    // prediction and without (the safety layer, planning::follow_safety).
    for (mode, ts) in [("prediction", &with), ("no prediction", &without)] {
        for (i, t) in ts.iter().enumerate() {
            assert!(t.min_distance >= 1.0, "{mode}, trial {i}: {} m from the person", t.min_distance);
            let c = t.min_clearance.unwrap_or(f64::INFINITY);
            assert!(c > 0.0, "{mode}, trial {i}: {c} m from an obstacle");
        }
    }
}
