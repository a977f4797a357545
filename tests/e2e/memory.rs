//! `swarm run --transport memory`: every robot a thread of one `agent
//! --host` process, the robots talking in memory. Same config and seed, the
//! same record as one process per robot; what needs a process per robot is
//! refused with the reason; the host's death is every robot's loss, and
//! nothing is left behind.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use crate::common::*;

/// The record's files that hold no wall-clock figure: the same bytes
/// whatever the transport.
const SAME_FILES: [&str; 5] = ["estimates.csv", "truth.csv", "topology.csv", "measurements.csv", "robots.csv"];

const REASON: &str = "needs a process per robot";

fn same_record(config: &str, steps: u32, seed: u64) {
    let tag = format!("{}_{seed}", Path::new(config).file_stem().unwrap().to_string_lossy());
    let iox = out_dir(&format!("memory_vs_iox_{tag}_iox"));
    let mem = out_dir(&format!("memory_vs_iox_{tag}_memory"));
    let (steps, seed) = (steps.to_string(), seed.to_string());
    let args = ["--steps", steps.as_str(), "--seed", seed.as_str()];
    run(config, &iox, &[&args[..], &["--transport", "iox"]].concat());
    run(config, &mem, &[&args[..], &["--transport", "memory"]].concat());
    for f in SAME_FILES {
        let a = std::fs::read(iox.join(f)).unwrap();
        let b = std::fs::read(mem.join(f)).unwrap();
        assert!(a == b, "{config} seed {seed}: {f} differs between --transport iox and memory");
    }
    assert_eq!(json(&iox.join("run.json"))["transport"], "iox");
    let run_json = json(&mem.join("run.json"));
    assert_eq!(run_json["transport"], "memory");
    // One process ran every robot; it is gone, and so is its shared memory.
    let pids = agent_pids(&run_json);
    assert!(pids.windows(2).all(|w| w[0] == w[1]), "{pids:?}");
    assert!(!pid_alive(pids[0]), "the host {} outlived its run", pids[0]);
    let swarm_id = run_json["swarm_id"].as_str().unwrap();
    assert_eq!(shm_leftovers(swarm_id), Vec::<std::path::PathBuf>::new());
    let summary = json(&mem.join("summary.json"));
    assert_eq!(summary["agents_lost"].as_array().map(Vec::len), Some(0), "{summary}");
    assert!(mem.join("logs/host.log").is_file());
}

/// FIFO and LIFO over a switching topology, a few seeds.
#[test]
fn memory_gives_the_multi_process_record_fifo() {
    for seed in [1, 7] {
        same_record("switching6-static.toml", 12, seed);
    }
}

/// Consensus rounds (CbDF) beside LIFO, FIFO and FIFO-PF.
#[test]
fn memory_gives_the_multi_process_record_cbdf() {
    for seed in [2, 5] {
        same_record("../tests/e2e/configs/compare-ring6.toml", 6, seed);
    }
}

/// Moving robots, LIFO.
#[test]
fn memory_gives_the_multi_process_record_moving() {
    same_record("ring6-moving-hetero.toml", 10, 11);
}

#[test]
fn a_scheduled_kill_is_refused_before_anything_starts() {
    let out = out_dir("memory_refused_scheduled");
    let output = spawn("../tests/e2e/configs/scheduled-ring6.toml", &out, &["--transport", "memory"]).wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("the scheduled kill of agent 2 at step 20") && stderr.contains(REASON), "{stderr}");
    assert!(!out.join("run.json").exists(), "a refused run wrote a record");
}

/// A robot's own program and the restart policy need a process per robot.
#[test]
fn a_robots_program_and_the_restart_policy_are_refused() {
    let program = crate::broken::broken_config("memory_refused_program", Some(&["--crash-at", "3"]), "");
    let policy = crate::broken::broken_config("memory_refused_policy", None, "\n[supervision]\nrestart = \"on-failure\"\n");
    for (cfg, what) in [(program, "robots[5].program"), (policy, "supervision.restart = \"on-failure\"")] {
        let out = out_dir(&format!("memory_refused_{}", cfg.file_stem().unwrap().to_string_lossy()));
        let output =
            swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--transport", "memory"]).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(what) && stderr.contains(REASON), "{stderr}");
        assert!(!out.join("run.json").exists(), "a refused run wrote a record");
    }
}

fn ctl(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["ctl", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    swarm(&all).output().unwrap()
}

#[test]
fn live_kills_and_restarts_are_refused_and_the_run_goes_on() {
    let out = out_dir("memory_refused_live");
    let child = spawn("../tests/e2e/configs/ctl-ring6.toml", &out, &["--transport", "memory", "--steps", "12", "--rate", "10"]);
    wait_for("step 2", Duration::from_secs(60), || last_step(&out) >= 2);
    for (args, what) in [(["kill", "2"], "a kill of agent 2"), (["restart", "2"], "a restart of agent 2")] {
        let answer = ctl(&out, &args);
        let stderr = String::from_utf8_lossy(&answer.stderr);
        assert!(!answer.status.success(), "ctl {args:?} was accepted");
        assert!(stderr.contains(what) && stderr.contains(REASON), "ctl {args:?}: {stderr}");
    }
    // A link fault is no process fault: accepted.
    assert!(ctl(&out, &["link-down", "0", "1"]).status.success());
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let refused = events(&out).iter().filter(|e| e["event"] == "control_refused").count();
    assert_eq!(refused, 2);
    // Every robot reported every step.
    let rows = estimates(&out);
    for agent in 0..6u16 {
        assert!(rows.iter().any(|r| r.agent == i64::from(agent) && r.step == 12), "agent {agent} missed the last step");
    }
}

#[test]
fn the_host_dying_loses_every_robot_and_leaves_nothing() {
    let out = out_dir("memory_host_killed");
    let child = spawn("../tests/e2e/configs/ctl-ring6.toml", &out, &["--transport", "memory", "--rate", "10"]);
    wait_for("step 2", Duration::from_secs(60), || last_step(&out) >= 2);
    let run_json = json(&out.join("run.json"));
    let host = agent_pids(&run_json)[0];
    assert!(Command::new("kill").args(["-9", &host.to_string()]).status().unwrap().success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(4), "{stderr}");
    let lost: Vec<u64> = events(&out)
        .iter()
        .filter(|e| e["event"] == "agent_exit" && e["lost"] == true && e["signal"] == 9)
        .map(|e| e["agent"].as_u64().unwrap())
        .collect();
    assert_eq!(lost, (0..6).collect::<Vec<u64>>());
    assert!(last_step(&out) < 60, "the run went on without robots");
    assert!(!pid_alive(host));
    assert_eq!(shm_leftovers(run_json["swarm_id"].as_str().unwrap()), Vec::<std::path::PathBuf>::new());
}
