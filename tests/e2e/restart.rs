//! The restart policy: `[supervision] restart = "on-failure"` gives a
//! crashed robot a new process, up to `max_restarts`, and records each
//! attempt and the give-up; a restarted FIFO robot rejoins and converges.

use std::path::Path;

use crate::broken::{broken_config, BROKEN, STEPS};
use crate::common::*;

fn policy(limit: u32) -> String {
    format!("\n[supervision]\nrestart = \"on-failure\"\nmax_restarts = {limit}\n")
}

/// Runs at 4 steps per second, so that a successor has time to start
/// before the run is over.
fn run_paced(cfg: &Path, out: &Path, steps: u32) {
    let steps = steps.to_string();
    let args = ["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--rate", "4", "--steps", &steps];
    let output = swarm(&args).output().unwrap();
    // Every test here crashes a robot: a loss nobody asked for, exit status 4.
    assert_eq!(output.status.code(), Some(4), "{}", String::from_utf8_lossy(&output.stderr));
}

#[test]
fn a_crashed_robot_is_restarted_and_its_fifo_estimate_converges_back() {
    let cfg = broken_config("restart_rejoin", Some(&["--crash-at", "6"]), &policy(2));
    let out = out_dir("restart_rejoin");
    run_paced(&cfg, &out, STEPS);
    let events = events(&out);
    let of = |kind: &str| -> Vec<&serde_json::Value> {
        events.iter().filter(|e| e["event"] == kind && e["agent"] == BROKEN).collect()
    };
    let exits = of("agent_exit");
    assert_eq!(exits[0]["signal"], 6, "{exits:?}");
    let attempts = of("restart_attempt");
    assert_eq!(attempts.len(), 1, "{attempts:?}");
    assert_eq!(attempts[0]["attempt"], 1);
    assert_eq!(attempts[0]["limit"], 2);
    let first_step = attempts[0]["first_step"].as_u64().unwrap();
    assert!(of("agent_start").iter().any(|e| e["restart"] == true));
    assert_eq!(of("agent_ready").len(), 2, "the first process and its successor");
    assert!(of("restart_gave_up").is_empty());

    // The successor reports from its first step to the end, and its FIFO
    // belief ends as good as the others': within a cell of the worst
    // healthy robot's error and half a nat of its entropy.
    let rows = estimates(&out);
    let fifo = |agent: i64, step: u64| {
        rows.iter()
            .find(|r| r.agent == agent && r.estimator == "fifo" && u64::from(r.step) == step)
            .map(|r| (r.error, r.entropy))
    };
    let last = u64::from(STEPS);
    let rejoined = (first_step..=last).find_map(|k| fifo(5, k)).expect("the successor reported");
    let (error, entropy) = fifo(5, last).expect("robot 5 reports the last step");
    let healthy: Vec<(f64, f64)> = (0..5).map(|a| fifo(a, last).unwrap()).collect();
    let worst = healthy.iter().map(|h| h.0).fold(0.0, f64::max);
    let vaguest = healthy.iter().map(|h| h.1).fold(0.0, f64::max);
    let cell = (2.0f64 * 2.0 + 2.0 * 2.0).sqrt();
    assert!(error <= worst + cell, "robot 5 ends {error} m off, the worst healthy robot {worst} m");
    assert!(entropy <= vaguest + 0.5, "robot 5 ends at {entropy} nats, the vaguest healthy robot at {vaguest}");
    assert!(entropy <= rejoined.1, "entropy {entropy} at the end, {} on rejoining", rejoined.1);
    assert_eq!(json(&out.join("summary.json"))["steps_completed"], STEPS);
}

#[test]
fn restarts_stop_at_the_limit_and_the_give_up_is_recorded() {
    // `--crash-after`: every successor crashes on its first tick too.
    let cfg = broken_config("restart_limit", Some(&["--crash-after", "4"]), &policy(2));
    let out = out_dir("restart_limit");
    // Long enough for three processes to start on a loaded machine.
    run_paced(&cfg, &out, 40);
    let events = events(&out);
    let count = |kind: &str| events.iter().filter(|e| e["event"] == kind && e["agent"] == BROKEN).count();
    assert_eq!(count("agent_exit"), 3, "the first process and two successors");
    assert_eq!(count("restart_attempt"), 2);
    assert_eq!(count("restart_gave_up"), 1);
    let gave_up = events.iter().find(|e| e["event"] == "restart_gave_up").unwrap();
    assert_eq!(gave_up["restarts"], 2, "{gave_up}");
    assert!(events
        .iter()
        .filter(|e| e["event"] == "agent_exit" && e["agent"] == BROKEN)
        .all(|e| e["signal"] == 6));
    assert_eq!(json(&out.join("summary.json"))["steps_completed"], 40);
}
