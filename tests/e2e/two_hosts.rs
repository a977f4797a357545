//! A swarm across two hosts (issue 14): two network namespaces joined by a
//! veth pair, each process tree with a /dev/shm of its own (a tmpfs in a
//! mount namespace of its own, so shared memory cannot quietly bridge
//! them), `swarm` in namespace a with the even robots, the odd ones
//! started in namespace b through their host's launcher
//! (`tests/e2e/configs/two-hosts-netns.toml`). Each test makes its own
//! namespaces (unique names) and removes them, and what runs in them,
//! even when it panics; it skips, saying so, only where the machine
//! refuses to create a namespace.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use crate::common::*;
use crate::zenoh::{files_under, summary_but_timing, SAME_FILES};

const TEMPLATE: &str = "tests/e2e/configs/two-hosts-netns.toml";
/// Where the template's one-host part ends.
const HOSTS_MARK: &str = "# --- hosts";
/// Runs `"$0" "$@"` with a /dev/shm of its own (in `unshare --mount`).
const OWN_SHM: &str = "mount -t tmpfs -o size=64m swarm-shm /dev/shm && exec \"$0\" \"$@\"";

fn ip(args: &[&str]) -> Result<String, String> {
    let out = Command::new("ip").args(args).output().map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(format!("ip {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim()))
    }
}

/// Two network namespaces, a (10.77.0.1) and b (10.77.0.2), joined by a
/// veth pair; dropping it kills what still runs in them and deletes them.
struct TwoHosts {
    a: String,
    b: String,
    veth_b: String,
}

impl TwoHosts {
    /// `None` (and a line on stderr) where namespaces cannot be made.
    fn create(test: &str) -> Option<Self> {
        static MADE: AtomicU32 = AtomicU32::new(0);
        let id = format!("{}{}", std::process::id() % 100_000, MADE.fetch_add(1, Ordering::Relaxed));
        let hosts = TwoHosts { a: format!("swt{id}a"), b: format!("swt{id}b"), veth_b: format!("swv{id}b") };
        let veth_a = format!("swv{id}a");
        if let Err(e) = ip(&["netns", "add", &hosts.a]) {
            eprintln!("skipping {test}: this machine refuses to create network namespaces ({e}); the test needs root, as CI has");
            // Nothing to remove.
            std::mem::forget(hosts);
            return None;
        }
        let (a, b) = (hosts.a.as_str(), hosts.b.as_str());
        for step in [
            vec!["netns", "add", b],
            vec!["-n", a, "link", "add", &veth_a, "type", "veth", "peer", "name", &hosts.veth_b, "netns", b],
            vec!["-n", a, "addr", "add", "10.77.0.1/24", "dev", &veth_a],
            vec!["-n", b, "addr", "add", "10.77.0.2/24", "dev", &hosts.veth_b],
            vec!["-n", a, "link", "set", &veth_a, "up"],
            vec!["-n", b, "link", "set", &hosts.veth_b, "up"],
            vec!["-n", a, "link", "set", "lo", "up"],
            vec!["-n", b, "link", "set", "lo", "up"],
        ] {
            ip(&step).unwrap_or_else(|e| panic!("setting up the namespaces: {e}"));
        }
        Some(hosts)
    }

    /// Host b's end of the veth goes down (`false`) or up.
    fn link(&self, up: bool) {
        ip(&["-n", &self.b, "link", "set", &self.veth_b, if up { "up" } else { "down" }]).unwrap();
    }

    /// The processes running in namespace `ns`.
    fn pids(ns: &str) -> Vec<u32> {
        ip(&["netns", "pids", ns]).map(|o| o.split_whitespace().filter_map(|p| p.parse().ok()).collect()).unwrap_or_default()
    }

    /// The template with host b's launcher in this namespace b, edited by
    /// `edit`, written for test `tag`.
    fn config(&self, tag: &str, edit: impl FnOnce(String) -> String) -> PathBuf {
        let text = std::fs::read_to_string(repo().join(TEMPLATE)).unwrap();
        assert!(text.contains("\"swarm-b\""));
        let path = config_path(&format!("{tag}.toml"));
        std::fs::write(&path, edit(text.replace("\"swarm-b\"", &format!("{:?}", self.b)))).unwrap();
        path
    }

    /// `swarm run CONFIG --out OUT --transport zenoh EXTRA...` in
    /// namespace a, with a /dev/shm of its own.
    fn swarm(&self, config: &Path, out: &Path, extra: &[&str]) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.a, "unshare", "--mount", "sh", "-c", OWN_SHM, SWARM, "run"])
            .arg(config)
            .arg("--out")
            .arg(out)
            .args(["--transport", "zenoh"])
            .args(extra)
            .current_dir(repo());
        cmd
    }
}

impl Drop for TwoHosts {
    fn drop(&mut self) {
        for ns in [&self.a, &self.b] {
            for pid in Self::pids(ns) {
                // SAFETY: kill takes a pid and a signal number.
                unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            }
            // Its veth end goes with it (and the pair with either end).
            let _ = ip(&["netns", "del", ns]);
        }
    }
}

fn config_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e").join("two_hosts_configs");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn succeeded(output: &Output) {
    assert!(
        output.status.success(),
        "swarm run failed: {}\nstdout:\n{}\nstderr:\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

fn ctl(dir: &Path, args: &[&str]) -> u32 {
    let mut all = vec!["ctl", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = swarm(&all).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "ctl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    stdout.trim().rsplit(' ').next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("ctl {args:?}: {stdout:?}"))
}

fn reported(dir: &Path, agent: i64, step: u32) -> bool {
    estimates(dir).iter().any(|r| r.agent == agent && r.step == step)
}

/// The static target over two hosts gives the one-host iceoryx2 record of
/// the same seed, byte for byte (estimates, truth, topology, measurements,
/// robots, every PDF, summary.json but wall time), with no neighbour's
/// message missing; nothing is left running on either host.
#[test]
fn two_hosts_give_the_one_host_record() {
    let Some(hosts) = TwoHosts::create("two_hosts_give_the_one_host_record") else { return };
    let one = out_dir("two_hosts_one_host_iox");
    let two = out_dir("two_hosts_netns");
    let text = std::fs::read_to_string(repo().join(TEMPLATE)).unwrap();
    let single = config_path("one-host.toml");
    std::fs::write(&single, &text[..text.find(HOSTS_MARK).unwrap()]).unwrap();
    let s = single.to_str().unwrap();
    succeeded(&swarm(&["run", s, "--out", one.to_str().unwrap(), "--transport", "iox"]).output().unwrap());
    let config = hosts.config("same-record", |t| t);
    succeeded(&hosts.swarm(&config, &two, &[]).output().unwrap());

    for f in SAME_FILES {
        let (a, b) = (std::fs::read(one.join(f)).unwrap(), std::fs::read(two.join(f)).unwrap());
        assert!(a == b, "{f} differs between one host (iceoryx2) and two (zenoh)");
    }
    let pdfs = files_under(&one.join("pdf"));
    assert!(!pdfs.is_empty());
    assert_eq!(pdfs, files_under(&two.join("pdf")));
    for f in &pdfs {
        let (a, b) = (std::fs::read(one.join("pdf").join(f)).unwrap(), std::fs::read(two.join("pdf").join(f)).unwrap());
        assert!(a == b, "pdf/{} differs", f.display());
    }
    let summary = summary_but_timing(&two, false);
    assert_eq!(summary_but_timing(&one, false), summary);
    assert_eq!(summary["messages"]["never_came"], 0, "{summary}");
    let run_json = json(&two.join("run.json"));
    assert_eq!(run_json["transport"], "zenoh");
    assert_eq!(run_json["hosts"]["listen"], "tcp/10.77.0.1:7447");
    assert_eq!(run_json["hosts"]["hosts"][1]["robots"], serde_json::json!([1, 3, 5]));
    assert!(agent_pids(&run_json).iter().all(|&p| !pid_alive(p)), "an agent outlived its run");
    assert_eq!(TwoHosts::pids(&hosts.b), Vec::<u32>::new(), "something still runs on host b");
}

/// Host b's veth goes down for longer than the step timeout and comes
/// back: the record shows the loss (the even robots' neighbours' messages
/// that never came, `messages_never_came` events during the outage, b's
/// reports missing the clock), the emulated link set still applies on
/// top (link 0-1 down from step 3 for 20 steps), and the run finishes
/// with every agent alive and reporting the last step.
#[test]
fn a_link_down_between_hosts_is_recorded_as_lost_messages() {
    let Some(hosts) = TwoHosts::create("a_link_down_between_hosts_is_recorded_as_lost_messages") else { return };
    let out = out_dir("two_hosts_link_down");
    let steps = 30;
    let config = hosts.config("link-down", |t| {
        t.replace("steps = 20", &format!("steps = {steps}")).replace("step_timeout_ms = 5000", "step_timeout_ms = 1500")
            + "\n[[actions]]\nat = 3\ndo = \"link-down\"\nlink = [0, 1]\nfor = 20\n"
    });
    let child = hosts.swarm(&config, &out, &["--rate", "5"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    wait_for("step 8", Duration::from_secs(60), || last_step(&out) >= 8);
    let down_at = last_step(&out);
    hosts.link(false);
    std::thread::sleep(Duration::from_secs(3));
    let up_at = last_step(&out) + 1;
    hosts.link(true);
    let output = child.wait_with_output().unwrap();
    succeeded(&output);

    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["steps_completed"], steps, "{summary}");
    assert_eq!(summary["agents_lost"], serde_json::json!([]), "{summary}");
    let never_came = summary["messages"]["never_came"].as_u64().unwrap();
    assert!(never_came > 0, "the outage lost nothing: {summary}");
    assert!(summary["messages"]["dropped_link_down"].as_u64().unwrap() > 0, "{summary}");
    let events = events(&out);
    let missing: Vec<&serde_json::Value> = events.iter().filter(|e| e["event"] == "messages_never_came").collect();
    assert!(!missing.is_empty());
    let counted: u64 = missing.iter().map(|e| e["never_came"].as_u64().unwrap()).sum();
    assert_eq!(counted, never_came);
    for e in &missing {
        let k = e["step"].as_u64().unwrap() as u32;
        assert!(k > down_at && k <= up_at + 6, "a message missing at step {k}, the veth was down from step {down_at} to {up_at}: {e}");
    }
    assert!(missing.iter().any(|e| e["agent"].as_u64().unwrap() % 2 == 0), "host a's robots missed nothing");
    assert!(
        events.iter().any(|e| e["event"] == "clock_timeout" && e["agent"].as_u64().unwrap() % 2 == 1),
        "no report of host b missed the clock"
    );
    for agent in 0..6 {
        assert!(reported(&out, agent, steps), "agent {agent} did not report the last step");
    }
    // The emulated link set on top of the real one.
    let topology = topology(&out);
    for k in 1..=steps {
        let l = links_at(&topology, k);
        assert_eq!(l.contains(&(0, 1)) || l.contains(&(1, 0)), !(3..23).contains(&k), "link 0-1 at step {k}");
    }
    assert_eq!(TwoHosts::pids(&hosts.b), Vec::<u32>::new(), "something still runs on host b");
}

/// `swarm ctl kill` and `restart` of a robot on host b go through its
/// launcher; when `swarm` itself is killed, nothing is left running on
/// either host.
#[test]
fn agents_on_another_host_are_killed_restarted_and_never_outlive_swarm() {
    let Some(hosts) = TwoHosts::create("agents_on_another_host_are_killed_restarted_and_never_outlive_swarm") else { return };
    let out = out_dir("two_hosts_ctl");
    let config = hosts.config("ctl", |t| t.replace("steps = 20", "steps = 500"));
    let mut child = hosts.swarm(&config, &out, &["--rate", "10"]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    wait_for("step 3", Duration::from_secs(60), || last_step(&out) >= 3);
    let on_b = TwoHosts::pids(&hosts.b);
    assert_eq!(on_b.len(), 3, "host b runs robots 1, 3 and 5");
    // Each in a mount namespace of its own (its own /dev/shm), none the
    // orchestrator's.
    let mount_ns = |pid: u32| std::fs::read_link(format!("/proc/{pid}/ns/mnt")).unwrap();
    let mut spaces: Vec<PathBuf> = on_b.iter().map(|&p| mount_ns(p)).collect();
    spaces.push(mount_ns(child.id()));
    spaces.sort();
    spaces.dedup();
    assert_eq!(spaces.len(), 4, "a /dev/shm shared between host b's agents or with swarm");
    let kill = ctl(&out, &["kill", "3"]);
    wait_for("two steps after the kill", Duration::from_secs(30), || last_step(&out) >= kill + 2);
    assert_eq!(TwoHosts::pids(&hosts.b).len(), 2, "the kill ended agent 3 on host b");
    assert!(!reported(&out, 3, kill + 1));
    let restart = ctl(&out, &["restart", "3"]);
    wait_for("agent 3 reporting again", Duration::from_secs(30), || reported(&out, 3, restart + 1));
    assert_eq!(TwoHosts::pids(&hosts.b).len(), 3, "the restart started agent 3 on host b");
    let events = events(&out);
    assert!(events.iter().any(|e| e["event"] == "agent_exit" && e["agent"] == 3 && e["signal"] == 9));
    assert!(events.iter().any(|e| e["event"] == "agent_start" && e["agent"] == 3 && e["restart"] == true));

    child.kill().unwrap();
    let _ = child.wait();
    wait_for("nothing left on host b", Duration::from_secs(15), || TwoHosts::pids(&hosts.b).is_empty());
    wait_for("nothing left on host a", Duration::from_secs(15), || TwoHosts::pids(&hosts.a).is_empty());
}

/// Host b cut off for longer than a Zenoh lease (10 s): its robots exit by
/// themselves on host b (their orchestrator's liveliness went), and the
/// run goes on with host a's robots to the end. Host b's launcher here
/// outlives its agent (as an ssh to a host that cannot be reached does:
/// no exit comes back), so the robots are recorded lost as unreachable
/// when their liveliness goes, once each, and what ran them is ended.
#[test]
fn an_unreachable_host_s_robots_are_recorded_lost() {
    let Some(hosts) = TwoHosts::create("an_unreachable_host_s_robots_are_recorded_lost") else { return };
    let out = out_dir("two_hosts_unreachable");
    let config = hosts.config("unreachable", |t| {
        t.replace("steps = 20", "steps = 60")
            .replace("step_timeout_ms = 5000", "step_timeout_ms = 2000")
            .replace(r#"exec \"$0\" \"$@\""#, r#"\"$0\" \"$@\"; exec sleep 120"#)
    });
    assert!(std::fs::read_to_string(&config).unwrap().contains("exec sleep 120"));
    let child = hosts.swarm(&config, &out, &["--rate", "5"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    wait_for("step 5", Duration::from_secs(60), || last_step(&out) >= 5);
    hosts.link(false);
    wait_for("host b's robots gone", Duration::from_secs(40), || TwoHosts::pids(&hosts.b).is_empty());
    hosts.link(true);
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(4), "robots lost: {}", String::from_utf8_lossy(&output.stderr));
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["steps_completed"], 60, "{summary}");
    let mut lost: Vec<u64> = summary["agents_lost"].as_array().unwrap().iter().map(|l| l["agent"].as_u64().unwrap()).collect();
    lost.sort_unstable();
    assert_eq!(lost, [1, 3, 5], "{summary}");
    let events = events(&out);
    let mut unreachable: Vec<u64> =
        events.iter().filter(|e| e["event"] == "agent_unreachable").map(|e| e["agent"].as_u64().unwrap()).collect();
    unreachable.sort_unstable();
    assert_eq!(unreachable, [1, 3, 5], "{events:?}");
    for agent in [0, 2, 4] {
        assert!(reported(&out, agent, 60), "agent {agent} did not report the last step");
    }
}
