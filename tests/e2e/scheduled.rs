//! Faults scheduled in the scenario, and the realtime clock.

use std::collections::BTreeSet;

use crate::common::*;

#[test]
fn scheduled_actions_take_effect_at_their_steps() {
    let out = out_dir("scheduled");
    let cfg = repo().join("tests/e2e/configs/scheduled-ring6.toml");
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));

    let events = events(&out);
    let control_steps = |action: &str| -> Vec<u64> {
        events
            .iter()
            .filter(|e| e["event"] == "control" && e["action"] == action && e["source"] == "schedule")
            .map(|e| e["step"].as_u64().unwrap())
            .collect()
    };
    assert_eq!(control_steps("link-down"), [5]);
    assert_eq!(control_steps("link-up"), [10], "for = 5 undoes it at step 10");
    assert_eq!(control_steps("partition"), [12]);
    assert_eq!(control_steps("heal"), [16]);
    assert_eq!(control_steps("kill"), [20]);
    assert_eq!(control_steps("restart"), [25]);

    let topology = topology(&out);
    let ring: BTreeSet<(u32, u32)> = (0..6).flat_map(|i| [(i, (i + 1) % 6), ((i + 1) % 6, i)]).collect();
    for step in [4, 10, 11, 16, 29, 33] {
        assert_eq!(links_at(&topology, step), ring, "step {step}");
    }
    for step in 5..10 {
        assert!(!links_at(&topology, step).contains(&(0, 1)), "0->1 up at {step}");
    }
    for step in 12..16 {
        assert!(links_at(&topology, step).iter().all(|&(a, b)| (a < 3) == (b < 3)), "cross link at {step}");
    }
    for step in 30..33 {
        let up = links_at(&topology, step);
        assert!(!up.contains(&(3, 4)) && !up.contains(&(4, 3)), "3-4 up at {step} under total loss");
    }

    assert!(events.iter().any(|e| e["event"] == "agent_exit" && e["agent"] == 2 && e["signal"] == 9));
    let reported: BTreeSet<u32> =
        estimates(&out).iter().filter(|r| r.agent == 2 && r.estimator == "fifo").map(|r| r.step).collect();
    assert!(reported.contains(&19) && !reported.contains(&21) && reported.contains(&40), "{reported:?}");
}

#[test]
fn the_realtime_clock_runs_and_fifo_converges() {
    let _cpu = cpu_exclusive();
    let out = out_dir("realtime");
    let cfg = repo().join("tests/e2e/configs/realtime-ring6.toml");
    let started = std::time::Instant::now();
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    // 24 steps at 8 per second take three seconds, never much less: the
    // clock does not wait for anyone, nor run ahead.
    assert!(started.elapsed() >= std::time::Duration::from_millis(2900));
    let run_json = json(&out.join("run.json"));
    assert_eq!(run_json["clock"], "realtime");
    assert_eq!(json(&out.join("summary.json"))["steps_completed"], 24);
    // A report that misses its step's slot is not recorded for that step,
    // so judge each agent by its last recorded FIFO estimate.
    let rows = estimates(&out);
    for agent in 0..6 {
        let mine: Vec<_> = rows.iter().filter(|r| r.agent == agent && r.estimator == "fifo").collect();
        assert!(mine.len() >= 12, "agent {agent} made only {} of 24 steps", mine.len());
        let last = mine.last().unwrap();
        let (x, y) = (last.map_x, last.map_y);
        assert!((x - 62.0).abs() <= 2.5 && (y - 38.0).abs() <= 2.5, "agent {agent} at ({x}, {y}) at step {}", last.step);
    }
}
