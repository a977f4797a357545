//! Signals, as a terminal, a debugger, `kill`, `timeout`, systemd or a
//! container send them: a paused agent (or the whole process group)
//! resumes and loses nothing; agents die with an orchestrator killed at
//! any moment of the start-up; SIGTERM and SIGHUP stop a run as Ctrl-C
//! does; and the exit status says how the run ended.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use protocol::SwarmId;

use crate::broken::{broken_config, BROKEN, STEPS};
use crate::common::*;

/// `swarm run`'s exit status for a run stopped early, and for one that
/// lost an agent nobody asked to kill (README, "Exit status").
const EXIT_STOPPED: i32 = 3;
const EXIT_AGENT_LOST: i32 = 4;

/// Sends `signal` (`STOP`, `TERM`, ...) to `pid`, or to the process group
/// `-pid` when `group`.
fn send(signal: &str, pid: u32, group: bool) {
    let target = if group { format!("-{pid}") } else { pid.to_string() };
    let sent = Command::new("kill").args([&format!("-{signal}"), "--", &target]).status().unwrap();
    assert!(sent.success(), "kill -{signal} {target}");
}

/// `swarm run CONFIG --out OUT EXTRA...` in the background, in a process
/// group of its own (so that the group can be stopped without stopping
/// the test), with `mark` in its environment (its agents inherit it), and
/// SIGHUP as the default whatever this test inherited (under `nohup` the
/// orchestrator rightly ignores it).
fn start(cfg: &Path, out: &Path, extra: &[&str], mark: &str) -> Child {
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let mut cmd = swarm(&args);
    cmd.env("SWARM_E2E_MARK", mark).stdout(Stdio::piped()).stderr(Stdio::piped()).process_group(0);
    // SAFETY: only signal(2), async-signal-safe, between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            libc::signal(libc::SIGHUP, libc::SIG_DFL);
            Ok(())
        });
    }
    cmd.spawn().unwrap()
}

/// Waits for `child` to end, at most `timeout`; kills it after that.
fn finish(child: Child, timeout: Duration) -> Output {
    let pid = child.id();
    let start = Instant::now();
    let waiter = std::thread::spawn(move || child.wait_with_output().unwrap());
    while !waiter.is_finished() {
        if start.elapsed() > timeout {
            send("KILL", pid, true);
            let output = waiter.join().unwrap();
            panic!("swarm did not end within {timeout:?}: {}", String::from_utf8_lossy(&output.stderr));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    waiter.join().unwrap()
}

fn describe(output: &Output) -> String {
    format!(
        "{}\nstdout:\n{}\nstderr:\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

fn code(status: ExitStatus) -> Option<i32> {
    status.code()
}

/// Processes (not zombies) whose environment holds `SWARM_E2E_MARK=mark`.
fn marked(mark: &str) -> Vec<u32> {
    let needle = format!("SWARM_E2E_MARK={mark}");
    let Ok(entries) = std::fs::read_dir("/proc") else { return vec![] };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&pid| {
            std::fs::read(format!("/proc/{pid}/environ"))
                .is_ok_and(|env| env.split(|&b| b == 0).any(|var| var == needle.as_bytes()))
        })
        .filter(|&pid| pid_alive(pid))
        .collect()
}

/// Every agent of `dir`'s run reported every step 1..=`steps` (each
/// estimator, each target: the same row count for every agent and step).
fn every_agent_reported_every_step(dir: &Path, agents: usize, steps: u32) {
    let rows = estimates(dir);
    let per = |agent: i64, step: u32| rows.iter().filter(|r| r.agent == agent && r.step == step).count();
    let expected = per(0, 1);
    assert!(expected > 0, "agent 0 has no row at step 1");
    for step in 1..=steps {
        for agent in 0..agents {
            let agent = i64::try_from(agent).unwrap();
            assert_eq!(per(agent, step), expected, "agent {agent} at step {step}");
        }
    }
}

fn nothing_lost(dir: &Path) {
    let events = events(dir);
    let lost: Vec<_> = events.iter().filter(|e| e["event"] == "agent_exit" && e["lost"] == true).collect();
    assert!(lost.is_empty(), "agents lost: {lost:?}");
    let timeouts = events.iter().filter(|e| e["event"] == "clock_timeout").count();
    assert_eq!(timeouts, 0, "the clock gave up waiting for a paused agent");
    assert_eq!(json(&dir.join("summary.json"))["agents_lost"], serde_json::json!([]));
}

const PAUSED_STEPS: u32 = 40;

/// SIGSTOP for 3 s (15 steps at 5 per second; the step timeout is 5 s),
/// SIGCONT; later every agent at once for 2 s. Before the fix the resumed
/// agent exited with code 1 ("waiting for a command failed:
/// InterruptSignal").
#[test]
fn a_paused_agent_resumes_and_loses_nothing() {
    let out = out_dir("signals_pause_agent");
    let steps = PAUSED_STEPS.to_string();
    let child = start(&config("ring6-static-bearing.toml"), &out, &["--steps", &steps, "--rate", "5"], "pause-agent");
    wait_for("step 4", Duration::from_secs(60), || last_step(&out) >= 4);
    let pids = agent_pids(&json(&out.join("run.json")));
    send("STOP", pids[2], false);
    std::thread::sleep(Duration::from_secs(3));
    send("CONT", pids[2], false);
    let resumed_at = last_step(&out);
    wait_for("four more steps", Duration::from_secs(60), || last_step(&out) >= resumed_at + 4);
    let log = || std::fs::read_to_string(out.join("logs/agent-2.log")).unwrap_or_default();
    assert!(pid_alive(pids[2]), "agent 2 died when resumed: {}", log());
    for &pid in &pids {
        send("STOP", pid, false);
    }
    std::thread::sleep(Duration::from_secs(2));
    for &pid in &pids {
        send("CONT", pid, false);
    }
    let output = finish(child, Duration::from_secs(120));
    assert_eq!(code(output.status), Some(0), "{}", describe(&output));
    nothing_lost(&out);
    every_agent_reported_every_step(&out, 6, PAUSED_STEPS);
}

/// Ctrl-Z and `fg`: the whole process group, orchestrator and agents,
/// stopped for 2 s. Before the fix all six agents were lost.
#[test]
fn a_paused_process_group_resumes_and_loses_nothing() {
    let out = out_dir("signals_pause_group");
    let steps = PAUSED_STEPS.to_string();
    let child = start(&config("ring6-static-bearing.toml"), &out, &["--steps", &steps, "--rate", "5"], "pause-group");
    wait_for("step 4", Duration::from_secs(60), || last_step(&out) >= 4);
    let group = child.id();
    send("STOP", group, true);
    std::thread::sleep(Duration::from_secs(2));
    send("CONT", group, true);
    let output = finish(child, Duration::from_secs(120));
    assert_eq!(code(output.status), Some(0), "{}", describe(&output));
    nothing_lost(&out);
    every_agent_reported_every_step(&out, 6, PAUSED_STEPS);
}

/// SIGTERM to a stopped agent, another signal, then SIGCONT (systemd and
/// `timeout` send SIGTERM and SIGCONT): the termination request is not
/// lost to the signals after it, the agent ends cleanly (code 0, before
/// the run does), and the run, which did not ask for it, says so with exit
/// status 4. Before the fix only the last signal seen counted (here
/// SIGUSR1, whose handler runs last): the agent failed on the interrupted
/// wait with code 1, and with the retry alone it would have run on.
#[test]
fn a_termination_request_survives_the_sigcont_after_it() {
    let out = out_dir("signals_term_while_stopped");
    let child = start(&config("ring6-static-bearing.toml"), &out, &["--steps", "30", "--rate", "5"], "term-stopped");
    wait_for("step 4", Duration::from_secs(60), || last_step(&out) >= 4);
    let pids = agent_pids(&json(&out.join("run.json")));
    send("STOP", pids[1], false);
    send("TERM", pids[1], false);
    send("USR1", pids[1], false);
    std::thread::sleep(Duration::from_millis(300));
    send("CONT", pids[1], false);
    wait_for("agent 1 to end", Duration::from_secs(10), || !pid_alive(pids[1]));
    let output = finish(child, Duration::from_secs(60));
    assert_eq!(code(output.status), Some(EXIT_AGENT_LOST), "{}", describe(&output));
    let exit = events(&out).into_iter().find(|e| e["event"] == "agent_exit" && e["agent"] == 1).expect("agent 1's exit");
    let log = std::fs::read_to_string(out.join("logs/agent-1.log")).unwrap_or_default();
    assert_eq!((exit["code"].as_i64(), exit["signal"].as_i64()), (Some(0), None), "{exit}\n{log}");
    assert!(exit["step"].as_u64().unwrap() < 30, "{exit}");
}

/// `kill -9` of the orchestrator at several moments of a 16-agent
/// start-up, counted from its first agent's start (while it starts the
/// others, while they open their ports, around their `Ready`): two
/// seconds later no agent of the run is alive. Before the fix all 16
/// stayed for good when the kill came before their `Ready`. Whatever is
/// left is killed, and the runs' shared memory removed.
#[test]
fn agents_die_with_an_orchestrator_killed_during_start_up() {
    let _cpu = cpu_exclusive();
    let mut survivors: Vec<(u64, Vec<u32>)> = Vec::new();
    let mut runs: Vec<PathBuf> = Vec::new();
    for delay_ms in [0, 50, 150, 300, 600, 1000] {
        let out = out_dir(&format!("signals_startup_{delay_ms}"));
        let mark = format!("startup-{}-{delay_ms}", std::process::id());
        let mut child = start(&config("scale16.toml"), &out, &["--steps", "5"], &mark);
        // The orchestrator itself carries the mark too.
        let started = Instant::now();
        while marked(&mark).len() < 2 {
            assert!(started.elapsed() < Duration::from_secs(60), "no agent started");
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(Duration::from_millis(delay_ms));
        let spawned = marked(&mark).len() - 1;
        send("KILL", child.id(), false);
        let _ = child.wait();
        std::thread::sleep(Duration::from_secs(2));
        let alive = marked(&mark);
        eprintln!("kill -9 {delay_ms} ms after the first agent: {spawned} agent(s) started, {} alive 2 s later", alive.len());
        for &pid in &alive {
            send("KILL", pid, false);
        }
        survivors.push((delay_ms, alive));
        runs.push(out);
    }
    for out in &runs {
        // No run.json: killed before it had shared memory.
        let Ok(text) = std::fs::read_to_string(out.join("run.json")) else { continue };
        let run_json: serde_json::Value = serde_json::from_str(&text).unwrap();
        let id = run_json["swarm_id"].as_str().unwrap();
        // Only this test's dead runs: `swarm clean` would also take the
        // leftovers another test is looking at.
        transport::clean::remove_run(SwarmId(u64::from_str_radix(id, 16).unwrap()));
        assert_eq!(shm_leftovers(id), Vec::<PathBuf>::new());
    }
    assert!(survivors.iter().all(|(_, alive)| alive.is_empty()), "agents outlived their orchestrator: {survivors:?}");
}

/// SIGTERM or SIGHUP mid-run: the run stops as on Ctrl-C, with the
/// stopped-early exit status, a complete summary.json that says so, no
/// control socket, no shared memory and no agent left. Before the fix the
/// orchestrator died on the spot and left all of them.
fn stops_like_ctrl_c(signal: &str) {
    let out = out_dir(&format!("signals_stop_{signal}"));
    let child = start(&config("ring6-static-bearing.toml"), &out, &["--steps", "200", "--rate", "5"], &format!("stop-{signal}"));
    wait_for("step 5", Duration::from_secs(60), || last_step(&out) >= 5);
    assert!(out.join("control.sock").exists(), "no control socket while running: this test proves nothing");
    send(signal, child.id(), false);
    let output = finish(child, Duration::from_secs(60));
    assert_eq!(code(output.status), Some(EXIT_STOPPED), "{}", describe(&output));
    assert!(String::from_utf8_lossy(&output.stderr).contains(&format!("by SIG{signal}")), "{}", describe(&output));

    let summary = json(&out.join("summary.json"));
    let completed = summary["steps_completed"].as_u64().unwrap();
    assert!((5..200).contains(&completed), "steps_completed {completed}");
    assert_eq!(summary["stopped_early"], true);
    for key in ["estimators", "wall_time_s", "agents_lost", "topology", "messages"] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}: {summary}");
    }
    assert!(summary["estimators"]["cf"]["final_mean_error"].is_number(), "{summary}");
    assert!(events(&out).iter().any(|e| e["event"] == "stop_requested"));
    assert!(!out.join("control.sock").exists(), "control.sock left behind");
    let run_json = json(&out.join("run.json"));
    assert!(agent_pids(&run_json).iter().all(|&p| !pid_alive(p)), "an agent outlived swarm");
    let id = run_json["swarm_id"].as_str().unwrap();
    assert_eq!(shm_leftovers(id), Vec::<PathBuf>::new(), "shared memory left behind");
}

#[test]
fn sigterm_stops_the_run_like_ctrl_c() {
    stops_like_ctrl_c("TERM");
}

#[test]
fn sighup_stops_the_run_like_ctrl_c() {
    stops_like_ctrl_c("HUP");
}

fn run_broken(test: &str, args: Option<&[&str]>, extra: &str) -> (PathBuf, Output) {
    let cfg = broken_config(test, args, extra);
    let out = out_dir(test);
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    (out, output)
}

/// A robot that crashes is a loss nobody asked for: exit status 4, with
/// the reason; the record is complete all the same.
#[test]
fn an_agent_lost_without_being_asked_gives_its_exit_status() {
    let (out, output) = run_broken("signals_crash", Some(&["--crash-at", "5"]), "");
    assert_eq!(code(output.status), Some(EXIT_AGENT_LOST), "{}", describe(&output));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains(&format!("agent(s) {BROKEN} lost without a requested kill")), "{stderr}");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["steps_completed"], STEPS);
    assert_eq!(summary["stopped_early"], false);
    assert_eq!(summary["agents_lost"][0]["agent"], BROKEN);
}

/// A scheduled kill is asked for: the run exits 0 although it lost the
/// robot (as after `swarm ctl kill`, control.rs).
#[test]
fn a_run_that_lost_only_agents_it_was_asked_to_kill_exits_0() {
    let kill = format!("\n[[actions]]\nat = 5\ndo = \"kill\"\nagent = {BROKEN}\n");
    let (out, output) = run_broken("signals_asked_kill", None, &kill);
    assert_eq!(code(output.status), Some(0), "{}", describe(&output));
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["agents_lost"][0]["agent"], BROKEN, "the kill happened: {summary}");
    assert_eq!(summary["stopped_early"], false);
}
