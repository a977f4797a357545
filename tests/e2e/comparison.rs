//! Chapter 3's claims, checked from the record of 10 trials of the
//! heterogeneous static ring (section 3.3.5): the DBFs reach the accuracy
//! of the centralised filter, consensus on PDFs stays more uncertain while
//! sending far more, and the particle-filter DBF matches the grid one.
//! Everything is computed here from the trials' estimates.csv and
//! topology.csv; nothing is taken from the summaries.

use std::collections::BTreeMap;
use std::path::Path;

use crate::common::*;

const TRIALS: usize = 10;
/// The grid's cell size in metres (100 m over 100 cells).
const CELL: f64 = 1.0;

struct Finals {
    /// (estimator, agent) -> final error and entropy of each trial.
    error: BTreeMap<(String, String), Vec<f64>>,
    entropy: BTreeMap<(String, String), Vec<f64>>,
    /// estimator -> (bytes sent, directed link-steps used).
    bytes: BTreeMap<String, (f64, f64)>,
}

fn read_trial(dir: &Path, f: &mut Finals) {
    let steps = json(&dir.join("run.json"))["steps"].as_u64().unwrap();
    let mut out_degree: BTreeMap<(u32, i64), f64> = BTreeMap::new();
    for r in topology(dir) {
        *out_degree.entry((r.step, i64::from(r.from))).or_default() += 1.0;
    }
    for r in estimates(dir) {
        let key = (r.estimator.clone(), r.agent.to_string());
        if r.agent != -1 {
            let links = out_degree.get(&(r.step, r.agent)).copied().unwrap_or(0.0);
            let b = f.bytes.entry(key.0.clone()).or_default();
            b.0 += f64::from(r.sent_bytes);
            b.1 += links;
        }
        if u64::from(r.step) == steps {
            f.error.entry(key.clone()).or_default().push(r.error);
            f.entropy.entry(key).or_default().push(r.entropy);
        }
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn dbfs_match_cf_and_beat_consensus_over_ten_trials() {
    let out = out_dir("comparison");
    let cfg = repo().join("tests/e2e/configs/compare-ring6.toml");
    let trials = TRIALS.to_string();
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--trials", &trials])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));

    let mut f = Finals { error: BTreeMap::new(), entropy: BTreeMap::new(), bytes: BTreeMap::new() };
    for t in 0..TRIALS {
        let trial = out.join(format!("trial-{t:03}"));
        read_trial(&trial, &mut f);
        // Round messages of non-neighbours are links down, not rejections:
        // a clean run rejects nothing (it counted 1,783 in three trials).
        let messages = &json(&trial.join("summary.json"))["messages"];
        assert_eq!(messages["rejected"], 0, "trial {t}: {messages}");
        assert!(events(&trial).iter().all(|e| e["event"] != "messages_rejected"), "trial {t}");
    }
    assert!(f.error.values().all(|v| v.len() == TRIALS), "an agent missed a trial's last step");
    let of = |map: &BTreeMap<(String, String), Vec<f64>>, est: &str| -> Vec<(String, f64)> {
        map.iter().filter(|((e, _), _)| e == est).map(|((_, a), v)| (a.clone(), mean(v))).collect()
    };
    let cf_error = of(&f.error, "cf")[0].1;
    for est in ["lifo", "fifo"] {
        for (agent, e) in of(&f.error, est) {
            assert!((e - cf_error).abs() <= CELL, "{est} agent {agent}: mean final error {e} m, CF {cf_error} m");
        }
    }
    let cbdf_entropy = of(&f.entropy, "cbdf");
    let least_uncertain_cbdf = cbdf_entropy.iter().map(|(_, h)| *h).fold(f64::INFINITY, f64::min);
    for est in ["lifo", "fifo"] {
        for (agent, h) in of(&f.entropy, est) {
            assert!(least_uncertain_cbdf > h, "CbDF entropy {least_uncertain_cbdf} not above {est} agent {agent}'s {h}");
        }
    }
    let per_link = |est: &str| f.bytes[est].0 / f.bytes[est].1;
    let (cbdf_bytes, fifo_bytes) = (per_link("cbdf"), per_link("fifo"));
    assert!(cbdf_bytes >= 100.0 * fifo_bytes, "CbDF {cbdf_bytes} B/link/step vs FIFO {fifo_bytes}");

    let overall = |est: &str| mean(&of(&f.error, est).iter().map(|(_, e)| *e).collect::<Vec<_>>());
    let (pf, grid) = (overall("fifo-pf"), overall("fifo"));
    assert!((pf - grid).abs() <= 2.0 * CELL, "FIFO-PF mean final error {pf} m vs grid FIFO {grid} m");
    eprintln!(
        "10 trials: CF {cf_error:.3} m; FIFO {grid:.3} m, FIFO-PF {pf:.3} m, LIFO {:.3} m, CbDF {:.3} m; \
         bytes/link/step FIFO {fifo_bytes:.0}, CbDF {cbdf_bytes:.0} ({:.0}x)",
        overall("lifo"),
        overall("cbdf"),
        cbdf_bytes / fifo_bytes
    );
}
