//! The run loop, in a thread of its own because iceoryx2 ports are not
//! `Send`. It owns the world, the links and who is alive. Each step: apply
//! what was scheduled or commanded, compute the world and the links, tick
//! every live agent, collect their reports (lockstep: until all are in or
//! the step timeout; realtime: until the step's time is up), run the
//! centralised filter, check and apply the planned robots' moves, and hand
//! the finished step to the observers ([`observe`]).

mod control;
mod inputs;
pub mod observe;
pub mod people;
mod planning;
mod reach;
mod restart;
mod roster;
mod step;
mod tasks;

use std::collections::{BTreeMap, VecDeque};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use protocol::agent_to_orchestrator::{Report, Upward};
use protocol::model::EstimatorKind;
use protocol::orchestrator_to_agent::{ClockMode, TransportLimits};
use protocol::validate::{check_upward, Context};
use protocol::{decode, AgentId, Step, SwarmId};
use record::{Record, RecordError};
use serde_json::json;
use tokio::sync::mpsc::UnboundedSender;
use tracing::{info, warn};

use crate::baseline::cf::{CfError, Centralised};
use crate::bus::Bus;
use crate::links::control::LinkControl;
use crate::links::LinkSet;
use crate::scenario::{Scenario, ScheduledAction};
use crate::supervise::{ClockInput, SupervisorRequest, TransportKind};
use crate::world::World;
use observe::Observer;
use roster::{id, Liveness, Roster};

pub use inputs::record_lifecycle;

/// How long agents get to open their ports and say they are ready: each
/// opens a subscriber and a listener per peer, so start-up grows with the
/// swarm (64 agents on two busy cores took over 30 s).
fn startup_timeout(n_agents: usize) -> Duration {
    Duration::from_secs(30) + Duration::from_millis(1500).saturating_mul(u32::try_from(n_agents).unwrap_or(u32::MAX))
}
/// Longest wait on the inputs between checks (exits, pause, pacing).
const INPUT_SLICE: Duration = Duration::from_millis(100);

#[derive(Debug, thiserror::Error)]
pub enum ClockError {
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("centralised filter: {0}")]
    Baseline(#[from] CfError),
}

/// When steps may start: at most one per `period`, shifted by pauses.
struct Pacer {
    period: Option<Duration>,
    started: Instant,
    paused: bool,
}

/// Actions waiting for their step.
struct Pending {
    scheduled: VecDeque<ScheduledAction>,
    /// Kills and restarts, in the order they were accepted.
    process: Vec<control::ProcessAction>,
    /// Live commands accepted during a step, recorded when they take effect.
    taking_effect: Vec<serde_json::Value>,
}

/// What the loop is built from, besides the scenario.
pub struct Parts<'o> {
    pub swarm: SwarmId,
    pub bus: Bus,
    pub record: Record,
    pub inputs: Receiver<ClockInput>,
    pub supervisor: UnboundedSender<SupervisorRequest>,
    /// At most one step per this long (`--rate`, or the realtime rate).
    pub period: Option<Duration>,
    /// Called in this order at the end of every step.
    pub observers: Vec<&'o mut dyn Observer>,
    /// Under `memory` the robots share one process: kills and restarts
    /// are refused.
    pub transport: TransportKind,
    /// Ask for every agent's PDFs at every step (`--live` shows them); the
    /// record still holds only those of `record.pdf_steps`.
    pub all_pdfs: bool,
    /// A task run's web player: the clicks from the live page.
    pub web_person: Option<crate::world::web_person::WebPerson>,
}

pub struct Clock<'a, 'o> {
    scenario: &'a Scenario,
    swarm: SwarmId,
    limits: TransportLimits,
    ctx: Context,
    bus: Bus,
    record: Record,
    observers: Vec<&'o mut dyn Observer>,
    world: World,
    cf: Centralised,
    roster: Roster,
    inputs: Receiver<ClockInput>,
    supervisor: UnboundedSender<SupervisorRequest>,
    transport: TransportKind,
    all_pdfs: bool,
    pacer: Pacer,
    links: LinkControl,
    /// The links of the step in progress (for `status`).
    current: LinkSet,
    /// Every link the topology can have (`None`: any pair), so that a
    /// link-down of a link that never exists is refused.
    possible: Option<LinkSet>,
    pending: Pending,
    /// Per planned robot, what its safety layer said of the move it made
    /// last (the `fallback` of its plan report), for a breach's event.
    verdicts: BTreeMap<AgentId, Option<String>>,
    /// Agents' liveliness over Zenoh ([`reach`]).
    reach: Reach,
    /// Each planned robot's speed during the coming step (its last plan's).
    speeds: BTreeMap<AgentId, f64>,
    /// A task run's person and tasks (issue 16).
    tasks: Option<crate::world::tasks::TaskWorld>,
    stop: bool,
    step: Step,
}

/// What the loop knows of its agents' Zenoh liveliness ([`reach`]).
#[derive(Default)]
struct Reach {
    /// Per robot, the own pid its current process said it is ready as.
    ready: BTreeMap<AgentId, u32>,
    /// Processes whose token went (pid, when), with no exit yet.
    vanished: BTreeMap<AgentId, (u32, Instant)>,
    /// Robots recorded lost as unreachable whose exit is still to come.
    abandoned: std::collections::BTreeSet<AgentId>,
}

/// What a finished loop hands back.
pub struct ClockOutcome {
    pub steps_completed: Step,
    pub record: Record,
    pub bus: Bus,
    pub inputs: Receiver<ClockInput>,
    pub stopped_early: bool,
    /// Why the record could not be written, if it could not: the run
    /// stopped at that step.
    pub record_failed: Option<RecordError>,
}

/// Transport capacities for a scenario: big enough for a report carrying
/// every PDF, or a FIFO buffer of the whole run.
pub fn limits(n_agents: usize, scenario: &Scenario) -> TransportLimits {
    let pdf_bytes = scenario.grid.cells() * 8 * scenario.n_targets() * scenario.estimators.len();
    let pair_bytes = 64 + 24 * scenario.n_targets();
    // A consensus peer can run a few rounds ahead of a slow neighbour; its
    // round messages must not overwrite each other in the queue.
    let rounds = if scenario.estimators.contains(&EstimatorKind::Cbdf) { scenario.cbdf_rounds } else { 0 };
    TransportLimits {
        max_message_bytes: u32::try_from(4096 + pdf_bytes + pair_bytes * n_agents).unwrap_or(u32::MAX),
        subscriber_buffer: 4 + rounds.min(60),
    }
}

impl<'a, 'o> Clock<'a, 'o> {
    pub fn new(scenario: &'a Scenario, parts: Parts<'o>) -> Result<Self, ClockError> {
        let n = scenario.n_robots();
        let Parts { swarm, bus, record, inputs, supervisor, period, observers, transport, all_pdfs, web_person } = parts;
        let tasks = tasks::task_world(scenario, &record, web_person)?;
        Ok(Self {
            scenario,
            swarm,
            limits: limits(n, scenario),
            ctx: Context {
                swarm,
                n_agents: n,
                n_targets: scenario.n_targets(),
                cells: scenario.grid.cells(),
                last_step: scenario.steps,
            },
            bus,
            record,
            observers,
            world: World::new(scenario),
            cf: Centralised::new(scenario)?,
            roster: Roster::new(n),
            inputs,
            supervisor,
            transport,
            all_pdfs,
            pacer: Pacer { period, started: Instant::now(), paused: false },
            links: LinkControl::new(n, scenario.seed),
            current: LinkSet::new(n),
            pending: Pending {
                scheduled: scenario.actions.iter().cloned().collect(),
                process: Vec::new(),
                taking_effect: Vec::new(),
            },
            possible: scenario.network.topology.possible_links(n),
            verdicts: BTreeMap::new(),
            reach: Reach::default(),
            speeds: BTreeMap::new(),
            tasks,
            stop: false,
            step: 0,
        })
    }

    fn decode_upward(&self, owner: AgentId, bytes: &[u8]) -> Option<Upward> {
        let up = decode::<Upward>(bytes).ok()?;
        check_upward(&up, &self.ctx, owner).ok()?;
        Some(up)
    }

    /// Waits for every agent's `Ready`; agents that die or stay silent are
    /// left out of the run.
    pub fn await_ready(&mut self, pids: &[u32]) -> Result<(), ClockError> {
        for (i, pid) in pids.iter().enumerate() {
            self.record.event(0, "agent_start", json!({ "agent": i, "pid": pid }))?;
        }
        let deadline = Instant::now() + startup_timeout(self.roster.len());
        while self.roster.any_starting() && Instant::now() < deadline && !self.stop {
            self.take_reports(deadline, &mut BTreeMap::new())?;
            self.drain_inputs()?;
        }
        for i in self.roster.give_up_starting() {
            self.record.event(0, "agent_not_ready", json!({ "agent": i }))?;
        }
        info!(live = self.roster.live().len(), "swarm connected");
        Ok(())
    }

    /// Takes what reports are waiting (up to `deadline`): `Ready`s mark
    /// agents live, reports of the current step go into `into`.
    fn take_reports(&mut self, deadline: Instant, into: &mut BTreeMap<AgentId, Report>) -> Result<(), ClockError> {
        for (owner, bytes) in self.bus.reports(deadline) {
            let up = self.decode_upward(owner, &bytes);
            if let Some(Upward::Ready { pid, .. }) = &up {
                self.ready_as(owner, *pid);
            }
            match up {
                Some(Upward::Ready { .. }) => match self.roster.get(owner) {
                    Some(Liveness::Starting) => self.mark_ready(owner)?,
                    // A restarted process can say it is ready before the
                    // supervisor's word that it started is read: it counts
                    // once that word is in, so the record's order is fixed.
                    Some(Liveness::Gone) if self.roster.is_restarting(owner) => self.roster.set_ready_early(owner, true),
                    _ => {}
                },
                Some(Upward::Report(r)) if r.header.step == self.step && self.step > 0 => {
                    self.roster.reported(owner, r.header.step);
                    into.insert(owner, r);
                }
                Some(Upward::Report(r)) => {
                    self.record.event(self.step, "late_report", json!({ "agent": owner, "report_step": r.header.step }))?;
                }
                None => {
                    self.record.event(self.step, "report_rejected", json!({ "agent": owner, "bytes": bytes.len() }))?;
                }
            }
        }
        Ok(())
    }

    fn mark_ready(&mut self, agent: AgentId) -> Result<(), ClockError> {
        self.roster.set(agent, Liveness::Live);
        self.roster.set_restarting(agent, false);
        self.roster.set_ready_early(agent, false);
        self.record.event(self.step, "agent_ready", json!({ "agent": agent }))?;
        Ok(())
    }

    /// Runs the steps (or until stopped), then tells the agents to finish.
    pub fn run(mut self) -> Result<ClockOutcome, ClockError> {
        self.pacer.started = Instant::now();
        let mut previous = LinkSet::new(self.scenario.n_robots());
        let mut completed = 0;
        let mut record_failed = None;
        for k in 1..=self.scenario.steps {
            match self.one_step(k, &mut previous) {
                Ok(true) => completed = k,
                Ok(false) => break,
                // The record cannot be written (a full disk): stop as on
                // Ctrl-C, so the agents are told and nothing is left behind.
                Err(ClockError::Record(e)) => {
                    warn!(step = k, "the record cannot be written, stopping: {e}");
                    record_failed = Some(e);
                    self.stop = true;
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        if let Err(e) = self.shutdown() {
            record_failed.get_or_insert(e);
        }
        Ok(ClockOutcome {
            steps_completed: completed,
            record: self.record,
            bus: self.bus,
            inputs: self.inputs,
            stopped_early: self.stop,
            record_failed,
        })
    }

    /// Step `k`, or `false` when the run is to stop before it.
    fn one_step(&mut self, k: Step, previous: &mut LinkSet) -> Result<bool, ClockError> {
        self.drain_inputs()?;
        self.wait_while_paused()?;
        if self.stop || (self.roster.live().is_empty() && !self.roster.any_starting()) {
            return Ok(false);
        }
        self.step = k;
        self.start_pending_restarts(k);
        let links = self.begin_step(k)?;
        let reports = self.exchange(k, previous, &links)?;
        self.finish_step(k, &reports, &links)?;
        *previous = links;
        self.pace(k)?;
        Ok(true)
    }

    /// Collects step `k`'s reports from the agents ticked, until all are
    /// in, the missing ones died, or time is up (the step timeout in
    /// lockstep, the step's slot in realtime).
    fn collect(&mut self, k: Step, expected: &[usize]) -> Result<BTreeMap<AgentId, Report>, ClockError> {
        let mut reports = BTreeMap::new();
        let deadline = match (self.scenario.clock, self.pacer.period) {
            (ClockMode::Realtime, Some(period)) => self.pacer.started + period * k,
            _ => Instant::now() + self.scenario.step_timeout(),
        };
        let missing = |reports: &BTreeMap<AgentId, Report>, roster: &Roster| {
            expected.iter().any(|&i| roster.is_live(i) && !reports.contains_key(&id(i)))
        };
        while missing(&reports, &self.roster) && Instant::now() < deadline {
            self.take_reports(deadline, &mut reports)?;
            self.drain_inputs()?;
        }
        for &i in expected {
            if self.roster.is_live(i) && !reports.contains_key(&id(i)) {
                warn!(agent = i, step = k, "no report in time");
                if self.scenario.clock == ClockMode::Realtime {
                    let slot_ms = self.pacer.period.map_or(0, |p| p.as_millis());
                    self.record.event(k, "report_missed", json!({ "agent": i, "slot_ms": slot_ms }))?;
                } else {
                    self.record.event(k, "clock_timeout", json!({ "agent": i, "timeout_ms": self.scenario.step_timeout_ms }))?;
                }
            }
        }
        Ok(reports)
    }

    /// Waits until step `k`'s slot is over when the clock is paced; commands
    /// are still served meanwhile.
    fn pace(&mut self, k: Step) -> Result<(), ClockError> {
        let Some(period) = self.pacer.period else { return Ok(()) };
        let due = self.pacer.started + period * k;
        while !self.stop {
            let left = due.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            self.wait_input(left.min(INPUT_SLICE))?;
        }
        Ok(())
    }

    fn wait_while_paused(&mut self) -> Result<(), ClockError> {
        let paused_at = Instant::now();
        while self.pacer.paused && !self.stop {
            self.wait_input(INPUT_SLICE)?;
        }
        // A pause shifts the schedule instead of making the clock race.
        self.pacer.started += paused_at.elapsed();
        Ok(())
    }

    /// Tells every live agent to finish, then flushes the record.
    fn shutdown(&mut self) -> Result<(), RecordError> {
        let header = protocol::Header { swarm: self.swarm, sender: protocol::Header::ORCHESTRATOR, step: self.step };
        let bytes = protocol::encode(&protocol::orchestrator_to_agent::Command::Shutdown(header));
        for i in self.roster.live() {
            let _ = self.bus.command(id(i), &bytes);
        }
        self.record.flush_step()
    }
}
