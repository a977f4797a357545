//! `swarm ctl` against a running swarm: a link down, a partition and a
//! heal, a kill and a restart, and commands that must be refused. The run
//! completes, the record shows each action at its step, and after healing
//! every agent's estimate converges again.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Output;
use std::time::Duration;

use crate::common::*;

fn ctl(dir: &Path, args: &[&str]) -> Output {
    let mut all = vec!["ctl", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    swarm(&all).output().unwrap()
}

/// Runs an accepted command and returns the step it takes effect at.
fn accepted(dir: &Path, args: &[&str]) -> u32 {
    let out = ctl(dir, args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "ctl {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    stdout
        .trim()
        .rsplit(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("ctl {args:?}: no step in {stdout:?}"))
}

fn refused(dir: &Path, args: &[&str], why: &str) {
    let out = ctl(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "ctl {args:?} was accepted");
    assert!(stderr.contains(why), "ctl {args:?}: {stderr}");
}

fn control_event_at(events: &[serde_json::Value], action: &str) -> u64 {
    events
        .iter()
        .find(|e| e["event"] == "control" && e["action"] == action)
        .unwrap_or_else(|| panic!("no control event {action}"))["step"]
        .as_u64()
        .unwrap()
}

#[test]
fn live_control_breaks_heals_kills_and_restarts() {
    let out = out_dir("control");
    let cfg = repo().join("tests/e2e/configs/ctl-ring6.toml");
    let child = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--rate", "10"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let at = |k: u32| wait_for(&format!("step {k}"), Duration::from_secs(60), || last_step(&out) >= k);
    at(2);
    let down = accepted(&out, &["link-down", "0", "1"]);
    refused(&out, &["link-down", "0", "9"], "9");
    refused(&out, &["kill", "6"], "no agent 6");
    at(8);
    let partition = accepted(&out, &["partition", "0,1,2", "3,4,5"]);
    at(14);
    let heal = accepted(&out, &["heal"]);
    at(18);
    let kill = accepted(&out, &["kill", "4"]);
    refused(&out, &["restart", "0"], "still running");
    at(kill + 2);
    let status = ctl(&out, &["status"]);
    let status_text = String::from_utf8_lossy(&status.stdout);
    assert!(status.status.success() && status_text.contains("live agents: [0, 1, 2, 3, 5]"), "{status_text}");
    let restart = accepted(&out, &["restart", "4"]);
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "swarm failed: {}", String::from_utf8_lossy(&output.stderr));

    // Each action is in the record at the step it took effect.
    let events = events(&out);
    assert_eq!(control_event_at(&events, "link-down"), u64::from(down));
    assert_eq!(control_event_at(&events, "partition"), u64::from(partition));
    assert_eq!(control_event_at(&events, "heal"), u64::from(heal));
    assert!(events.iter().any(|e| e["event"] == "agent_exit" && e["agent"] == 4 && e["signal"] == 9));
    assert!(events.iter().any(|e| e["event"] == "agent_start" && e["agent"] == 4 && e["restart"] == true));
    assert!(restart > kill);

    // ... and topology.csv shows its effect.
    let topology = topology(&out);
    let ring: BTreeSet<(u32, u32)> = (0..6).flat_map(|i| [(i, (i + 1) % 6), ((i + 1) % 6, i)]).collect();
    assert_eq!(links_at(&topology, down - 1), ring);
    let without_01: BTreeSet<_> = ring.iter().copied().filter(|l| *l != (0, 1) && *l != (1, 0)).collect();
    assert_eq!(links_at(&topology, down), without_01);
    let inside = |&(a, b): &(u32, u32)| (a < 3) == (b < 3);
    let parted = links_at(&topology, partition);
    assert!(!parted.is_empty() && parted.iter().all(inside), "{parted:?}");
    assert_eq!(links_at(&topology, heal), ring);

    // The restarted agent reports again, and after healing every agent's
    // FIFO estimate is back within two cells of the target.
    let rows = estimates(&out);
    let last: Vec<_> = rows.iter().filter(|r| r.step == 60 && r.estimator == "fifo").collect();
    let agents: BTreeSet<i64> = last.iter().map(|r| r.agent).collect();
    assert_eq!(agents, (0..6).collect());
    for r in last {
        let (x, y) = (r.map_x, r.map_y);
        assert!((x - 62.0).abs() <= 2.5 && (y - 38.0).abs() <= 2.5, "agent {} at ({x}, {y})", r.agent);
        // The stored PDFs moved past the steps agent 4 was down: its new
        // process said it measured nothing then. On a healed ring a pair
        // needs at most 3 hops, and the track list as many again.
        let lag = r.stored_lag;
        assert!(lag <= 8, "agent {}: stored PDF {lag} steps behind", r.agent);
    }
}
