//! The lockstep clock, in a thread of its own because iceoryx2 ports are not
//! `Send`. Each step: compute the world and the links, tick every live agent,
//! collect their reports (a laggard is recorded missing after the step
//! timeout), run the centralised filter, record, flush.

use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use indicatif::ProgressBar;
use protocol::agent_to_orchestrator::{Report, Upward};
use protocol::orchestrator_to_agent::{Command, Tick, TransportLimits};
use protocol::validate::{check_upward, Context};
use protocol::{decode, encode, AgentId, Header, Step, SwarmId};
use serde_json::json;
use tracing::{info, info_span, warn};

use crate::baseline::cf::Centralised;
use crate::bus::Bus;
use crate::links::LinkSet;
use crate::record::{EstimateRow, Record, RecordError, CF, CF_AGENT};
use crate::scenario::Scenario;
use crate::score::Scoreboard;
use crate::supervise::Lifecycle;
use crate::world::World;

/// How long agents get to open their ports and say they are ready.
const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);

#[derive(Debug, thiserror::Error)]
pub enum ClockError {
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("shared-memory transport: {0}")]
    Transport(String),
}

/// An agent the clock knows of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Liveness {
    Starting,
    Live,
    Gone,
}

pub struct Clock<'a> {
    scenario: &'a Scenario,
    swarm: SwarmId,
    bus: Bus,
    record: Record,
    world: World,
    cf: Centralised,
    score: Scoreboard,
    life: Receiver<Lifecycle>,
    agents: Vec<Liveness>,
    ctx: Context,
    /// Pace: at most one step per this long (`--rate`).
    period: Option<Duration>,
    progress: ProgressBar,
    stop: bool,
    step: Step,
}

/// What a finished clock hands back.
pub struct ClockOutcome {
    pub steps_completed: Step,
    pub score: Scoreboard,
    pub record: Record,
    pub bus: Bus,
    pub life: Receiver<Lifecycle>,
    pub stopped_early: bool,
}

pub fn limits(n_agents: usize, scenario: &Scenario) -> TransportLimits {
    let pdf_bytes = scenario.grid.cells() * 8 * scenario.n_targets() * scenario.estimators.len();
    let pair_bytes = 64 + 24 * scenario.n_targets();
    TransportLimits {
        max_message_bytes: u32::try_from(4096 + pdf_bytes + pair_bytes * n_agents).unwrap_or(u32::MAX),
        subscriber_buffer: 4,
    }
}

impl<'a> Clock<'a> {
    pub fn new(
        scenario: &'a Scenario,
        swarm: SwarmId,
        bus: Bus,
        record: Record,
        life: Receiver<Lifecycle>,
        period: Option<Duration>,
        progress: ProgressBar,
    ) -> Result<Self, crate::baseline::cf::CfError> {
        let n = scenario.n_robots();
        Ok(Self {
            scenario,
            swarm,
            bus,
            record,
            world: World::new(scenario),
            cf: Centralised::new(scenario)?,
            score: Scoreboard::new(scenario),
            life,
            agents: vec![Liveness::Starting; n],
            ctx: Context {
                swarm,
                n_agents: n,
                n_targets: scenario.n_targets(),
                cells: scenario.grid.cells(),
                last_step: scenario.steps,
            },
            period,
            progress,
            stop: false,
            step: 0,
        })
    }

    fn id(i: usize) -> AgentId {
        AgentId::try_from(i).unwrap_or(AgentId::MAX)
    }

    /// Records exits and stop requests that arrived meanwhile.
    fn poll_lifecycle(&mut self) -> Result<(), ClockError> {
        loop {
            match self.life.try_recv() {
                Ok(event) => self.on_lifecycle(event)?,
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return Ok(()),
            }
        }
    }

    fn on_lifecycle(&mut self, event: Lifecycle) -> Result<(), ClockError> {
        match &event {
            Lifecycle::Stop => self.stop = true,
            Lifecycle::Exited { agent, .. } => {
                if let Some(state) = self.agents.get_mut(usize::from(*agent)) {
                    *state = Liveness::Gone;
                }
            }
        }
        record_lifecycle(&mut self.record, &mut self.score, self.step, false, event)?;
        Ok(())
    }

    fn live(&self) -> impl Iterator<Item = usize> + '_ {
        self.agents.iter().enumerate().filter(|(_, s)| **s == Liveness::Live).map(|(i, _)| i)
    }

    /// Waits for every agent's `Ready`; agents that die or stay silent are
    /// left out of the run.
    pub fn await_ready(&mut self, pids: &[u32]) -> Result<(), ClockError> {
        for (i, pid) in pids.iter().enumerate() {
            self.record.event(0, "agent_start", json!({ "agent": i, "pid": pid }))?;
        }
        let deadline = Instant::now() + STARTUP_TIMEOUT;
        while self.agents.contains(&Liveness::Starting) && Instant::now() < deadline && !self.stop {
            for (owner, bytes) in self.bus.reports(deadline) {
                if let Ok(Upward::Ready { header, .. }) = self.decode_upward(owner, &bytes) {
                    if let Some(s) = self.agents.get_mut(usize::from(header.sender)) {
                        if *s == Liveness::Starting {
                            *s = Liveness::Live;
                        }
                    }
                }
            }
            self.poll_lifecycle()?;
        }
        for i in 0..self.agents.len() {
            if self.agents[i] == Liveness::Starting {
                self.agents[i] = Liveness::Gone;
                self.record.event(0, "agent_not_ready", json!({ "agent": i }))?;
            }
        }
        info!(live = self.live().count(), "swarm connected");
        Ok(())
    }

    fn decode_upward(&mut self, owner: AgentId, bytes: &[u8]) -> Result<Upward, ()> {
        let up = decode::<Upward>(bytes).map_err(|_| ())?;
        check_upward(&up, &self.ctx, owner).map_err(|_| ())?;
        Ok(up)
    }

    fn tick(&self, i: usize, k: Step, previous: &LinkSet, links: &LinkSet, state: &crate::world::WorldState) -> Tick {
        let id = Self::id(i);
        Tick {
            header: Header { swarm: self.swarm, sender: Header::ORCHESTRATOR, step: k },
            pose: state.robots[i],
            truth: state.targets.clone(),
            links_in: previous.in_neighbours(id),
            links_out: links.out_neighbours(id),
            want_pdf: self.scenario.wants_pdf(k),
        }
    }

    /// Runs steps `1..=steps` (or until stopped).
    pub fn run(mut self) -> Result<ClockOutcome, ClockError> {
        let n = self.scenario.n_robots();
        let mut previous = LinkSet::new(n);
        let started = Instant::now();
        for k in 1..=self.scenario.steps {
            self.poll_lifecycle()?;
            if self.stop || self.live().next().is_none() {
                break;
            }
            self.step = k;
            let _span = info_span!("step", k).entered();
            let state = self.world.state(k);
            let links = self.scenario.network.links_at(k, &state.robots);
            for (t, p) in state.targets.iter().enumerate() {
                self.record.truth(k, t, *p)?;
            }
            for (i, p) in state.robots.iter().enumerate() {
                self.record.robot(k, i, *p)?;
            }
            for (from, to) in links.edges() {
                self.record.link(k, from, to)?;
            }

            let live: Vec<usize> = self.live().collect();
            for &i in &live {
                let tick = self.tick(i, k, &previous, &links, &state);
                if let Err(e) = self.bus.command(Self::id(i), &encode(&Command::Tick(tick))) {
                    self.record.event(k, "tick_failed", json!({ "agent": i, "reason": e.to_string() }))?;
                }
            }
            let reports = self.collect(k, &live)?;

            let cf = self.cf.step(k, &reports, &state);
            for e in &cf {
                let error = e.map.dist(state.targets[usize::from(e.target)]);
                self.record.estimate(&EstimateRow { step: k, agent: CF_AGENT, estimator: CF, estimate: e, error })?;
                if self.scenario.wants_pdf(k) || k == self.scenario.steps {
                    if let Some(pdf) = &e.pdf {
                        self.record.pdf(CF, CF_AGENT, e.target, k, self.scenario.grid.ny, self.scenario.grid.nx, pdf)?;
                    }
                }
            }
            self.score.cf(k, &cf, &state);
            for (agent, report) in &reports {
                for r in &report.readings {
                    self.record.measurement(k, *agent, r.target, &r.reading)?;
                }
                for e in &report.estimates {
                    let error = e.map.dist(state.targets[usize::from(e.target)]);
                    let name = e.estimator.name();
                    self.record.estimate(&EstimateRow { step: k, agent: i64::from(*agent), estimator: name, estimate: e, error })?;
                    if let Some(pdf) = &e.pdf {
                        self.record.pdf(name, i64::from(*agent), e.target, k, self.scenario.grid.ny, self.scenario.grid.nx, pdf)?;
                    }
                }
                let inbox = report.inbox;
                if inbox.rejected() > 0 {
                    self.record.event(k, "messages_rejected", json!({
                        "agent": agent,
                        "undecodable": inbox.undecodable,
                        "foreign_swarm": inbox.foreign_swarm,
                        "wrong_sender": inbox.wrong_sender,
                        "wrong_step": inbox.wrong_step,
                        "invalid": inbox.invalid,
                    }))?;
                }
            }
            self.score.step(k, &reports, &state, &links);
            self.record.flush_step()?;
            self.progress.inc(1);
            previous = links;
            if let Some(period) = self.period {
                let due = started + period * k;
                std::thread::sleep(due.saturating_duration_since(Instant::now()));
            }
        }
        self.shutdown()?;
        Ok(ClockOutcome {
            steps_completed: self.step,
            score: self.score,
            record: self.record,
            bus: self.bus,
            life: self.life,
            stopped_early: self.stop,
        })
    }

    /// Collects step `k`'s reports from `expected` agents, until all are in,
    /// the ones missing have died, or the step timeout passes.
    fn collect(&mut self, k: Step, expected: &[usize]) -> Result<BTreeMap<AgentId, Report>, ClockError> {
        let mut reports = BTreeMap::new();
        let deadline = Instant::now() + self.scenario.step_timeout();
        let missing = |reports: &BTreeMap<AgentId, Report>, agents: &[Liveness]| {
            expected
                .iter()
                .filter(|&&i| agents[i] == Liveness::Live && !reports.contains_key(&Self::id(i)))
                .count()
        };
        while missing(&reports, &self.agents) > 0 && Instant::now() < deadline {
            for (owner, bytes) in self.bus.reports(deadline) {
                match self.decode_upward(owner, &bytes) {
                    Ok(Upward::Report(r)) if r.header.step == k => {
                        reports.insert(owner, r);
                    }
                    Ok(Upward::Report(r)) => {
                        self.record.event(k, "late_report", json!({ "agent": owner, "report_step": r.header.step }))?;
                    }
                    Ok(Upward::Ready { .. }) => {}
                    Err(()) => {
                        self.record.event(k, "report_rejected", json!({ "agent": owner, "bytes": bytes.len() }))?;
                    }
                }
            }
            self.poll_lifecycle()?;
        }
        for &i in expected {
            if self.agents[i] == Liveness::Live && !reports.contains_key(&Self::id(i)) {
                warn!(agent = i, step = k, "no report within the step timeout");
                self.record.event(k, "clock_timeout", json!({ "agent": i, "timeout_ms": self.scenario.step_timeout_ms }))?;
            }
        }
        Ok(reports)
    }

    /// Tells every live agent to finish.
    fn shutdown(&mut self) -> Result<(), ClockError> {
        let header = Header { swarm: self.swarm, sender: Header::ORCHESTRATOR, step: self.step };
        let bytes = encode(&Command::Shutdown(header));
        for i in self.live().collect::<Vec<_>>() {
            let _ = self.bus.command(Self::id(i), &bytes);
        }
        self.record.flush_step()?;
        Ok(())
    }
}

/// Records what happened to a process. `finished`: the run is over, so a
/// clean exit is the expected end, not a loss.
pub fn record_lifecycle(
    record: &mut Record,
    score: &mut Scoreboard,
    step: Step,
    finished: bool,
    event: Lifecycle,
) -> Result<(), RecordError> {
    match event {
        Lifecycle::Stop => record.event(step, "stop_requested", json!({})),
        Lifecycle::Exited { agent, pid, code, signal } => {
            let lost = !finished || code != Some(0);
            if lost {
                warn!(agent, ?code, ?signal, step, "agent lost");
                score.lost(agent, step, code, signal);
            }
            record.event(
                step,
                "agent_exit",
                json!({ "agent": agent, "pid": pid, "code": code, "signal": signal, "lost": lost }),
            )
        }
    }
}
