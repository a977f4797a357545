//! Large swarms: 16, 32 (and, on demand, 64) moving robots under random geometric links
//! and FIFO run to completion with every iceoryx2 limit sized from N. Each
//! agent reports every step, no message is rejected, no step times out and
//! the estimates are where the target is.

use std::path::Path;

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

fn scale(n: usize) {
    let _cpu = cpu_exclusive();
    let dir = out_dir(&format!("scale{n}"));
    run(&format!("scale{n}.toml"), &dir, &["--steps", &STEPS.to_string()]);
    check_scale_run(n, &dir);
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
