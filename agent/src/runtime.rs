//! The agent's step loop (Algorithm 2's receive, observe, update, send),
//! independent of how bytes travel.

use std::time::Duration;

use protocol::agent_to_agent::{AgentMessage, Pair, Payload, TargetReading};
use protocol::agent_to_orchestrator::{Estimate, Inbox, Report, Upward};
use protocol::model::EstimatorKind;
use protocol::orchestrator_to_agent::{AgentSpec, ClockMode, Command, Tick};
use protocol::validate::{check_command, Context};
use protocol::{decode, encode, AgentId, Header, Step};
use rand::rngs::StdRng;
use tracing::{debug, info, info_span, warn};

use estimation::belief;
use estimation::estimator::Estimator;
use estimation::kinds;
use estimation::filter::grid::Grid;
use estimation::sensor;
use transport::{Arrival, Transport, TransportError, Wake};

use crate::inbox::{self, Accepted};
use crate::mission::Mission;
use crate::peer_wait::{self, Waits};
use crate::rounds::{self, Exchanged};

/// How often an idle agent checks that its orchestrator is still there.
const IDLE_CHECK: Duration = Duration::from_secs(1);

/// Why the agent stopped.
#[derive(Debug, PartialEq, Eq)]
pub enum Exit {
    /// The orchestrator said so, or the last step is done.
    Shutdown,
    /// SIGTERM/SIGINT.
    Terminated,
    /// The orchestrator process disappeared.
    Orphaned,
}

pub struct Agent {
    spec: AgentSpec,
    grid: Grid,
    ctx: Context,
    rng: StdRng,
    /// In the spec's order, except that those with rounds come last: their
    /// rounds follow everyone's step.
    estimators: Vec<Box<dyn Estimator>>,
    /// Messages that arrived early, for the next step.
    held: Vec<Arrival>,
    /// Those that arrived early over a link that was down, dropped: the
    /// next step counts them.
    early_link_down: u32,
    /// The planner, for a robot that moves itself.
    mission: Option<Mission>,
    /// The robot of a task run (issue 16).
    teamwork: Option<crate::mission::teamwork::TeamworkMission>,
    /// What waiting for the neighbours' messages came to (a transport
    /// that does not order them before the tick, [`peer_wait`]).
    waits: Waits,
}

/// What one step produced: the message for the neighbours and the report.
pub struct StepOutput {
    pub message: Vec<u8>,
    pub report: Report,
}

/// Why an agent cannot run the spec it was given.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    #[error("grid: {0}")]
    Grid(#[from] estimation::filter::GridError),
    #[error("estimator: {0}")]
    Estimator(#[from] estimation::kinds::EstimatorError),
    #[error("agent id {agent} in a swarm of {n}")]
    Id { agent: u16, n: usize },
    #[error("mission: {0}")]
    Mission(#[from] crate::mission::MissionError),
}

/// Why a step could not be taken; the agent skips it and says so.
#[derive(Debug, thiserror::Error)]
pub enum StepFailure {
    #[error(transparent)]
    Filter(#[from] estimation::dbf::StepError),
    #[error(transparent)]
    Transport(#[from] TransportError),
}

impl Agent {
    pub fn new(spec: AgentSpec) -> Result<Self, AgentError> {
        if usize::from(spec.agent) >= spec.n_agents() {
            return Err(AgentError::Id { agent: spec.agent, n: spec.n_agents() });
        }
        let grid = Grid::new(spec.grid)?;
        let ctx = Context {
            swarm: spec.swarm,
            n_agents: spec.n_agents(),
            n_targets: spec.targets.len(),
            cells: spec.grid.cells(),
            last_step: spec.steps,
        };
        let rng = sensor::agent_rng(spec.seed, spec.agent);
        let mut estimators =
            spec.estimators.iter().map(|&k| kinds::build(k, &spec, &grid)).collect::<Result<Vec<_>, _>>()?;
        estimators.sort_by_key(|e| e.rounds() > 0);
        let mission = Mission::new(&spec, &grid)?;
        let teamwork = spec.teamwork.as_ref().map(crate::mission::teamwork::TeamworkMission::new);
        Ok(Self { spec, grid, ctx, rng, estimators, held: Vec::new(), early_link_down: 0, mission, teamwork, waits: Waits::default() })
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    pub fn waits(&self) -> Waits {
        self.waits
    }

    fn header(&self, step: u32) -> Header {
        Header { swarm: self.spec.swarm, sender: self.spec.agent, step }
    }

    /// One step: what came in since the last one is taken from
    /// `transport`, which also carries the rounds of estimators that have
    /// them.
    pub fn step(&mut self, tick: &Tick, transport: &mut dyn Transport) -> Result<StepOutput, StepFailure> {
        let k = tick.header.step;
        let mut stats = Inbox::default();

        // Receive: what the links delivered, gated by the inbox. What came
        // over a link that was down is dropped on its header, uncopied; so
        // is what came early over a link that is down now (lockstep, whose
        // next step is sure to judge it by this step's links, and without
        // rounds, which would look at it), counted at the next step as it
        // would have been, so that the record does not depend on when it came.
        let (ctx, clock) = (&self.ctx, self.spec.clock);
        let drop_early = clock == ClockMode::Lockstep && self.estimators.iter().all(|e| e.rounds() == 0);
        let mut early_down = 0;
        let mut arrivals = transport.drain_peers_kept(&mut |owner, bytes| {
            if inbox::over_a_down_link(owner, bytes, tick, ctx, clock) {
                stats.link_down += 1;
                false
            } else if drop_early && inbox::early_over_a_down_link(owner, bytes, tick, ctx, clock) {
                early_down += 1;
                false
            } else {
                true
            }
        });
        stats.link_down += std::mem::replace(&mut self.early_link_down, early_down);
        arrivals.splice(0..0, std::mem::take(&mut self.held));
        let (missing, waited) = peer_wait::complete(&mut arrivals, tick, &self.spec, transport);
        self.waits.add(&missing, waited);
        stats.never_came = u32::try_from(missing.len()).unwrap_or(u32::MAX);
        if !missing.is_empty() {
            warn!(step = k, ?missing, "these neighbours' messages of the step before never came");
        }
        let sorted = inbox::sort(arrivals, tick, &self.ctx, self.spec.clock, &mut stats);
        self.held = sorted.held;

        // Observe: the own sensor on the truth it was sent.
        let readings = self.observe(tick);
        let own = Pair { agent: self.spec.agent, step: k, pose: tick.pose, readings: readings.clone() };

        // Fuse: every estimator's step, then the rounds of those that have them.
        let mut received_bytes = Vec::with_capacity(self.estimators.len());
        let mut diverged = Vec::with_capacity(self.estimators.len());
        let gone: Vec<(AgentId, Step)> = tick.gone.iter().map(|g| (g.agent, g.last_step)).collect();
        for est in &mut self.estimators {
            est.set_gone(&gone);
            let received = of_kind(&sorted.accepted, est.kind());
            received_bytes.push(received.iter().map(|p| protocol::codec::encoded_len(*p)).sum::<usize>());
            diverged.push(est.step(k, &own, &received)?);
        }
        let header = self.header(k);
        let mut exchanged = vec![Exchanged::default(); self.estimators.len()];
        for (est, x) in self.estimators.iter_mut().zip(&mut exchanged) {
            if est.rounds() > 0 {
                *x = rounds::exchange(est.as_mut(), tick, header, &self.ctx, transport, &mut self.held, &mut stats)?;
            }
        }
        let mut payloads = Vec::with_capacity(self.estimators.len());
        let mut estimates = Vec::new();
        for (i, est) in self.estimators.iter().enumerate() {
            let payload = est.payload();
            let step_bytes = payload.as_ref().map_or(0, protocol::codec::encoded_len);
            let figures = Figures {
                cb_bytes: if payload.is_some() { step_bytes } else { exchanged[i].payload_bytes },
                sent_bytes: step_bytes * tick.links_out.len() + exchanged[i].sent_bytes,
                recv_bytes: received_bytes[i] + exchanged[i].recv_bytes,
            };
            estimates.extend(self.estimates(est.as_ref(), tick, &diverged[i], figures));
            payloads.extend(payload);
        }
        if estimates.iter().any(|e| e.diverged) {
            warn!(step = k, "a filter found no cell consistent with its evidence and kept its PDF");
        }

        // Plan: on this step's fused beliefs.
        // The in-neighbours' readings of people, over the links that were
        // up (the inbox let through only those).
        let heard: Vec<_> = sorted.accepted.iter().flat_map(|a| a.message.people.iter().cloned()).collect();
        let (plan, people, own_people) = match self.mission.as_mut() {
            Some(m) => {
                let _span = info_span!("plan").entered();
                let (plan, people, own) = m.step(tick, &readings, &self.estimators, &self.grid, &heard);
                (Some(plan), people, own)
            }
            None => (None, Vec::new(), Vec::new()),
        };

        let teamwork = self.teamwork.as_mut().zip(tick.teamwork.as_ref()).map(|(m, t)| Box::new(m.step(k, t)));

        // Send: the buffers for the neighbours, the report for the orchestrator.
        let message = encode(&AgentMessage { header: self.header(k), payloads, people: own_people });
        let report = Report { header: self.header(k), pose: tick.pose, readings, estimates, inbox: stats, plan, people, teamwork };
        Ok(StepOutput { message, report })
    }

    /// The own sensor's reading of every target.
    fn observe(&mut self, tick: &Tick) -> Vec<TargetReading> {
        // Checked in `new`: the own id indexes the sensors.
        let own_sensor = &self.spec.sensors[usize::from(self.spec.agent)];
        tick.truth
            .iter()
            .enumerate()
            .filter_map(|(t, &target)| {
                let target = u16::try_from(t).ok().map(|id| (id, target))?;
                Some(TargetReading { target: target.0, reading: sensor::observe(own_sensor, tick.pose, target.1, &mut self.rng) })
            })
            .collect()
    }

    /// What `est` reports of every target this step.
    fn estimates(&self, est: &dyn Estimator, tick: &Tick, diverged: &[bool], figures: Figures) -> Vec<Estimate> {
        let k = tick.header.step;
        tick.truth
            .iter()
            .enumerate()
            .filter_map(|(t, &truth)| {
                let target = u16::try_from(t).ok()?;
                let pdf = est.posterior(target)?;
                let diverged = diverged.get(t).copied().unwrap_or(false);
                Some(Estimate {
                    cb_pairs: saturate(est.cb_pairs()),
                    cb_bytes: saturate(figures.cb_bytes),
                    stored_lag: est.stored_lag(k),
                    lost_pairs: u32::try_from(est.lost_pairs()).unwrap_or(u32::MAX),
                    sent_bytes: saturate(figures.sent_bytes),
                    recv_bytes: saturate(figures.recv_bytes),
                    ..belief::estimate(est.kind(), target, pdf, &self.grid, Some(truth), diverged, tick.want_pdf)
                })
            })
            .collect()
    }
}

/// An estimator's traffic of one step, in bytes: what it sends per link
/// per exchange, and all it sent and received.
#[derive(Debug, Clone, Copy)]
struct Figures {
    cb_bytes: usize,
    sent_bytes: usize,
    recv_bytes: usize,
}

/// The payloads of `kind` among the accepted messages, by sender.
fn of_kind(accepted: &[Accepted], kind: EstimatorKind) -> Vec<&Payload> {
    accepted.iter().flat_map(|a| a.message.payloads.iter()).filter(|p| p.kind() == kind).collect()
}

fn saturate(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// Why the agent process ended with an error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Spec(#[from] AgentError),
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// Announces the agent, then runs steps until told to stop.
pub fn run(spec: AgentSpec, transport: &mut dyn Transport) -> Result<Exit, RunError> {
    let mut agent = Agent::new(spec)?;
    let me = agent.spec.agent;
    let _span = info_span!("agent", id = me).entered();
    transport.send_up(&encode(&Upward::Ready { header: agent.header(0), pid: std::process::id() }))?;
    info!(steps = agent.spec.steps, "ready");
    let exit = steps(&mut agent, transport)?;
    let waits = agent.waits();
    if waits != Waits::default() {
        info!(steps_waited = waits.steps_waited, never_came = waits.never_came, "waited for neighbours' messages");
    }
    Ok(exit)
}

/// Takes commands and runs steps until told to stop.
fn steps(agent: &mut Agent, transport: &mut dyn Transport) -> Result<Exit, RunError> {
    let parent = std::os::unix::process::parent_id();
    let mut last_step = 0;
    loop {
        let bytes = match transport.next_command(IDLE_CHECK) {
            // The transport saw the orchestrator go (over Zenoh: its
            // liveliness token disappeared, as on another host, where no
            // parent-death signal reaches).
            Err(TransportError::Disconnected) => {
                warn!("orchestrator gone; exiting");
                return Ok(Exit::Orphaned);
            }
            Err(e) => return Err(e.into()),
            Ok(Wake::Command(bytes)) => bytes,
            Ok(Wake::Terminate) => return Ok(Exit::Terminated),
            Ok(Wake::Idle) => {
                if std::os::unix::process::parent_id() != parent {
                    warn!("orchestrator gone; exiting");
                    return Ok(Exit::Orphaned);
                }
                continue;
            }
        };
        let command = match decode::<Command>(&bytes) {
            Ok(c) if check_command(&c, agent.context()).is_ok() => c,
            _ => {
                warn!("ignored a malformed command");
                continue;
            }
        };
        match command {
            Command::Shutdown(_) => return Ok(Exit::Shutdown),
            Command::Tick(tick) => {
                // A restarted agent starts at `first_step`; a repeated or
                // stale tick is never run twice.
                if tick.header.step < agent.spec.first_step || tick.header.step <= last_step {
                    warn!(step = tick.header.step, "ignored a stale tick");
                    continue;
                }
                last_step = tick.header.step;
                let _step = info_span!("step", k = tick.header.step).entered();
                let out = match agent.step(&tick, transport) {
                    Ok(out) => out,
                    Err(e) => {
                        warn!(step = tick.header.step, "step skipped: {e}");
                        continue;
                    }
                };
                debug!(bytes = out.message.len(), accepted = out.report.inbox.accepted, "step done");
                transport.broadcast(&out.message)?;
                transport.send_up(&encode(&Upward::Report(out.report)))?;
            }
        }
    }
}
