//! One run of a scenario: the clock thread (the transport's bus, recording) and the
//! tokio side (spawning, supervision, Ctrl-C and the other stop signals),
//! and how they hand over.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use protocol::{encode, AgentId, SwarmId};
use serde_json::{json, Value};
use tokio::sync::oneshot;

use crate::bus::Bus;
use crate::run_loop::observe::{Observer, PlanRows, Progress, RecordRows};
use crate::run_loop::{self, Clock, ClockError, Parts};
use crate::score::Scoreboard;
use crate::control::server::Server;
use record::people::PeopleRecord;
use record::planning::PlanRecord;
use crate::run_loop::people::PeopleRows;
use record::{Record, RecordError};
use crate::scenario::Scenario;
use crate::supervise::{AgentProgram, ClockInput, SpawnError, Supervisor, SupervisorRequest, TransportKind};

#[path = "run_ending.rs"]
mod ending;
#[path = "run_info.rs"]
mod info;
use info::run_json;
pub use ending::{Ending, EXIT_AGENT_LOST, EXIT_STOPPED};
use ending::{unasked_losses, StopSignals};

/// How long agents get to exit after the last step before they are killed.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(3);

pub struct RunOptions {
    pub out: PathBuf,
    /// Steps per second at most; `None` runs as fast as lockstep allows.
    pub rate: Option<f64>,
    pub progress: bool,
    /// Delete the record `out` holds before writing this one (`--replace`);
    /// without it a folder that is not empty is refused (RECORD.md, "The
    /// folder").
    pub replace: bool,
    /// A process per robot over iceoryx2 or Zenoh, or every robot in one
    /// host process talking in memory (`--transport`).
    pub transport: TransportKind,
    /// `--live`: serve the live page at this address (`crate::live`).
    pub live: Option<String>,
}

pub struct RunOutcome {
    pub dir: PathBuf,
    pub swarm: SwarmId,
    /// The steps the scenario asked for.
    pub steps: u32,
    pub steps_completed: u32,
    pub table: String,
    pub agents_lost: usize,
    /// Robots lost that nobody asked to kill, one entry per lost process
    /// (`summary.json`'s `agents_lost` less the requested kills).
    pub lost_unasked: Vec<AgentId>,
    /// The run was asked to stop (Ctrl-C, SIGINT, SIGTERM, SIGHUP) before
    /// it ended; `summary.json`'s `stopped_early`.
    pub stopped_early: bool,
    /// The first stop signal received, if any.
    pub stop_signal: Option<&'static str>,
}

impl RunOutcome {
    pub fn ending(&self) -> Ending {
        Ending::of(self.stopped_early, self.stop_signal, &self.lost_unasked, self.steps_completed, self.steps)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Record(#[from] RecordError),
    /// `--out` refused (not empty, in use, a link) or not set up.
    #[error(transparent)]
    Folder(#[from] record::FolderError),
    #[error(transparent)]
    Clock(#[from] ClockError),
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    #[error("{0}")]
    Transport(String),
    #[error("cannot open the control socket: {0}")]
    Control(std::io::Error),
    #[error(transparent)]
    FdLimit(crate::fds::FdLimitError),
    #[error("cannot find the agent program: {0}")]
    Program(#[from] crate::supervise::LocateError),
    #[error("the clock thread failed: {0}")]
    Thread(String),
    #[error("no agent got to step 1; their logs are in {0}")]
    NoAgents(PathBuf),
    /// The scenario asks for what the transport cannot do.
    #[error("refused: {0}")]
    Refused(String),
}

/// A swarm id that no other run on this machine will have: it names every
/// shared-memory resource of the run. Wall clock and pid are fine here;
/// nothing in the run's logic depends on the id. The counter keeps the
/// runs of one process apart (`--trials --jobs`) even within one tick of
/// a coarse clock.
pub fn new_swarm_id() -> SwarmId {
    static RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let run = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let mut z = nanos.wrapping_add(run.wrapping_mul(0x9e37_79b9_7f4a_7c15)) ^ (u64::from(std::process::id()) << 32);
    // splitmix64 finaliser: neighbouring inputs give unrelated ids.
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    SwarmId(z ^ (z >> 31))
}

fn progress_bar(steps: u32, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(u64::from(steps));
    if let Ok(style) = ProgressStyle::with_template("{spinner} step {pos}/{len} {wide_bar} {per_sec} eta {eta}") {
        bar.set_style(style);
    }
    bar
}

/// What the clock thread hands back at the end.
struct ClockEnd {
    steps_completed: u32,
    table: String,
    agents_lost: usize,
    stopped_early: bool,
    /// `summary.json` as written.
    summary: Value,
    /// The first write to the record that failed, if one did.
    record_failed: Option<RecordError>,
}

/// Keeps the first record error of several best-effort writes.
fn keep(failed: &mut Option<RecordError>, written: Result<(), RecordError>) {
    if let Err(e) = written {
        failed.get_or_insert(e);
    }
}

/// What in `scenario` needs a process per robot, refused with the reason
/// when the transport has none (`--transport memory`).
pub fn check_transport(scenario: &Scenario, transport: TransportKind) -> Result<(), RunError> {
    use protocol::control::Action;
    let scheduled = scenario.actions.iter().find_map(|a| match a.action {
        Action::Kill { agent } => Some(format!("the scheduled kill of agent {agent} at step {}", a.at)),
        Action::Restart { agent } => Some(format!("the scheduled restart of agent {agent} at step {}", a.at)),
        _ => None,
    });
    let program = scenario.supervision.programs.iter().position(Option::is_some).map(|i| format!("robots[{i}].program"));
    let restart = matches!(scenario.supervision.restart, crate::supervise::RestartPolicy::OnFailure { .. })
        .then(|| "supervision.restart = \"on-failure\"".to_owned());
    if !scenario.supervision.hosts.is_empty() && transport != TransportKind::Zenoh {
        return Err(RunError::Refused(format!(
            "the config places robots on hosts or names a router address ([[hosts]], [zenoh]), which only --transport zenoh \
             can reach, not --transport {}",
            transport.name()
        )));
    }
    match scheduled.or(program).or(restart).and_then(|what| transport.refuses(&what)) {
        Some(reason) => Err(RunError::Refused(reason)),
        None => Ok(()),
    }
}

/// Runs `scenario` to the end (or until Ctrl-C, SIGINT, SIGTERM or SIGHUP)
/// and records it in `opts.out`.
pub async fn run(scenario: Scenario, opts: RunOptions) -> Result<RunOutcome, RunError> {
    // A person's world is generated from the run seed before anything sees the scenario.
    let scenario = crate::world::people::materialise(scenario);
    let transport = opts.transport;
    check_transport(&scenario, transport)?;
    let web_person = crate::live::web_person(&scenario, opts.live.is_some())?;
    let mut signals = StopSignals::listen();
    let swarm = new_swarm_id();
    let n = scenario.n_robots();
    let limits = run_loop::limits(n, &scenario);
    crate::fds::raise_for(n).map_err(RunError::FdLimit)?;
    let program = AgentProgram::locate()?;
    let dir = opts.out.clone();
    let record = Record::create(&dir, record::Existing::replace_if(opts.replace))?;
    let log_dir = dir.join("logs");
    std::fs::create_dir_all(&log_dir).map_err(|source| RecordError { path: log_dir.clone(), source })?;
    record.write_json("run.json", &run_json(&scenario, swarm, &program, &[], transport))?;
    // The record describes itself: its columns' units and meanings, and
    // the grid beside the PDFs.
    record.write_json("schema.json", &record::schema::json())?;
    record.pdf_grid(&scenario.grid)?;

    let (life_tx, life_rx) = mpsc::channel::<ClockInput>();
    let (sup_tx, mut sup_rx) = tokio::sync::mpsc::unbounded_channel::<SupervisorRequest>();
    // The bus is up (with the endpoint agents connect to, if it has one).
    let (ready_tx, ready_rx) = oneshot::channel::<Result<Option<String>, String>>();
    let (pids_tx, pids_rx) = mpsc::channel::<Vec<u32>>();
    let (done_tx, done_rx) = oneshot::channel::<()>();
    let (reaped_tx, reaped_rx) = mpsc::channel::<()>();

    let feed = opts.live.as_ref().map(|_| crate::live::Feed::new());
    let clock_feed = feed.clone();
    let clock_scenario = scenario.clone();
    let clock_program = program.clone();
    let clock_web = web_person.clone();
    let rate = opts.rate.or(scenario.rate);
    let period = rate.filter(|r| *r > 0.0).map(|r| Duration::from_secs_f64(1.0 / r));
    let progress = progress_bar(scenario.steps, opts.progress);
    let thread = std::thread::Builder::new()
        .name("clock".into())
        .spawn(move || -> Result<ClockEnd, RunError> {
            let scenario = clock_scenario;
            let listen = scenario.supervision.hosts.listen.as_deref();
            let bus = match Bus::open(transport, swarm, n, &limits, listen) {
                Ok(bus) => {
                    let _ = ready_tx.send(Ok(bus.endpoint()));
                    bus
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e.to_string()));
                    return Err(RunError::Transport(e.to_string()));
                }
            };
            let Ok(pids) = pids_rx.recv() else {
                return Err(RunError::Thread("the supervisor went away before the run".into()));
            };
            record.write_json("run.json", &run_json(&scenario, swarm, &clock_program, &pids, transport))?;
            let started = Instant::now();
            let sensors = scenario.sensors().iter().map(|s| record::measurements::SensorKind::of(s.model.kind())).collect();
            let mut rows = RecordRows { grid: scenario.grid, sensors, pdf_steps: scenario.pdf_steps.clone() };
            let mut live_frames = clock_feed.map(|feed| crate::live::LiveFrames { feed, grid: scenario.grid, steps: scenario.steps });
            let mut plan_rows = (scenario.planning.is_some() || !scenario.obstacles.is_empty())
                .then(|| PlanRecord::create(record.dir()))
                .transpose()?
                .map(|file| PlanRows { file, planner: scenario.planning.map(|p| p.planner.name()) });
            let mut score = Scoreboard::new(&scenario);
            let mut bar = Progress(progress.clone());
            let mut observers: Vec<&mut dyn Observer> = vec![&mut rows];
            if let Some(p) = plan_rows.as_mut() {
                observers.push(p);
            }
            let mut people_rows = match scenario.people.is_some() {
                true => PeopleRows::new(PeopleRecord::create(record.dir())?, &scenario),
                false => None,
            };
            if let Some(p) = people_rows.as_mut() {
                observers.push(p);
            }
            observers.push(&mut score);
            observers.push(&mut bar);
            let all_pdfs = live_frames.is_some();
            if let Some(live) = live_frames.as_mut() {
                observers.push(live);
            }
            let parts = Parts { swarm, bus, record, inputs: life_rx, supervisor: sup_tx, period, observers, transport, all_pdfs, web_person: clock_web };
            let mut clock = Clock::new(&scenario, parts)?;
            clock.await_ready(&pids)?;
            let mut outcome = clock.run()?;
            progress.finish_and_clear();
            let _ = done_tx.send(());
            // Children exit (or are killed) now; record how each one ended.
            let _ = reaped_rx.recv();
            // A stop the loop never saw: it ended first, with no agent left
            // (a Ctrl-C in the terminal reaches the agents too), or with
            // every step done (then nothing stopped early).
            let mut late_stop = false;
            // After a failed write (a full disk) the rest is best effort:
            // the agents and the shared memory are cleaned up whatever the
            // record can still take.
            let mut failed = outcome.record_failed.take();
            while let Ok(event) = outcome.inputs.try_recv() {
                late_stop |= matches!(event, ClockInput::Stop);
                keep(&mut failed, run_loop::record_lifecycle(&mut outcome.record, &mut [&mut score], outcome.steps_completed, true, event));
            }
            let stopped_early =
                outcome.stopped_early || (late_stop && outcome.steps_completed < scenario.steps);
            let cleaned = outcome.bus.cleanup_dead();
            if cleaned > 0 {
                keep(&mut failed, outcome.record.event(outcome.steps_completed, "stale_nodes_removed", json!({ "count": cleaned })));
            }
            drop(outcome.bus);
            let leftovers = transport::clean::remove_run(swarm);
            if leftovers > 0 {
                tracing::debug!(leftovers, "removed the run's remaining shared-memory files");
            }
            let wall = started.elapsed().as_secs_f64();
            let mut summary = score.summary(outcome.steps_completed, wall);
            let incomplete = failed.as_ref().map(|e| e.to_string());
            if let Value::Object(keys) = &mut summary {
                keys.entry("stopped_early").or_insert(Value::Bool(stopped_early || incomplete.is_some()));
                keys.insert("record_incomplete".into(), incomplete.clone().map_or(Value::Bool(false), Value::String));
            }
            if let Some(reason) = &incomplete {
                keep(&mut failed, outcome.record.event(outcome.steps_completed, "record_incomplete", json!({ "reason": reason })));
                keep(&mut failed, outcome.record.flush_step());
            }
            keep(&mut failed, outcome.record.write_json("summary.json", &summary));
            keep(&mut failed, outcome.record.flush_step());
            Ok(ClockEnd {
                steps_completed: outcome.steps_completed,
                table: score.table(),
                agents_lost: score.agents_lost().len(),
                stopped_early,
                summary,
                record_failed: failed,
            })
        })
        .map_err(|e| RunError::Thread(e.to_string()))?;

    let joined = async {
        tokio::task::spawn_blocking(move || thread.join())
            .await
            .map_err(|e| RunError::Thread(e.to_string()))?
            .map_err(|_| RunError::Thread("the clock thread panicked".into()))?
    };

    let endpoint = match ready_rx.await.map_err(|e| e.to_string()) {
        Ok(Ok(endpoint)) => endpoint,
        Ok(Err(reason)) | Err(reason) => {
            drop(pids_tx);
            return match joined.await {
                Err(e) => Err(e),
                Ok(_) => Err(RunError::Transport(reason)),
            };
        }
    };

    let mut supervisor = Supervisor::default();
    // Every agent process of the run, restarts included, starts on its
    // host and connects to the router (if the bus has one).
    supervisor.place(scenario.supervision.hosts.clone(), endpoint);
    let spawned = spawn_all(&mut supervisor, &scenario, swarm, &program, &log_dir, &life_tx, transport).await;
    if let Err(e) = spawned {
        supervisor.reap_all(Duration::ZERO).await;
        drop(pids_tx);
        let _ = joined.await;
        return Err(e.into());
    }
    let _ = pids_tx.send(supervisor.pids());
    let server = Server::start(&dir, life_tx.clone()).map_err(RunError::Control);
    if let Err(e) = &server {
        tracing::warn!("no live control for this run: {e}");
    }
    let live = match (&opts.live, feed) {
        (Some(addr), Some(feed)) => start_live(addr, &scenario, life_tx.clone(), feed, web_person).await,
        _ => None,
    };
    // `swarm list` finds the run while it goes; the entry goes with it.
    let live_url = live.as_ref().map(|l| format!("http://{}/", l.addr));
    let registered = register(&scenario, swarm, &dir, live_url);

    let mut done_rx = done_rx;
    let mut stop_signal = None;
    loop {
        tokio::select! {
            _ = &mut done_rx => break,
            name = signals.recv() => {
                tracing::info!("{name}: stopping the run");
                stop_signal.get_or_insert(name);
                let _ = life_tx.send(ClockInput::Stop);
            }
            Some(request) = sup_rx.recv() => match request {
                SupervisorRequest::Kill { agent } => supervisor.kill(agent),
                SupervisorRequest::Abandon { agent } => supervisor.abandon(agent),
                SupervisorRequest::Restart { agent, spec } => {
                    let robot_program = scenario.supervision.program(agent, &program);
                    let input = match supervisor.spawn(&robot_program, agent, spec, &log_dir, life_tx.clone()).await {
                        Ok(pid) => ClockInput::Started { agent, pid },
                        Err(e) => ClockInput::StartFailed { agent, reason: e.to_string() },
                    };
                    let _ = life_tx.send(input);
                }
            },
        }
    }
    drop(server);
    drop(live);
    drop(registered);
    supervisor.reap_all(SHUTDOWN_GRACE).await;
    drop(life_tx);
    let _ = reaped_tx.send(());
    let end = joined.await?;
    // The run stopped cleanly, but its record is incomplete: an error.
    if let Some(e) = end.record_failed {
        return Err(RunError::Record(e));
    }
    if end.steps_completed == 0 && !end.stopped_early {
        return Err(RunError::NoAgents(log_dir));
    }
    Ok(RunOutcome {
        dir,
        swarm,
        steps: scenario.steps,
        steps_completed: end.steps_completed,
        table: end.table,
        agents_lost: end.agents_lost,
        lost_unasked: unasked_losses(&end.summary, supervisor.kills_requested()),
        stopped_early: end.stopped_early,
        stop_signal: stop_signal.filter(|_| end.stopped_early),
    })
}

/// The run's entry in the registry of running swarms (`swarm list`);
/// a run that cannot register still runs.
fn register(scenario: &Scenario, swarm: SwarmId, dir: &Path, live: Option<String>) -> Option<crate::registry::Entry> {
    let started = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let entry = crate::registry::RunEntry {
        swarm_id: swarm.to_string(),
        run_dir: std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()),
        name: scenario.name.clone(),
        pid: std::process::id(),
        agents: scenario.n_robots(),
        steps: scenario.steps,
        started,
        live,
    };
    crate::registry::Entry::register(&entry)
        .map_err(|e| tracing::warn!("swarm list will not show this run: {e}"))
        .ok()
}

/// The live page's server; a run whose address cannot be bound still
/// runs, without it.
async fn start_live(
    addr: &str,
    scenario: &Scenario,
    clock: mpsc::Sender<ClockInput>,
    feed: crate::live::Feed,
    person: Option<crate::world::web_person::WebPerson>,
) -> Option<crate::live::LiveServer> {
    let n = scenario.n_robots();
    let g = scenario.grid;
    let possible = scenario.network.topology.possible_links(n).map(|l| l.edges());
    let scene = json!({
        "name": scenario.name,
        "steps": scenario.steps,
        "agents": n,
        "estimators": scenario.estimators.iter().map(|e| e.name()).collect::<Vec<_>>(),
        "grid": { "x_min": g.x_min, "x_max": g.x_max, "y_min": g.y_min, "y_max": g.y_max, "nx": g.nx, "ny": g.ny },
        "obstacles": scenario.record_json().get("obstacles").cloned().unwrap_or(Value::Null),
        "possible_links": possible,
    });
    match crate::live::LiveServer::start(&crate::live::bind_address(addr), clock, feed, scene, person).await {
        Ok(server) => {
            eprintln!("swarm: live view at http://{}/", server.addr);
            Some(server)
        }
        Err(e) => {
            tracing::warn!("no live view: cannot listen on {addr}: {e}");
            eprintln!("swarm: no live view: cannot listen on {addr}: {e}");
            None
        }
    }
}

/// Starts the robots: a process each, or one host for all of them.
async fn spawn_all(
    supervisor: &mut Supervisor,
    scenario: &Scenario,
    swarm: SwarmId,
    program: &AgentProgram,
    log_dir: &Path,
    life_tx: &mpsc::Sender<ClockInput>,
    transport: TransportKind,
) -> Result<(), SpawnError> {
    let limits = run_loop::limits(scenario.n_robots(), scenario);
    let ids = (0..scenario.n_robots()).filter_map(|i| AgentId::try_from(i).ok());
    let specs: Vec<(AgentId, Vec<u8>)> = ids.map(|id| (id, encode(&scenario.agent_spec(swarm, id, limits)))).collect();
    if transport == TransportKind::Memory {
        let specs: Vec<Vec<u8>> = specs.into_iter().map(|(_, spec)| spec).collect();
        return supervisor.spawn_host(program, &specs, log_dir, life_tx.clone()).await.map(|_| ());
    }
    for (id, spec) in specs {
        let robot_program = scenario.supervision.program(id, program);
        supervisor.spawn(&robot_program, id, spec, log_dir, life_tx.clone()).await?;
    }
    Ok(())
}

/// The default output folder: `runs/<scenario>-<unix seconds>`.
pub fn default_out(scenario: &Scenario) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    Path::new("runs").join(format!("{}-{secs}", scenario.name))
}
