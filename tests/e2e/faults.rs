//! An agent killed mid-run: the others finish, the loss is recorded with
//! its exit status, and nothing is left behind.

use std::time::Duration;

use crate::common::*;

#[test]
fn a_killed_agent_is_noticed_and_the_run_completes() {
    let out = out_dir("kill");
    let child = spawn("ring6-static-hetero.toml", &out, &["--steps", "30", "--rate", "10"]);
    wait_for("step 5", Duration::from_secs(60), || last_step(&out) >= 5);
    let run_json = json(&out.join("run.json"));
    let pids = agent_pids(&run_json);
    let victim = pids[3];
    let killed = std::process::Command::new("kill").args(["-9", &victim.to_string()]).status().unwrap();
    assert!(killed.success());
    let output = child.wait_with_output().unwrap();
    // A kill from outside is a loss nobody asked for: exit status 4.
    assert_eq!(output.status.code(), Some(4), "swarm: {}", String::from_utf8_lossy(&output.stderr));

    let events = events(&out);
    let exit = events
        .iter()
        .find(|e| e["event"] == "agent_exit" && e["agent"] == 3)
        .expect("agent 3's exit recorded");
    assert_eq!(exit["signal"], 9, "{exit}");
    assert_eq!(exit["lost"], true);
    assert_eq!(exit["pid"], victim);
    let killed_at = exit["step"].as_u64().unwrap();
    assert!((5..30).contains(&killed_at), "killed at step {killed_at}");

    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["steps_completed"], 30);
    let lost = summary["agents_lost"].as_array().unwrap();
    assert_eq!(lost.len(), 1);
    assert_eq!(lost[0]["agent"], 3);

    // The others reported every step; agent 3 stopped.
    let mut at_end: Vec<i64> = estimates(&out).iter().filter(|r| r.step == 30).map(|r| r.agent).collect();
    at_end.sort_unstable();
    assert_eq!(at_end, [-1, 0, 1, 2, 4, 5], "CF and the five survivors reach the end");
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(table.contains("agent 3 lost"), "{table}");

    assert!(pids.iter().all(|&p| !pid_alive(p)), "an agent outlived swarm");
    let swarm_id = run_json["swarm_id"].as_str().unwrap();
    assert_eq!(shm_leftovers(swarm_id), Vec::<std::path::PathBuf>::new(), "shared memory left behind");
}

/// `kill -9` of the orchestrator and every agent leaves shared memory
/// behind; `swarm clean` removes it, and leaves running swarms alone.
#[test]
fn swarm_clean_removes_what_a_killed_run_left() {
    let out = out_dir("killed_run");
    let mut child = spawn("ring6-static-hetero.toml", &out, &["--rate", "10"]);
    wait_for("step 3", Duration::from_secs(60), || last_step(&out) >= 3);
    let run_json = json(&out.join("run.json"));
    let swarm_id = run_json["swarm_id"].as_str().unwrap().to_owned();
    child.kill().unwrap();
    let _ = child.wait();
    for pid in agent_pids(&run_json) {
        let _ = std::process::Command::new("kill").args(["-9", &pid.to_string()]).status();
    }
    wait_for("the agents to die", Duration::from_secs(10), || agent_pids(&run_json).iter().all(|&p| !pid_alive(p)));
    assert!(!shm_leftovers(&swarm_id).is_empty(), "a killed run left nothing? then this test proves nothing");

    let cleaned = swarm(&["clean"]).output().unwrap();
    assert!(cleaned.status.success(), "{}", String::from_utf8_lossy(&cleaned.stderr));
    assert_eq!(shm_leftovers(&swarm_id), Vec::<std::path::PathBuf>::new());
    // The record holds the steps before the kill (a row cut by the kill
    // itself may be incomplete; crash-safe records are a later issue).
    assert!(estimates(&out).len() >= 3 * 7);
}

/// Agents that cannot start (here: a program that exits at once) make the
/// run fail loudly instead of recording an empty success.
#[test]
fn a_swarm_whose_agents_never_start_fails() {
    let out = out_dir("no_agents");
    let cfg = config("ring6-static-hetero.toml");
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .env("SWARM_AGENT_BIN", "/bin/false")
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("no agent got to step 1"), "{stderr}");
    let exits = events(&out).into_iter().filter(|e| e["event"] == "agent_exit" && e["code"] == 1).count();
    assert_eq!(exits, 6, "every failed start is recorded with its exit code");
}
