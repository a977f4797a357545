//! Spawning and watching the agent processes (tokio). Each child gets its
//! spec on stdin and a log file for stderr; a task per child reports its
//! exit to the clock, whenever and however it happens.

use std::collections::BTreeMap;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::mpsc::Sender;
use std::time::Duration;

use protocol::AgentId;
use tokio::io::AsyncWriteExt;

use crate::hosts::Hosts;
use tokio::process::Command;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// What the clock thread is told from outside it: process lifecycle,
/// Ctrl-C, and live control requests.
#[derive(Debug)]
pub enum ClockInput {
    Exited { agent: AgentId, pid: u32, code: Option<i32>, signal: Option<i32> },
    /// A (re)started agent process is running.
    Started { agent: AgentId, pid: u32 },
    /// A restart failed before the process ran.
    StartFailed { agent: AgentId, reason: String },
    /// The user asked the run to stop (Ctrl-C).
    Stop,
    /// `swarm ctl`: answer on `reply`.
    Control { action: protocol::control::Action, reply: oneshot::Sender<protocol::control::ControlReply> },
}

/// What the clock asks of the supervisor.
#[derive(Debug)]
pub enum SupervisorRequest {
    Kill { agent: AgentId },
    /// Start agent `agent` again with this (encoded) spec.
    Restart { agent: AgentId, spec: Vec<u8> },
    /// Agent `agent`'s host is unreachable and it is recorded lost: end
    /// what runs its process here (the launcher, e.g. ssh), not counted as
    /// a requested kill.
    Abandon { agent: AgentId },
}

/// How agents are started: the `agent` binary beside `swarm` (the two are
/// built together by `cargo build`), or the program `SWARM_AGENT_BIN` names.
/// `swarm` never runs the agent's code itself: it does not link it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AgentProgram {
    pub path: PathBuf,
    pub args: Vec<String>,
}

/// Why no agent program can be found.
#[derive(Debug, thiserror::Error)]
pub enum LocateError {
    #[error("cannot tell where swarm itself is: {0}")]
    CurrentExe(std::io::Error),
    #[error("there is no agent program at {0} (build the whole workspace: cargo build --release; or set SWARM_AGENT_BIN)")]
    Missing(PathBuf),
}

impl AgentProgram {
    pub fn locate() -> Result<Self, LocateError> {
        if let Some(path) = std::env::var_os("SWARM_AGENT_BIN") {
            return Ok(Self { path: path.into(), args: vec![] });
        }
        let sibling = std::env::current_exe().map_err(LocateError::CurrentExe)?.with_file_name("agent");
        if !sibling.is_file() {
            return Err(LocateError::Missing(sibling));
        }
        Ok(Self { path: sibling, args: vec![] })
    }
}

/// How the robots' processes are laid out and how their bytes move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TransportKind {
    /// One agent process per robot, everything over iceoryx2.
    #[default]
    Iox,
    /// One agent process hosting every robot as a thread (`agent --host`):
    /// the robots talk through memory, the host talks to `swarm` over
    /// iceoryx2 as one agent does. Faults of one robot's process cannot be
    /// had: there is none.
    Memory,
    /// One agent process per robot, everything over Zenoh on TCP through
    /// a router in `swarm` on 127.0.0.1 (issue 14; the network backend,
    /// for swarms across machines).
    Zenoh,
}

impl TransportKind {
    /// As `--transport` and `run.json`'s `transport` spell it.
    pub fn name(self) -> &'static str {
        match self {
            TransportKind::Iox => "iox",
            TransportKind::Memory => "memory",
            TransportKind::Zenoh => "zenoh",
        }
    }

    /// Why `what` (a kill, a restart, a program of its own for one robot)
    /// cannot be done with this transport, if it cannot.
    pub fn refuses(self, what: &str) -> Option<String> {
        (self == TransportKind::Memory).then(|| {
            format!(
                "{what} needs a process per robot, and with --transport memory every robot is a thread \
                 of one agent process (run with --transport iox or zenoh)"
            )
        })
    }
}

/// What to do when an agent's process fails during the run (exits with a
/// non-zero code or a signal, not on a `swarm ctl kill`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RestartPolicy {
    #[default]
    Never,
    /// Start a new process for the robot, at most `limit` times per robot.
    OnFailure { limit: u32 },
}

/// How the scenario's processes are run: the restart policy, and per robot
/// another agent implementation to run instead of the normal one (`None`:
/// the normal agent).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Supervision {
    pub restart: RestartPolicy,
    pub programs: Vec<Option<AgentProgram>>,
    /// Which robots run on which host, and how (`[zenoh]`, `[[hosts]]`).
    pub hosts: Hosts,
}

impl Supervision {
    /// The program robot `agent` runs: its override, else its host's
    /// agent program (with `default`'s arguments), else `default`.
    pub fn program(&self, agent: AgentId, default: &AgentProgram) -> AgentProgram {
        if let Some(p) = self.programs.get(usize::from(agent)).and_then(Option::as_ref) {
            return p.clone();
        }
        match self.hosts.of(agent).and_then(|h| h.program.clone()) {
            Some(path) => AgentProgram { path, args: default.args.clone() },
            None => default.clone(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    #[error("cannot start agent {agent} ({program}): {source}")]
    Start { agent: AgentId, program: String, source: std::io::Error },
    #[error("cannot create the log {path}: {source}")]
    Log { path: PathBuf, source: std::io::Error },
}

struct Child {
    /// The robots the process runs: one, or all of them for a host.
    agents: Vec<AgentId>,
    pid: u32,
    kill: Option<oneshot::Sender<()>>,
    watch: JoinHandle<()>,
}

/// The environment variable that tells an agent its orchestrator's pid
/// (`agent::process::ORCHESTRATOR_PID_VAR`; `swarm` does not link the
/// agent, so the name is written twice).
pub const ORCHESTRATOR_PID_VAR: &str = "SWARM_ORCHESTRATOR_PID";

#[derive(Default)]
pub struct Supervisor {
    children: Vec<Child>,
    /// Set in every process started, restarts included.
    env: Vec<(String, String)>,
    /// Where each robot runs; with `router`, where its agent connects.
    hosts: Hosts,
    /// The Zenoh router's endpoint, for a run over Zenoh.
    router: Option<String>,
    /// Per robot, how many of its processes were killed on request
    /// (`swarm ctl kill`, a scheduled kill) while they ran.
    kills_requested: BTreeMap<AgentId, usize>,
}

/// Makes the child die with this process: SIGKILL when the thread that
/// forks it ends. That thread is the one driving `Runtime::block_on` (the
/// main thread: every spawn is awaited in `run`, never in a spawned task
/// or a blocking-pool thread, which tokio may end at any time). If the
/// orchestrator died before the request, the child's parent is already
/// someone else and the spawn fails instead.
fn die_with_orchestrator(cmd: &mut Command) {
    let orchestrator = std::process::id();
    cmd.env(ORCHESTRATOR_PID_VAR, orchestrator.to_string());
    // SAFETY: runs in the forked child before exec; prctl and getppid are
    // async-signal-safe system calls, and nothing is allocated.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if u32::try_from(libc::getppid()).ok() != Some(orchestrator) {
                return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
            }
            close_on_exec_from(3);
            Ok(())
        });
    }
}

/// Marks every descriptor from `first` on close-on-exec, in a forked child.
/// iceoryx2 opens its port-tag and service files without `O_CLOEXEC`, so
/// each agent inherited the orchestrator's (over 400 at 64 agents) and
/// kept the orchestrator's port-tag locks held. The child's stdio (0-2) is
/// left alone. Only system calls: async-signal-safe.
fn close_on_exec_from(first: libc::c_uint) {
    // SAFETY: close_range with CLOSE_RANGE_CLOEXEC only sets a flag on
    // descriptors; fcntl likewise. No memory is touched.
    unsafe {
        if libc::syscall(libc::SYS_close_range, first, libc::c_uint::MAX, libc::CLOSE_RANGE_CLOEXEC) == 0 {
            return;
        }
        // Kernels before 5.11: one descriptor at a time, up to the limit.
        let mut limit: libc::rlimit = std::mem::zeroed();
        let last = if libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) == 0 { limit.rlim_cur.min(1 << 20) } else { 1 << 16 };
        for fd in first as libc::c_int..last as libc::c_int {
            let flags = libc::fcntl(fd, libc::F_GETFD);
            if flags >= 0 {
                libc::fcntl(fd, libc::F_SETFD, flags | libc::FD_CLOEXEC);
            }
        }
    }
}

/// The host's stdin (`agent --host`, agent/src/host.rs): per robot, in id
/// order, a little-endian `u32` length and that robot's encoded spec.
/// `swarm` does not link the agent, so the framing is written twice.
pub fn host_specs(specs: &[Vec<u8>]) -> Vec<u8> {
    let mut out = Vec::with_capacity(specs.iter().map(|s| s.len() + 4).sum());
    for spec in specs {
        out.extend_from_slice(&u32::try_from(spec.len()).unwrap_or(u32::MAX).to_le_bytes());
        out.extend_from_slice(spec);
    }
    out
}

impl Supervisor {
    /// Sets `key` to `value` in the environment of every process started
    /// from now on.
    pub fn set_env(&mut self, key: &str, value: &str) {
        self.env.push((key.to_owned(), value.to_owned()));
    }

    /// Starts every robot on its host (through the host's launcher), and,
    /// with `router` (a run over Zenoh), tells each agent the endpoint it
    /// connects to: its host's, else the router's own.
    pub fn place(&mut self, hosts: Hosts, router: Option<String>) {
        self.hosts = hosts;
        self.router = router;
    }

    /// The environment of robot `agent`'s process.
    fn env_of(&self, agent: Option<AgentId>) -> Vec<(String, String)> {
        let mut env = self.env.clone();
        if let Some(router) = &self.router {
            let endpoint = agent.map_or_else(|| router.clone(), |a| self.hosts.endpoint_of(a, router));
            env.push((transport::ZENOH_ENDPOINT_VAR.to_owned(), endpoint));
        }
        env
    }

    /// Starts agent `agent`, writes `spec` (encoded) to its stdin, and
    /// watches it. Returns its pid.
    pub async fn spawn(
        &mut self,
        program: &AgentProgram,
        agent: AgentId,
        spec: Vec<u8>,
        log_dir: &Path,
        events: Sender<ClockInput>,
    ) -> Result<u32, SpawnError> {
        let log = log_dir.join(format!("agent-{agent}.log"));
        self.start(program, &[], vec![agent], spec, &log, events).await
    }

    /// Starts one host process for every robot (`--transport memory`),
    /// `specs` encoded in id order, its stderr in `host.log`. Its exit is
    /// reported as the exit of every robot. Returns its pid.
    pub async fn spawn_host(
        &mut self,
        program: &AgentProgram,
        specs: &[Vec<u8>],
        log_dir: &Path,
        events: Sender<ClockInput>,
    ) -> Result<u32, SpawnError> {
        let agents: Vec<AgentId> = (0..specs.len()).filter_map(|i| AgentId::try_from(i).ok()).collect();
        let log = log_dir.join("host.log");
        self.start(program, &["--host"], agents, host_specs(specs), &log, events).await
    }

    async fn start(
        &mut self,
        program: &AgentProgram,
        extra_args: &[&str],
        agents: Vec<AgentId>,
        spec: Vec<u8>,
        log_path: &Path,
        events: Sender<ClockInput>,
    ) -> Result<u32, SpawnError> {
        let agent = agents.first().copied().unwrap_or(0);
        let log_path = log_path.to_path_buf();
        // Appended, so a restart keeps its predecessor's last words; never
        // through a link planted in the record's folder.
        let log = std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(&log_path)
            .map_err(|source| SpawnError::Log { path: log_path.clone(), source })?;
        // A host process runs every robot here; an agent runs on its host.
        let single = (agents.len() == 1).then_some(agent);
        let env = self.env_of(single);
        let launcher = single.and_then(|a| self.hosts.of(a)).map(|h| h.launcher.clone()).unwrap_or_default();
        let mut cmd = match launcher.split_first() {
            None => {
                let mut cmd = Command::new(&program.path);
                cmd.args(&program.args).args(extra_args).arg0("agent");
                cmd
            }
            // `LAUNCHER... env K=V... PROGRAM ARGS`: ssh forwards no
            // environment, so it travels as arguments (RUST_LOG included).
            Some((first, rest)) => {
                let mut cmd = Command::new(first);
                cmd.args(rest).arg("env");
                let log = std::env::var("RUST_LOG").ok().map(|v| ("RUST_LOG".to_owned(), v));
                cmd.args(env.iter().chain(log.iter()).map(|(k, v)| format!("{k}={v}")));
                cmd.arg(&program.path).args(&program.args).args(extra_args);
                cmd
            }
        };
        cmd.stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(log)
            // Only this run's router, never one named in swarm's own
            // environment: an iceoryx2 run's agent must not go looking.
            .env_remove(transport::ZENOH_ENDPOINT_VAR)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .kill_on_drop(true);
        die_with_orchestrator(&mut cmd);
        let mut child = cmd.spawn().map_err(|source| SpawnError::Start {
            agent,
            program: launcher.iter().map(String::as_str).chain([program.path.to_string_lossy().as_ref()]).collect::<Vec<_>>().join(" "),
            source,
        })?;
        let pid = child.id().unwrap_or(0);
        if let Some(mut stdin) = child.stdin.take() {
            // An agent that dies before reading its spec is an agent that
            // failed to start: its exit is recorded like any other.
            if let Err(e) = stdin.write_all(&spec).await {
                tracing::warn!(agent, "cannot hand the agent its spec: {e}");
            }
            // Dropping stdin closes it: the agent reads to EOF.
        }
        let (kill, killed) = oneshot::channel::<()>();
        let serves = agents.clone();
        let watch = tokio::spawn(async move {
            let status = tokio::select! {
                status = child.wait() => status,
                _ = killed => {
                    let _ = child.start_kill();
                    child.wait().await
                }
            };
            let (code, signal) = match status {
                Ok(s) => {
                    use std::os::unix::process::ExitStatusExt;
                    (s.code(), s.signal())
                }
                Err(_) => (None, None),
            };
            // A host's robots all end with it, in id order.
            for agent in serves {
                let _ = events.send(ClockInput::Exited { agent, pid, code, signal });
            }
        });
        self.children.push(Child { agents, pid, kill: Some(kill), watch });
        Ok(pid)
    }

    /// Per robot, in the order started, the pid of the process running it
    /// (a host's pid once per robot it runs).
    pub fn pids(&self) -> Vec<u32> {
        self.children.iter().flat_map(|c| c.agents.iter().map(move |_| c.pid)).collect()
    }

    /// SIGKILLs agent `agent`'s current process on request; its watch
    /// reports the exit.
    pub fn kill(&mut self, agent: AgentId) {
        for child in self.children.iter_mut().filter(|c| c.agents.contains(&agent)) {
            // Delivered only while the watch waits: a process that already
            // ended was not killed by this request.
            if child.kill.take().is_some_and(|kill| kill.send(()).is_ok()) {
                *self.kills_requested.entry(agent).or_default() += 1;
            }
        }
    }

    /// Ends robot `agent`'s process (its launcher) without counting it as
    /// a requested kill: the robot is lost already (its host unreachable).
    pub fn abandon(&mut self, agent: AgentId) {
        for child in self.children.iter_mut().filter(|c| c.agents.contains(&agent)) {
            if let Some(kill) = child.kill.take() {
                let _ = kill.send(());
            }
        }
    }

    /// Per robot, how many processes were killed on request.
    pub fn kills_requested(&self) -> &BTreeMap<AgentId, usize> {
        &self.kills_requested
    }

    /// Gives every child `grace` to exit by itself, then kills the rest, and
    /// returns when all are reaped.
    pub async fn reap_all(&mut self, grace: Duration) {
        let deadline = tokio::time::Instant::now() + grace;
        for child in &mut self.children {
            if tokio::time::timeout_at(deadline, &mut child.watch).await.is_err() {
                if let Some(kill) = child.kill.take() {
                    let _ = kill.send(());
                }
                let _ = (&mut child.watch).await;
            }
        }
        self.children.clear();
    }
}
