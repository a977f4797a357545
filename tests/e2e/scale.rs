//! Large swarms: 16, 32 (and, on demand, 64) moving robots under random geometric links
//! and FIFO run to completion with every iceoryx2 limit sized from N. Each
//! agent reports every step, no message is rejected, no step times out and
//! the estimates are where the target is; no agent holds more file
//! descriptors than its peers' ports need.

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

use crate::common::*;

/// Steps per run: enough for every pair to cross the 8 x 8 grid's
/// diameter (14 hops) and the estimates to settle, short enough for CI.
const STEPS: u32 = 20;

/// How far (metres, = cells) past CF's error most agents may be.
const FEW_CELLS_M: f64 = 4.0;
/// No agent's MAP may be this far from the truth.
const LOST_M: f64 = 10.0;

fn check_scale_run(n: usize, dir: &Path) {
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["steps_completed"], STEPS, "{n} agents: run stopped early");

    let events = events(dir);
    for bad in ["clock_timeout", "report_missed", "report_rejected", "late_report", "tick_failed", "agent_start_failed", "agent_not_ready"] {
        let found: Vec<_> = events.iter().filter(|e| e["event"] == bad).collect();
        assert!(found.is_empty(), "{n} agents: {bad} events: {found:?}");
    }
    let rejected: Vec<_> = events.iter().filter(|e| e["event"] == "messages_rejected").collect();
    assert!(rejected.is_empty(), "{n} agents: rejected messages: {rejected:?}");
    let started = events.iter().filter(|e| e["event"] == "agent_start").count();
    assert_eq!(started, n, "{n} agents: agent_start events");

    // One FIFO row per agent per step, none missing.
    let rows = estimates(dir);
    let fifo: Vec<_> = rows.iter().filter(|r| r.estimator == "fifo").collect();
    for step in 1..=STEPS {
        let agents: std::collections::BTreeSet<i64> =
            fifo.iter().filter(|r| r.step == step).map(|r| r.agent).collect();
        assert_eq!(agents.len(), n, "{n} agents: step {step} has reports from {} agents", agents.len());
    }

    // At the last step most agents (every pair of its neighbourhood fused,
    // most of the far ones too) are within a few cells of CF, and none is
    // lost in the field (cells are 1 m; a broken filter is tens off).
    let at_last = |estimator: &str| -> Vec<f64> {
        rows.iter().filter(|r| r.estimator == estimator && r.step == STEPS).map(|r| r.error).collect()
    };
    let last = at_last("fifo");
    let cf = at_last("cf");
    assert_eq!((last.len(), cf.len()), (n, 1), "{n} agents: rows at step {STEPS}");
    let near = last.iter().filter(|e| **e <= cf[0] + FEW_CELLS_M).count();
    assert!(near * 10 >= n * 9, "{n} agents: only {near} within {FEW_CELLS_M} m of CF's {:.2} m: {last:?}", cf[0]);
    assert!(last.iter().all(|e| *e < LOST_M), "{n} agents: an estimate is lost: {last:?}");

    // The links did change as the robots moved.
    let topology = topology(dir);
    let changed = (2..=STEPS).filter(|&k| links_at(&topology, k) != links_at(&topology, k - 1)).count();
    assert!(changed > 0, "{n} agents: the random geometric links never changed");
}

/// Descriptors an agent of an `n`-agent swarm may hold at any time: about
/// 6 per peer once connected (the peer's buffer service, the subscriber's
/// port tag, its connection and the peer's segment, and the peer's
/// connection to this agent's own buffer), transiently more while messages
/// grow (a replaced publisher is kept a few sends), and a few dozen of its
/// own. Measured, the most any agent held: 140 at 16 agents, 306 at 32,
/// about 670 at 64 (409 once messages stop growing). Before the transport
/// was sized down (and before agents stopped inheriting the orchestrator's
/// descriptors) about 17 per peer: 287 at 16, 565 at 32, 1,139 at 64.
fn fd_bound(n: usize) -> usize {
    64 + 12 * n
}

/// One agent's open descriptors and resident memory (KiB), if it still runs.
fn footprint(pid: u32) -> Option<(usize, u64)> {
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count();
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let rss = status.lines().find_map(|l| l.strip_prefix("VmRSS:"))?.trim().trim_end_matches(" kB").parse().ok()?;
    Some((fds, rss))
}

/// Runs the swarm and, from its first step on, reads every agent's
/// footprint every 100 ms. Returns the run's output and, per agent, the
/// most descriptors and resident memory it was seen with.
fn run_measured(n: usize, dir: &Path) -> (Output, Vec<(usize, u64)>) {
    let mut child = spawn(&format!("scale{n}.toml"), dir, &["--steps", &STEPS.to_string()]);
    let start = Instant::now();
    let mut most: std::collections::BTreeMap<u32, (usize, u64)> = Default::default();
    let mut pids = Vec::new();
    while start.elapsed() < Duration::from_secs(600) && child.try_wait().ok().flatten().is_none() {
        if pids.is_empty() && last_step(dir) >= 1 {
            pids = agent_pids(&json(&dir.join("run.json")));
        }
        for (&pid, (fds, rss)) in pids.iter().filter_map(|p| footprint(*p).map(|f| (p, f))).collect::<Vec<_>>().iter() {
            let seen = most.entry(pid).or_default();
            *seen = (seen.0.max(*fds), seen.1.max(*rss));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let output = child.wait_with_output().expect("swarm ends");
    (output, most.into_values().collect())
}

fn scale(n: usize) {
    let _cpu = cpu_exclusive();
    let dir = out_dir(&format!("scale{n}"));
    let (output, seen) = run_measured(n, &dir);
    assert!(output.status.success(), "{n} agents: swarm run failed: {}\n{}", output.status, String::from_utf8_lossy(&output.stderr));
    check_scale_run(n, &dir);

    assert_eq!(seen.len(), n, "{n} agents: footprints read of {} agents", seen.len());
    let mut fds: Vec<usize> = seen.iter().map(|s| s.0).collect();
    let mut rss: Vec<u64> = seen.iter().map(|s| s.1).collect();
    fds.sort_unstable();
    rss.sort_unstable();
    eprintln!("{n} agents: fds per agent median {} max {}; RSS per agent median {} KiB", fds[n / 2], fds[n - 1], rss[n / 2]);
    assert!(fds[n - 1] <= fd_bound(n), "{n} agents: an agent holds {} descriptors, over {}", fds[n - 1], fd_bound(n));
}

#[test]
fn sixteen_agents_complete() {
    scale(16);
}

#[test]
fn thirty_two_agents_complete() {
    scale(32);
}

/// Over a minute on two cores (about 70 ms of CPU per agent-step), so not
/// in CI: `cargo test --release --test e2e -- --ignored sixty_four`.
#[test]
#[ignore]
fn sixty_four_agents_complete() {
    scale(64);
}
