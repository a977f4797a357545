//! The agent's step loop (Algorithm 2's receive, observe, update, send),
//! independent of how bytes travel.

use std::time::Duration;

use protocol::agent_to_agent::{AgentMessage, Pair, Payload, TargetReading};
use protocol::agent_to_orchestrator::{Estimate, Inbox, Report, Upward};
use protocol::orchestrator_to_agent::{AgentSpec, Command, EstimatorKind, Tick};
use protocol::validate::{check_command, Context};
use protocol::{decode, encode, Header};
use rand::rngs::StdRng;
use tracing::{debug, info, info_span, warn};

use crate::belief;
use crate::consensus::Cbdf;
use crate::rounds;
use crate::estimator::{self, Estimator};
use crate::filter::grid::Grid;
use crate::inbox;
use crate::mission::Mission;
use crate::sensor;
use crate::transport::{Transport, TransportError, Wake};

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
    estimators: Vec<Box<dyn Estimator>>,
    /// CbDF, when the scenario runs it: it talks in rounds, not buffers.
    consensus: Option<Cbdf>,
    /// Messages that arrived early, for the next step.
    held: Vec<crate::transport::Arrival>,
    /// The planner, for a robot that moves itself.
    mission: Option<Mission>,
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
    Grid(#[from] crate::filter::GridError),
    #[error("estimator: {0}")]
    Estimator(#[from] crate::estimator::EstimatorError),
    #[error("agent id {agent} in a swarm of {n}")]
    Id { agent: u16, n: usize },
    #[error("consensus: {0}")]
    Consensus(#[from] crate::consensus::CbdfError),
    #[error("mission: {0}")]
    Mission(#[from] crate::mission::MissionError),
}

/// Why a step could not be taken; the agent skips it and says so.
#[derive(Debug, thiserror::Error)]
pub enum StepFailure {
    #[error(transparent)]
    Filter(#[from] crate::dbf::StepError),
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
        let estimators = spec
            .estimators
            .iter()
            .filter(|&&k| k != EstimatorKind::Cbdf)
            .map(|&k| estimator::build(k, &spec, &grid))
            .collect::<Result<Vec<_>, _>>()?;
        let consensus =
            if spec.estimators.contains(&EstimatorKind::Cbdf) { Some(Cbdf::new(&spec, &grid)?) } else { None };
        let mission = Mission::new(&spec, &grid)?;
        Ok(Self { spec, grid, ctx, rng, estimators, consensus, held: Vec::new(), mission })
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    fn header(&self, step: u32) -> Header {
        Header { swarm: self.spec.swarm, sender: self.spec.agent, step }
    }

    /// One step: `arrivals` is everything that came in since the last one.
    /// One step: `arrivals` is everything that came in since the last one;
    /// `transport` carries the consensus rounds, if CbDF runs.
    pub fn step(
        &mut self,
        tick: &Tick,
        mut arrivals: Vec<crate::transport::Arrival>,
        transport: &mut dyn Transport,
    ) -> Result<StepOutput, StepFailure> {
        let k = tick.header.step;
        let mut stats = Inbox::default();
        arrivals.splice(0..0, std::mem::take(&mut self.held));
        let sorted = inbox::sort(arrivals, tick, &self.ctx, self.spec.clock, &mut stats);
        self.held = sorted.held;
        let accepted = sorted.accepted;

        // Checked in `new`: the own id indexes the sensors.
        let own_sensor = &self.spec.sensors[usize::from(self.spec.agent)];
        let readings: Vec<TargetReading> = tick
            .truth
            .iter()
            .enumerate()
            .filter_map(|(t, &target)| {
                let target_id = u16::try_from(t).ok()?;
                let reading = sensor::observe(own_sensor, tick.pose, target, &mut self.rng);
                Some(TargetReading { target: target_id, reading })
            })
            .collect();
        let own = Pair { agent: self.spec.agent, step: k, pose: tick.pose, readings: readings.clone() };

        let mut payloads = Vec::with_capacity(self.estimators.len());
        let mut estimates = Vec::new();
        for est in &mut self.estimators {
            let kind = est.kind();
            let received: Vec<&Payload> = accepted
                .iter()
                .flat_map(|a| a.message.payloads.iter())
                .filter(|p| p.kind() == kind)
                .collect();
            let recv_bytes: usize = received.iter().map(|p| protocol::codec::encoded_len(*p)).sum();
            let diverged = est.step(k, &own, &received)?;
            let payload = est.payload();
            let cb_bytes = protocol::codec::encoded_len(&payload);
            let sent_bytes = cb_bytes * tick.links_out.len();
            for (t, &truth) in tick.truth.iter().enumerate() {
                let Ok(target) = u16::try_from(t) else { break };
                let Some(pdf) = est.posterior(target) else { continue };
                let diverged = diverged.get(t).copied().unwrap_or(false);
                estimates.push(Estimate {
                    cb_pairs: saturate(est.cb_pairs()),
                    cb_bytes: saturate(cb_bytes),
                    stored_lag: est.stored_lag(k),
                    lost_pairs: u32::try_from(est.lost_pairs()).unwrap_or(u32::MAX),
                    sent_bytes: saturate(sent_bytes),
                    recv_bytes: saturate(recv_bytes),
                    ..belief::estimate(kind, target, pdf, &self.grid, Some(truth), diverged, tick.want_pdf)
                });
            }
            payloads.push(payload);
        }
        if let Some(cbdf) = self.consensus.as_mut() {
            let diverged = cbdf.local_update(&own);
            let header = Header { swarm: self.spec.swarm, sender: self.spec.agent, step: k };
            let x = rounds::exchange(cbdf, tick, header, &self.ctx, transport, &mut self.held, &mut stats)?;
            for (t, &truth) in tick.truth.iter().enumerate() {
                let (Ok(target), Some(pdf)) = (u16::try_from(t), cbdf.posterior(t)) else { continue };
                let diverged = diverged.get(t).copied().unwrap_or(false);
                estimates.push(Estimate {
                    cb_bytes: saturate(x.payload_bytes),
                    sent_bytes: saturate(x.sent_bytes),
                    recv_bytes: saturate(x.recv_bytes),
                    ..belief::estimate(EstimatorKind::Cbdf, target, pdf, &self.grid, Some(truth), diverged, tick.want_pdf)
                });
            }
        }
        if estimates.iter().any(|e| e.diverged) {
            warn!(step = k, "a filter found no cell consistent with its evidence and kept its PDF");
        }
        // Planning comes last: it uses this step's fused beliefs.
        let plan = self.mission.as_mut().map(|m| {
            let _span = info_span!("plan").entered();
            m.step(tick, &readings, &self.estimators, &self.grid)
        });
        let message = encode(&AgentMessage { header: self.header(k), payloads });
        let report = Report { header: self.header(k), pose: tick.pose, readings, estimates, inbox: stats, plan };
        Ok(StepOutput { message, report })
    }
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
    let parent = std::os::unix::process::parent_id();
    let mut last_step = 0;
    loop {
        let bytes = match transport.next_command(IDLE_CHECK)? {
            Wake::Command(bytes) => bytes,
            Wake::Terminate => return Ok(Exit::Terminated),
            Wake::Idle => {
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
                let arrivals = transport.drain_peers();
                let out = match agent.step(&tick, arrivals, transport) {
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
