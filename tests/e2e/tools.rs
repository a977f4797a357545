//! The researcher's tools on running swarms (issue 17): `swarm list` names
//! two runs going side by side, `swarm logs -f` follows their agents' logs
//! (at info by default, without colour codes) until each run ends, and
//! `swarm ctl status --watch` follows the steps.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

pub fn tools_config() -> PathBuf {
    repo().join("tests/e2e/configs/tools-ring3.toml")
}

/// `swarm ARGS` with the test's own registry of running swarms.
fn with_registry(registry: &Path, args: &[&str]) -> Command {
    let mut cmd = swarm(args);
    cmd.env("SWARM_RUNS_DIR", registry);
    cmd
}

fn start(registry: &Path, out: &Path) -> Child {
    let cfg = tools_config();
    with_registry(registry, &["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--rate", "8"])
        .env_remove("RUST_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn list_json(registry: &Path) -> Vec<serde_json::Value> {
    let out = with_registry(registry, &["list", "--json"]).output().unwrap();
    assert!(out.status.success(), "swarm list: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap().as_array().unwrap().clone()
}

/// Waits for `child` to exit by itself within `timeout`; its stdout.
fn finish(child: Child, what: &str, timeout: Duration) -> String {
    let start = Instant::now();
    let mut child = child;
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            panic!("{what} did not end within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{what}: {}\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn list_logs_and_watch_two_running_swarms() {
    let base = out_dir("tools-list");
    let registry = base.join("registry");
    let (a, b) = (base.join("a"), base.join("b"));
    let runs = [start(&registry, &a), start(&registry, &b)];
    for dir in [&a, &b] {
        wait_for("both runs at step 3", Duration::from_secs(90), || last_step(dir) >= 3);
    }
    // Following from early on, until the runs end by themselves.
    let follow_all = with_registry(&registry, &["logs", a.to_str().unwrap(), "-f"]).stdout(Stdio::piped()).spawn().unwrap();
    let follow_one =
        with_registry(&registry, &["logs", b.to_str().unwrap(), "1", "--follow"]).stdout(Stdio::piped()).spawn().unwrap();
    let watch = with_registry(&registry, &["ctl", a.to_str().unwrap(), "status", "--watch", "--interval", "0.2"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();

    let listed = list_json(&registry);
    assert_eq!(listed.len(), 2, "{listed:#?}");
    for dir in [&a, &b] {
        let dir = std::fs::canonicalize(dir).unwrap();
        let entry = listed.iter().find(|e| Path::new(e["run_dir"].as_str().unwrap()) == dir).expect("the run is listed");
        let run = json(&dir.join("run.json"));
        assert_eq!(entry["swarm_id"], run["swarm_id"]);
        assert_eq!(entry["name"], "tools-ring3");
        assert_eq!(entry["agents"], 3);
        assert_eq!(entry["live_agents"], 3);
        assert!(entry["step"].as_u64().unwrap() >= 3, "{entry}");
        assert!(entry["started"].as_u64().unwrap() > 1_700_000_000);
    }
    let table = with_registry(&registry, &["list"]).output().unwrap();
    let table = String::from_utf8(table.stdout).unwrap();
    for e in &listed {
        let line = table.lines().find(|l| l.starts_with(e["swarm_id"].as_str().unwrap())).expect("a row per run");
        assert!(line.contains("tools-ring3") && line.contains("3/3") && line.ends_with(e["run_dir"].as_str().unwrap()), "{line}");
    }

    for run in runs {
        finish(run, "swarm run", Duration::from_secs(120));
    }
    let all = finish(follow_all, "swarm logs -f", Duration::from_secs(10));
    let one = finish(follow_one, "swarm logs AGENT -f", Duration::from_secs(10));
    let watched = finish(watch, "swarm ctl status --watch", Duration::from_secs(10));

    // Info by default: each agent says it is ready, in plain text.
    for i in 0..3 {
        assert!(all.lines().any(|l| l.starts_with(&format!("agent-{i} | ")) && l.contains("ready")), "agent {i} in:\n{all}");
    }
    assert!(one.contains("ready") && !one.contains(" | "), "{one}");
    // What -f printed is the files, whole.
    let file = std::fs::read_to_string(b.join("logs/agent-1.log")).unwrap();
    assert_eq!(one, file);
    for dir in [&a, &b] {
        for i in 0..3 {
            let log = std::fs::read_to_string(dir.join(format!("logs/agent-{i}.log"))).unwrap();
            assert!(!log.is_empty() && !log.contains('\u{1b}'), "agent {i}'s log: {log:?}");
        }
    }
    let steps: Vec<u32> = watched
        .lines()
        .filter_map(|l| l.strip_prefix("step ")?.split('/').next()?.parse().ok())
        .collect();
    assert!(steps.len() >= 5 && steps.windows(2).all(|w| w[0] <= w[1]), "{watched}");
    assert!(watched.trim_end().ends_with("the run has ended"), "{watched}");
    // Ended runs are no longer listed, and left no entry behind.
    assert!(list_json(&registry).is_empty());
    assert_eq!(std::fs::read_dir(&registry).unwrap().count(), 0);
}
