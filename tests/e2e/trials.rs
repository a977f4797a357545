//! `swarm run CONFIG --trials N`: N complete records with randomised
//! positions, and an aggregate that equals a recomputation from them.

use std::collections::BTreeMap;
use std::path::Path;

use record::aggregate;

use crate::common::{csv, estimates, json, out_dir, robots, run, swarm, trial_dir, truth, RECORD_FILES};

const CONFIG: &str = "ring6-static-hetero.toml";
const TRIALS: usize = 3;
const STEPS: u32 = 10;
const AGENTS: usize = 6;

/// The aggregate is computed in the same order as here, but the test does
/// not rely on it: 1e-12 relative is far below any real difference and far
/// above the rounding of a different summation order over 18 values.
const TOL: f64 = 1e-12;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * a.abs().max(b.abs()).max(1.0)
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample standard deviation (n - 1), as aggregate.csv documents it.
fn sd(xs: &[f64]) -> Option<f64> {
    let m = mean(xs);
    (xs.len() >= 2)
        .then(|| (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt())
}


/// (step, agent or target) -> (x, y).
fn positions(rows: impl Iterator<Item = (u32, u16, f64, f64)>) -> BTreeMap<(u32, i64), (f64, f64)> {
    rows.map(|(step, who, x, y)| ((step, i64::from(who)), (x, y))).collect()
}

/// What aggregate.csv must hold, from the trials' estimates.csv: per
/// (step, estimator, target), per trial the (error, entropy) of each agent.
type Samples = BTreeMap<(u32, String, u32), Vec<Vec<(f64, f64)>>>;

fn samples(out: &Path) -> Samples {
    let mut all = Samples::new();
    for i in 0..TRIALS {
        let mut mine: BTreeMap<(u32, String, u32), Vec<(f64, f64)>> = BTreeMap::new();
        for r in estimates(&trial_dir(out, i)) {
            mine.entry((r.step, r.estimator, u32::from(r.target))).or_default().push((r.error, r.entropy));
        }
        for (k, v) in mine {
            all.entry(k).or_default().push(v);
        }
    }
    all
}

fn check_value(row: &aggregate::Row, col: &str, got: Option<f64>, want: Option<f64>) {
    match (got, want) {
        (got, None) => assert_eq!(got, None, "{col} of {row:?}"),
        (Some(got), Some(w)) => assert!(close(got, w), "{col} of {row:?}: {got} != recomputed {w}"),
        (None, Some(_)) => panic!("{col} of {row:?} is empty"),
    }
}

#[test]
fn trials_are_independent_records_with_a_recomputable_aggregate() {
    let out = out_dir("trials");
    let steps = STEPS.to_string();
    let args = ["--trials", "3", "--steps", steps.as_str()];
    let output = run(CONFIG, &out, &args);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("MAP error") && stdout.contains("3 trial(s)"), "{stdout}");

    // Three complete records, each of the whole run.
    let mut firsts = Vec::new();
    let mut seeds = Vec::new();
    for i in 0..TRIALS {
        let dir = trial_dir(&out, i);
        for f in RECORD_FILES {
            assert!(dir.join(f).exists(), "{} missing", dir.join(f).display());
        }
        assert!(dir.join("pdf/cf").is_dir(), "{}: no pdf/cf", dir.display());
        assert_eq!(json(&dir.join("summary.json"))["steps_completed"], STEPS);
        assert_eq!(
            estimates(&dir).len(),
            STEPS as usize * (AGENTS + 1),
            "{}: one lifo row per agent, one cf",
            dir.display()
        );

        // Every robot and target stays inside the field at every step.
        let run_json = json(&dir.join("run.json"));
        let g = &run_json["grid"];
        let (x0, x1, y0, y1) = (
            g["x_min"].as_f64().unwrap(),
            g["x_max"].as_f64().unwrap(),
            g["y_min"].as_f64().unwrap(),
            g["y_max"].as_f64().unwrap(),
        );
        let robots = positions(robots(&dir).into_iter().map(|r| (r.step, r.agent, r.x, r.y)));
        let truth = positions(truth(&dir).into_iter().map(|r| (r.step, r.target, r.x, r.y)));
        assert_eq!((robots.len(), truth.len()), (AGENTS * STEPS as usize, STEPS as usize));
        for (&(step, who), &(x, y)) in robots.iter().chain(truth.iter()) {
            assert!(
                (x0..=x1).contains(&x) && (y0..=y1).contains(&y),
                "trial {i} step {step} #{who} at ({x}, {y})"
            );
        }
        let first: Vec<(f64, f64)> = robots
            .range((1, 0)..(2, 0))
            .map(|(_, p)| *p)
            .chain(truth.get(&(1, 0)).copied())
            .collect();
        firsts.push(first);
        seeds.push(run_json["seed"].as_u64().unwrap());
        // The sensors and the network are the config's in every trial.
        let base = json(&trial_dir(&out, 0).join("run.json"));
        assert_eq!(run_json["network"], base["network"]);
        let sensors = |v: &serde_json::Value| {
            v["agents"].as_array().unwrap().iter().map(|a| a["sensor"].clone()).collect::<Vec<_>>()
        };
        assert_eq!(sensors(&run_json), sensors(&base));
    }
    // Positions and seeds differ between trials (and from the config's seed 1).
    for a in 0..TRIALS {
        for b in a + 1..TRIALS {
            for (p, q) in firsts[a].iter().zip(&firsts[b]) {
                assert_ne!(p, q, "trials {a} and {b} share a position at step 1");
            }
            assert_ne!(seeds[a], seeds[b]);
        }
    }
    assert!(!seeds.contains(&1));

    // aggregate.csv equals a recomputation from the trials' estimates.csv.
    let text = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
    assert_eq!(
        text.lines().next(),
        Some("step,estimator,target,trials,samples,error_mean,error_sd_trials,error_sd_pooled,entropy_mean,entropy_sd_trials,entropy_sd_pooled")
    );
    let agg: Vec<aggregate::Row> = csv(&out, "aggregate.csv");
    let want = samples(&out);
    assert_eq!(want.len(), STEPS as usize * 2, "lifo and cf, one target");
    assert_eq!(agg.len(), want.len());
    let mut seen = Vec::new();
    for row in &agg {
        let key = (row.step, row.estimator.clone(), row.target);
        let per_trial = want.get(&key).unwrap_or_else(|| panic!("unexpected row {row:?}"));
        assert_eq!(row.trials, TRIALS);
        let n = if key.1 == "cf" { TRIALS } else { TRIALS * AGENTS };
        assert_eq!(row.samples, n);
        for (name, pick) in [("error", 0), ("entropy", 1)] {
            let value = |s: &(f64, f64)| if pick == 0 { s.0 } else { s.1 };
            let trial_means: Vec<f64> =
                per_trial.iter().map(|t| mean(&t.iter().map(value).collect::<Vec<_>>())).collect();
            let pooled: Vec<f64> = per_trial.iter().flatten().map(value).collect();
            let got = if pick == 0 {
                [row.error_mean, row.error_sd_trials.unwrap_or(f64::NAN), row.error_sd_pooled.unwrap_or(f64::NAN)]
            } else {
                [row.entropy_mean, row.entropy_sd_trials.unwrap_or(f64::NAN), row.entropy_sd_pooled.unwrap_or(f64::NAN)]
            };
            let got = got.map(|v| (!v.is_nan()).then_some(v));
            check_value(row, &format!("{name}_mean"), got[0], Some(mean(&trial_means)));
            check_value(row, &format!("{name}_sd_trials"), got[1], sd(&trial_means));
            check_value(row, &format!("{name}_sd_pooled"), got[2], sd(&pooled));
        }
        seen.push(key);
    }
    // Steps ascending; at each, the scenario's estimators, then cf.
    let order: Vec<(u32, &str)> = seen.iter().map(|(s, e, _)| (*s, e.as_str())).collect();
    let expected: Vec<(u32, &str)> = (1..=STEPS).flat_map(|s| [(s, "lifo"), (s, "cf")]).collect();
    assert_eq!(order, expected);

    // aggregate.json: the trials with their seeds, and the summaries' final
    // figures summed up.
    let aj = json(&out.join("aggregate.json"));
    assert_eq!(
        (aj["scenario"].as_str(), aj["seed"].as_u64(), aj["steps"].as_u64()),
        (Some("ring6-static-hetero"), Some(1), Some(u64::from(STEPS)))
    );
    let listed = aj["trials"].as_array().unwrap();
    assert_eq!(listed.len(), TRIALS);
    for (i, t) in listed.iter().enumerate() {
        assert_eq!(t["trial"], i);
        assert_eq!(t["dir"], format!("trial-{i:03}"));
        assert_eq!(t["seed"], seeds[i]);
        assert_eq!(t["steps_completed"], STEPS);
    }
    let summaries: Vec<serde_json::Value> =
        (0..TRIALS).map(|i| json(&trial_dir(&out, i).join("summary.json"))).collect();
    for est in ["lifo", "cf"] {
        let e = &aj["estimators"][est];
        assert_eq!(e["trials"], TRIALS, "{est}");
        for (ours, theirs) in [
            ("final_error", "final_mean_error"),
            ("final_entropy", "final_mean_entropy"),
            ("bytes_per_link_per_step", "mean_bytes_per_link_per_step"),
        ] {
            let values: Vec<f64> =
                summaries.iter().map(|s| s["estimators"][est][theirs].as_f64().unwrap()).collect();
            let f = &e[ours];
            assert_eq!(f["n"], TRIALS, "{est}.{ours}");
            assert!(close(f["mean"].as_f64().unwrap(), mean(&values)), "{est}.{ours}: {f}");
            assert!(close(f["sd"].as_f64().unwrap(), sd(&values).unwrap()), "{est}.{ours}: {f}");
            let min = values.iter().copied().fold(f64::INFINITY, f64::min);
            assert_eq!(f["min"].as_f64(), Some(min), "{est}.{ours}");
        }
        // The final error of aggregate.csv's last step is the same mean.
        let last = agg.iter().find(|r| r.step == STEPS && r.estimator == est).unwrap();
        check_value(last, "error_mean", Some(last.error_mean), e["final_error"]["mean"].as_f64());
    }
    assert!(aj["estimators"]["lifo"]["bytes_per_link_per_step"]["mean"].as_f64().unwrap() > 0.0);

    // Determinism: the same command gives the same aggregate, byte for byte.
    let again = out_dir("trials-again");
    run(CONFIG, &again, &args);
    let read = |d: &Path| std::fs::read(d.join("aggregate.csv")).unwrap();
    assert!(read(&out) == read(&again), "aggregate.csv differs between two identical runs");
    for i in 0..TRIALS {
        let robots = |d: &Path| std::fs::read(trial_dir(d, i).join("robots.csv")).unwrap();
        assert!(robots(&out) == robots(&again), "trial {i}: robots.csv differs");
    }
}

#[test]
fn trials_refuses_a_bad_count_before_starting() {
    let out = out_dir("trials-zero");
    let cfg = crate::common::config(CONFIG);
    let output =
        swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--trials", "0"])
            .output()
            .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("number of trials must be between 1 and 1000, got 0"), "{stderr}");
    assert!(!out.join("trial-000").exists(), "nothing ran");
}
