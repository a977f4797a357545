//! `swarm run --transport zenoh`: one agent process per robot, every
//! message over Zenoh on TCP through the run's router in `swarm`. The same
//! config and seed give the record of the iceoryx2 run, byte for byte
//! (but for wall-clock figures); kills and restarts work; nothing is left
//! running or listening.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

use crate::common::*;

/// The record's files that hold no wall-clock figure.
pub(crate) const SAME_FILES: [&str; 5] = [
    "estimates.csv",
    "truth.csv",
    "topology.csv",
    "measurements.csv",
    "robots.csv",
];

/// Every file under `dir`, relative to it, sorted.
pub(crate) fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// `summary.json` without its wall-clock figure, and with consensus
/// rounds without the count of round messages dropped for a link down:
/// a non-neighbour's round that comes after the last step's rounds are
/// over is never counted, whatever the transport (three iceoryx2 runs of
/// compare-ring6 counted 966, 966 and 968).
pub(crate) fn summary_but_timing(dir: &Path, rounds: bool) -> serde_json::Value {
    let mut summary = json(&dir.join("summary.json"));
    let keys = summary.as_object_mut().unwrap();
    keys.remove("wall_time_s");
    if rounds {
        keys["messages"]
            .as_object_mut()
            .unwrap()
            .remove("dropped_link_down");
    }
    summary
}

/// The agents' log lines that say a neighbour's message never came.
fn never_came(dir: &Path) -> Vec<String> {
    let logs = dir.join("logs");
    let mut lines = Vec::new();
    for f in files_under(&logs) {
        let text = std::fs::read_to_string(logs.join(&f)).unwrap();
        lines.extend(
            text.lines()
                .filter(|l| l.contains("never came"))
                .map(|l| format!("{}: {l}", f.display())),
        );
    }
    lines
}

fn same_record(config: &str, steps: u32, seed: u64, rounds: bool) {
    let tag = format!(
        "{}_{seed}",
        Path::new(config).file_stem().unwrap().to_string_lossy()
    );
    let iox = out_dir(&format!("zenoh_vs_iox_{tag}_iox"));
    let zenoh = out_dir(&format!("zenoh_vs_iox_{tag}_zenoh"));
    let (steps, seed) = (steps.to_string(), seed.to_string());
    let args = ["--steps", steps.as_str(), "--seed", seed.as_str()];
    run(config, &iox, &[&args[..], &["--transport", "iox"]].concat());
    run(
        config,
        &zenoh,
        &[&args[..], &["--transport", "zenoh"]].concat(),
    );
    for f in SAME_FILES {
        let a = std::fs::read(iox.join(f)).unwrap();
        let b = std::fs::read(zenoh.join(f)).unwrap();
        assert!(
            a == b,
            "{config} seed {seed}: {f} differs between --transport iox and zenoh"
        );
    }
    let pdfs = files_under(&iox.join("pdf"));
    assert!(!pdfs.is_empty());
    assert_eq!(pdfs, files_under(&zenoh.join("pdf")));
    for f in &pdfs {
        let (a, b) = (
            std::fs::read(iox.join("pdf").join(f)).unwrap(),
            std::fs::read(zenoh.join("pdf").join(f)).unwrap(),
        );
        assert!(a == b, "{config} seed {seed}: pdf/{} differs", f.display());
    }
    assert_eq!(
        summary_but_timing(&iox, rounds),
        summary_but_timing(&zenoh, rounds),
        "{config} seed {seed}: summary.json"
    );
    assert_eq!(json(&iox.join("run.json"))["transport"], "iox");
    let run_json = json(&zenoh.join("run.json"));
    assert_eq!(run_json["transport"], "zenoh");
    // A process per robot, all gone with the run; no shared memory used.
    let pids = agent_pids(&run_json);
    assert_eq!(
        pids.iter().collect::<BTreeSet<_>>().len(),
        pids.len(),
        "{pids:?}"
    );
    assert!(
        pids.iter().all(|&p| !pid_alive(p)),
        "an agent outlived its run: {pids:?}"
    );
    assert_eq!(
        shm_leftovers(run_json["swarm_id"].as_str().unwrap()),
        Vec::<PathBuf>::new()
    );
    // Every neighbour's message of every step came (the wait for them
    // never ran out).
    assert_eq!(never_came(&zenoh), Vec::<String>::new());
}

/// The static target of section 3.3.5, bearing sensors, LIFO.
#[test]
fn zenoh_gives_the_iceoryx2_record_static() {
    same_record("ring6-static-bearing.toml", 20, 1, false);
}

/// Moving robots with mixed sensors, LIFO.
#[test]
fn zenoh_gives_the_iceoryx2_record_moving() {
    same_record("ring6-moving-hetero.toml", 20, 11, false);
}

/// Consensus rounds (CbDF, whole PDFs per round) beside LIFO, FIFO and
/// FIFO-PF, over a switching topology.
#[test]
fn zenoh_gives_the_iceoryx2_record_cbdf() {
    same_record("../tests/e2e/configs/compare-ring6.toml", 5, 2, true);
}

fn ctl(dir: &Path, args: &[&str]) -> Output {
    let mut all = vec!["ctl", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    swarm(&all).output().unwrap()
}

/// Runs an accepted command and returns the step it takes effect at.
fn accepted(dir: &Path, args: &[&str]) -> u32 {
    let out = ctl(dir, args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "ctl {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
        .trim()
        .rsplit(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("ctl {args:?}: no step in {stdout:?}"))
}

/// `swarm ctl kill` and `restart` over Zenoh: the killed agent's exit is
/// recorded, its successor connects to the same router, reports to the
/// end, and the run ends with exit status 0.
#[test]
fn a_kill_and_a_restart_work_over_zenoh() {
    let out = out_dir("zenoh_kill_restart");
    let steps = 30;
    let child = spawn(
        "../tests/e2e/configs/ctl-ring6.toml",
        &out,
        &["--transport", "zenoh", "--rate", "10", "--steps", "30"],
    );
    let at = |k: u32| {
        wait_for(&format!("step {k}"), Duration::from_secs(60), || {
            last_step(&out) >= k
        })
    };
    at(4);
    let kill = accepted(&out, &["kill", "4"]);
    at(kill + 2);
    let status = ctl(&out, &["status"]);
    let status_text = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.status.success() && status_text.contains("live agents: [0, 1, 2, 3, 5]"),
        "{status_text}"
    );
    let restart = accepted(&out, &["restart", "4"]);
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "swarm failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        restart > kill && restart < steps,
        "restart at {restart}, kill at {kill}"
    );

    let events = events(&out);
    assert!(events
        .iter()
        .any(|e| e["event"] == "agent_exit" && e["agent"] == 4 && e["signal"] == 9));
    assert!(events
        .iter()
        .any(|e| e["event"] == "agent_start" && e["agent"] == 4 && e["restart"] == true));
    let ready_4 = events
        .iter()
        .filter(|e| e["event"] == "agent_ready" && e["agent"] == 4)
        .count();
    assert_eq!(ready_4, 2, "the first process and its successor");
    let rows = estimates(&out);
    let reported = |agent: i64, k: u32| rows.iter().any(|r| r.agent == agent && r.step == k);
    // Agent 4 is silent while it has no process and reports again after.
    assert!(!reported(4, kill + 1), "agent 4 reported after its kill");
    assert!(
        (1..=steps).all(|k| (0..6).filter(|&a| a != 4).all(|a| reported(a, k))),
        "a live agent missed a step"
    );
    assert!(
        reported(4, steps),
        "the restarted agent 4 does not report the last step"
    );
    let run_json = json(&out.join("run.json"));
    assert_eq!(run_json["transport"], "zenoh");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["stopped_early"], false, "{summary}");
}
