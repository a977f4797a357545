//! The control socket under misuse, against the real binaries: its mode
//! and who may use it, idle connections, oversized frames, floods of
//! connections (past the fd limit too); and `swarm clean` with dead runs
//! whose iceoryx2 files were tampered with.

use std::io::{ErrorKind, Read, Write};
use std::os::unix::fs::PermissionsExt;
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// Two robots on a line, paced: cheap, and alive for as long as a test
/// needs (each test stops its run itself).
const CONFIG: &str = r#"
name = "ctl-socket"

[run]
steps = 3000
seed = 5

[field]
x = [0.0, 40.0]
y = [0.0, 40.0]
nx = 20
ny = 20

[network]
topology = "line"

[estimation]
estimators = ["lifo"]

[[targets]]
motion = { kind = "static", at = [25.0, 15.0] }

[[robots]]
sensor = { kind = "range", sigma = 3.0 }
motion = { kind = "static", at = [5.0, 5.0] }

[[robots]]
sensor = { kind = "bearing", sigma = 0.5 }
motion = { kind = "static", at = [35.0, 30.0] }
"#;

/// What the orchestrator promises (orchestrator/src/control/server.rs).
const MAX_CONNECTIONS: usize = 64;
const REQUEST_DEADLINE: Duration = Duration::from_secs(2);

/// Room for the tests' own connections (several of these tests run at
/// once, each holding hundreds).
fn raise_own_fd_limit() {
    let got = rlimit::increase_nofile_limit(8192).unwrap_or(0);
    assert!(got >= 2048, "the tests need 2048 file descriptors; the limit is {got}");
}

fn kill(signal: &str, pid: u32) {
    let _ = Command::new("kill").args([signal, &pid.to_string()]).status();
}

/// A `swarm run` in the background, started through `sh` so a test can
/// set its umask or fd limit first. Stopped (Ctrl-C, then SIGKILL of it
/// and its agents) when dropped, so a failing test leaves no processes.
struct Live {
    child: Child,
    dir: PathBuf,
}

impl Live {
    fn start(test: &str, shell_setup: &str) -> Live {
        let dir = out_dir(test);
        let cfg = dir.with_extension("toml");
        std::fs::write(&cfg, CONFIG).unwrap();
        let script = format!("{shell_setup} exec \"$0\" \"$@\"");
        let child = Command::new("sh")
            .args(["-c", &script, SWARM, "run", cfg.to_str().unwrap(), "--out", dir.to_str().unwrap()])
            .args(["--rate", "10"])
            .current_dir(repo())
            .stdout(Stdio::null())
            // A file, not a pipe nobody reads: a full pipe would block it.
            .stderr(std::fs::File::create(dir.with_extension("stderr")).unwrap())
            .spawn()
            .expect("sh starts");
        let live = Live { child, dir };
        wait_for("the control socket and step 1", Duration::from_secs(60), || {
            live.socket().exists() && last_step(&live.dir) >= 1
        });
        live
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    fn socket(&self) -> PathBuf {
        self.dir.join("control.sock")
    }

    fn agents(&self) -> Vec<u32> {
        agent_pids(&json(&self.dir.join("run.json")))
    }

    fn connect(&self) -> UnixStream {
        UnixStream::connect(self.socket()).unwrap_or_else(|e| panic!("connect {}: {e}", self.socket().display()))
    }

    /// `swarm ctl DIR status`, which must succeed within `within`.
    fn status(&self, within: Duration) -> String {
        let out = ctl(&self.dir, &["status"], within).unwrap_or_else(|e| panic!("ctl status: {e}"));
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(out.status.success(), "ctl status failed: {}", String::from_utf8_lossy(&out.stderr));
        stdout
    }

    /// Kills the orchestrator and its agents with SIGKILL and waits until
    /// they are gone: what a crash leaves.
    fn kill_9(mut self) -> String {
        let id = json(&self.dir.join("run.json"))["swarm_id"].as_str().expect("a swarm id").to_owned();
        let agents = self.agents();
        kill("-9", self.pid());
        for &pid in &agents {
            kill("-9", pid);
        }
        let _ = self.child.wait();
        wait_for("the agents to die", Duration::from_secs(10), || agents.iter().all(|&p| !pid_alive(p)));
        id
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_some() {
            return;
        }
        let agents = std::fs::read_to_string(self.dir.join("run.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .map(|v| agent_pids(&v))
            .unwrap_or_default();
        kill("-INT", self.pid());
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(15) {
            if self.child.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        for pid in agents {
            kill("-9", pid);
        }
        let _ = self.child.wait();
    }
}

/// Runs `program args` and waits at most `within`; kills it after that.
fn bounded(mut cmd: Command, within: Duration) -> Result<Output, String> {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().map_err(|e| e.to_string())?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => return child.wait_with_output().map_err(|e| e.to_string()),
            Ok(None) if start.elapsed() < within => std::thread::sleep(Duration::from_millis(20)),
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("no answer within {within:?}"));
            }
            Err(e) => return Err(e.to_string()),
        }
    }
}

fn ctl(dir: &Path, args: &[&str], within: Duration) -> Result<Output, String> {
    let mut cmd = swarm(&["ctl", dir.to_str().unwrap()]);
    cmd.args(args);
    bounded(cmd, within)
}

/// Whether the other end closed `stream` within `within` (whatever it
/// sent first is read and dropped).
fn closed_by_peer(stream: &mut UnixStream, within: Duration) -> bool {
    let start = Instant::now();
    let mut buf = [0u8; 4096];
    while start.elapsed() < within {
        let _ = stream.set_read_timeout(Some(within.saturating_sub(start.elapsed()).max(Duration::from_millis(10))));
        match stream.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
            // Reset: closed with our bytes unread.
            Err(_) => return true,
        }
    }
    false
}

fn status_field(pid: u32, field: &str) -> u64 {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(field)?.trim().strip_suffix("kB")?.trim().parse().ok())
        .unwrap_or_else(|| panic!("no {field} in /proc/{pid}/status"))
}

fn rss_mb(pid: u32) -> f64 {
    status_field(pid, "VmRSS:") as f64 / 1024.0
}

fn open_fds(pid: u32) -> usize {
    std::fs::read_dir(format!("/proc/{pid}/fd")).map(|d| d.count()).unwrap_or(0)
}

/// The soft RLIMIT_NOFILE of `pid`.
fn fd_limit(pid: u32) -> usize {
    let text = std::fs::read_to_string(format!("/proc/{pid}/limits")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("Max open files")?.split_whitespace().next()?.parse().ok())
        .expect("a Max open files line")
}

#[test]
fn the_socket_is_private_whatever_the_umask() {
    let live = Live::start("ctl_socket_umask", "umask 000 &&");
    let mode = std::fs::metadata(live.socket()).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "control.sock has mode {mode:o} under umask 000");
    // The orchestrator really runs under umask 000.
    let status = std::fs::read_to_string(format!("/proc/{}/status", live.pid())).unwrap();
    assert!(status.lines().any(|l| l.split_whitespace().eq(["Umask:", "0000"])), "the umask did not reach the run");
    assert!(live.status(Duration::from_secs(20)).contains("live agents: [0, 1]"));

    // Another user, even with the socket opened to everyone by hand, is
    // refused by the peer check and kills nothing. Needs root to become
    // someone else.
    let setpriv = Path::new("/usr/bin/setpriv");
    let ours = std::fs::read_to_string("/proc/self/status").unwrap();
    let root = ours.lines().any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0"));
    if !root || !setpriv.exists() {
        eprintln!("not root or no setpriv: the other-user half of this test is skipped");
        return;
    }
    std::fs::set_permissions(live.socket(), std::fs::Permissions::from_mode(0o666)).unwrap();
    let mut cmd = Command::new(setpriv);
    cmd.args(["--reuid=65534", "--regid=65534", "--clear-groups", SWARM, "ctl", live.dir.to_str().unwrap(), "kill", "0"]);
    let out = bounded(cmd, Duration::from_secs(20)).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "another user's kill was accepted: {}", String::from_utf8_lossy(&out.stdout));
    // Refused by the peer check (which names the uid), or before it by the
    // file system, when a folder above the run (a private temp dir, as a
    // clone in `mktemp -d`) is closed to that user.
    assert!(stderr.contains("uid 65534") || stderr.contains("Permission denied"), "not refused for who it is: {stderr}");
    std::thread::sleep(Duration::from_millis(500));
    assert!(live.status(Duration::from_secs(20)).contains("live agents: [0, 1]"), "agent 0 was killed");
}

#[test]
fn status_is_answered_while_300_idle_connections_are_open() {
    raise_own_fd_limit();
    let live = Live::start("ctl_socket_idle300", "");
    let before = open_fds(live.pid());
    let idle: Vec<UnixStream> = (0..300).map(|_| live.connect()).collect();
    let start = Instant::now();
    let status = live.status(Duration::from_secs(20));
    let took = start.elapsed();
    eprintln!("status with 300 idle connections open: {took:?}");
    assert!(status.contains("live agents: [0, 1]"), "{status}");
    assert!(took < Duration::from_secs(5), "status took {took:?}");
    // The orchestrator holds at most its cap of them (and a few it is
    // closing to make room).
    let during = open_fds(live.pid());
    assert!(during <= before + MAX_CONNECTIONS + 32, "{before} fds before, {during} with 300 idle connections");
    drop(idle);
}

#[test]
fn oversized_frames_are_refused_before_allocating() {
    raise_own_fd_limit();
    let live = Live::start("ctl_socket_oversize", "");
    let before = rss_mb(live.pid());
    let body = vec![7u8; (1 << 20) - 1];
    let mut streams = Vec::new();
    for _ in 0..300 {
        let mut s = live.connect();
        s.set_write_timeout(Some(Duration::from_secs(5))).unwrap();
        // A 1 MiB frame announced, and all but its last byte sent: the
        // old server sat on a full buffer per connection. Write errors are
        // the server hanging up, as it should.
        let _ = s.write_all(&(1u32 << 20).to_le_bytes()).and_then(|()| s.write_all(&body));
        streams.push(s);
    }
    let mut peak = rss_mb(live.pid());
    let mut open = 0;
    for s in streams.iter_mut() {
        open += usize::from(!closed_by_peer(s, Duration::from_secs(5)));
        peak = peak.max(rss_mb(live.pid()));
    }
    eprintln!("orchestrator RSS: {before:.1} MB before, {peak:.1} MB at most with 300 connections announcing 1 MiB");
    assert!(peak < 100.0, "RSS {peak:.1} MB (from {before:.1} MB)");
    assert_eq!(open, 0, "connections announcing 1 MiB still open after 5 s");
    drop(streams);
    assert!(live.status(Duration::from_secs(20)).contains("live agents: [0, 1]"));
}

#[test]
fn an_idle_connection_is_closed_after_the_deadline() {
    let live = Live::start("ctl_socket_deadline", "");
    let mut silent = live.connect();
    let mut partial = live.connect();
    partial.write_all(&[9, 0]).unwrap();
    let start = Instant::now();
    assert!(closed_by_peer(&mut silent, Duration::from_secs(10)), "a silent connection is open after 10 s");
    let took = start.elapsed();
    assert!(took >= REQUEST_DEADLINE - Duration::from_millis(300), "closed after {took:?}, before the deadline");
    assert!(took < REQUEST_DEADLINE + Duration::from_secs(3), "closed only after {took:?}");
    assert!(closed_by_peer(&mut partial, Duration::from_secs(3)), "half a length prefix kept it open");
    assert!(live.status(Duration::from_secs(20)).contains("live agents: [0, 1]"));
}

#[test]
fn a_flood_past_the_fd_limit_leaves_ctl_working() {
    raise_own_fd_limit();
    // A small soft limit (the orchestrator raises it only to what two
    // robots need), so the flood outnumbers it.
    let live = Live::start("ctl_socket_fdflood", "ulimit -S -n 512 &&");
    let limit = fd_limit(live.pid());
    assert!(limit <= 1024, "the orchestrator may open {limit} files; the flood would be too small");
    let before = open_fds(live.pid());
    let mut flood = Vec::new();
    let mut refused = 0;
    let mut most = before;
    for i in 0..limit + 100 {
        match UnixStream::connect(live.socket()) {
            Ok(s) => flood.push(s),
            Err(_) => refused += 1,
        }
        if i % 50 == 0 {
            most = most.max(open_fds(live.pid()));
        }
    }
    most = most.max(open_fds(live.pid()));
    eprintln!("{} connections open, {refused} refused; orchestrator fds {before} before, at most {most}", flood.len());
    drop(flood);
    let status = live.status(Duration::from_secs(20));
    assert!(status.contains("live agents: [0, 1]"), "{status}");
    assert!(most <= before + MAX_CONNECTIONS + 32, "the orchestrator held {most} fds (limit {limit})");
}

/// The iceoryx2 file of run `id` whose name ends in `suffix`.
fn run_file(id: &str, suffix: &str) -> PathBuf {
    shm_leftovers(id)
        .into_iter()
        .find(|p| p.to_string_lossy().ends_with(suffix))
        .unwrap_or_else(|| panic!("run {id} left no *{suffix}"))
}

#[test]
fn clean_goes_on_past_runs_it_cannot_clean() {
    let a = Live::start("ctl_socket_clean_a", "");
    let b = Live::start("ctl_socket_clean_b", "");
    let a = a.kill_9();
    let b = b.kill_9();
    assert!(!shm_leftovers(&a).is_empty() && !shm_leftovers(&b).is_empty(), "kill -9 left nothing to clean");

    // Run A: its node-counter segment, which iceoryx2 creates mode 0666,
    // overwritten with garbage (any local user can): nothing of A can
    // create a node any more, but A is plainly dead and is cleaned.
    let mgmt = run_file(&a, ".global_mgmt");
    std::fs::write(&mgmt, [0xA5u8; 200]).unwrap();
    // Run B: one of its node monitors damaged (its owner lock gone), so
    // whether B still runs cannot be told: it is left alone, and named.
    // (Not a link loop or the like in the shared nodes folder: iceoryx2
    // stats every entry there, and one bad entry breaks every run's list.)
    std::fs::remove_file(run_file(&b, ".node_monitor_owner_lock")).unwrap();

    let out = bounded(swarm(&["clean"]), Duration::from_secs(60));
    // B's files go by hand at once, whatever happened: a run no `swarm
    // clean` can clean would make every other test's clean fail.
    let b_left = shm_leftovers(&b);
    for path in &b_left {
        let _ = if path.is_dir() && !path.is_symlink() { std::fs::remove_dir_all(path) } else { std::fs::remove_file(path) };
    }
    let out = out.unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(shm_leftovers(&a), Vec::<PathBuf>::new(), "run A was not cleaned\n{stdout}\n{stderr}");
    assert!(stdout.contains(&a), "the report does not name run A: {stdout}");
    assert!(!b_left.is_empty(), "run B was removed although its liveness is unknown");
    assert!(!out.status.success(), "clean succeeded although it could not clean run B\n{stdout}");
    assert!(stderr.contains(&b) && stderr.contains("node"), "the failure does not name run B and why: {stderr}");
}
