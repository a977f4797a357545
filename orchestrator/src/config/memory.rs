//! How much memory a scenario needs, roughly, so that one the machine cannot
//! hold is refused before anything starts rather than found out by the
//! kernel's OOM killer an hour in. Validation bounds each size (cells per
//! axis, targets, robots, steps); this bounds their product.
//!
//! What is counted (bytes resident while the run is at its largest):
//!
//! Per agent process:
//! - the process itself (measured, 1.5 MiB) and its transport ports: every
//!   agent subscribes to every peer's buffer, about 96 KiB of iceoryx2
//!   port state per peer (its subscriber, both ends of the connection, the
//!   peer's segment mapped; measured 80-90 KiB per peer from 16 to 64
//!   agents, resident from the start). Quadratic in the swarm: the term
//!   that bounds large swarms.
//! - the grid's cell centres (16 bytes a cell), once for the agent and once
//!   per estimator;
//! - per estimator, the beliefs it keeps per target (a grid PDF is 8 bytes
//!   a cell; a particle set 24 bytes a particle plus its histogram):
//!   LIFO one per static target, the stored belief and the estimate per
//!   moving one, plus the copy a step reruns; FIFO the stored belief, the
//!   estimate, the step's running copy and `estimation::dbf::DEFAULT_REPLAY_DEPTH` + 1
//!   cached times (the cache full, which a run reaches once some robot's
//!   pairs lag that many steps; a well-connected swarm keeps fewer);
//!   CbDF its own PDF, the round's sum, share and encoding, and every
//!   peer's round message raw and decoded (every peer's: the transport is
//!   a full mesh, links are applied on arrival);
//! - a filter step's working set (prediction's two buffers, the update's
//!   log posterior; a particle resampling's copies);
//! - the pairs its buffers hold (LIFO one per robot, FIFO one per robot
//!   and time not yet trimmed, counted as 24 times with trimming) and the
//!   step's messages: the one it sends and every peer's, raw and decoded;
//! - the report, with every PDF at a step that records them, built and
//!   encoded, and its publisher's segment (as the buffer's);
//! - the shared memory of its messages: its buffer publisher's segment,
//!   subscriber buffer + 2 samples of a power of two of at least 4 KiB
//!   (`transport::iox::Outbox`; zeroed at creation, so resident; after
//!   growing, the smaller segments it replaced for a few sends, at most as
//!   much again), and the pages of every peer's message it reads;
//!
//! The orchestrator: its process and ports (measured: 130-200 KiB per
//! agent; the pages of each agent's report it reads are counted with the
//! reports),
//! CF (the grid, a PDF per target, its recorded copy and a step's working
//! set), every agent's report of a step that records PDFs (raw and
//! decoded), and the link set of every step, which the scoreboard keeps.
//!
//! Not counted: program text (shared), the planner's fit (pooled to a few
//! hundred points), buffers of the record's writers, a restarted agent
//! briefly overlapping its predecessor. Measured against `scale6` to
//! `scale64` and grids up to 300 x 300 the estimate is above the resident
//! anonymous memory by up to 2x (FIFO with many targets, whose replay
//! cache a short well-connected run never fills) and within 10% for the
//! scale configs, whose transport ports dominate.

use std::fmt;

use estimation::filter::DEFAULT_PARTICLES;
use protocol::model::EstimatorKind;

mod beliefs;
mod machine;

pub use machine::{available, bytes, count, Available, ASSUMED_AVAILABLE};
use machine::{KIB, MIB};

use super::key::{Key, Problem};
use crate::links::Topology;
use crate::scenario::Scenario;


/// An agent with no peers on a tiny grid (measured).
const AGENT_BASE: u64 = 3 * MIB / 2;
/// An agent's subscriber on one peer's buffer, with both ends of their
/// connections (measured).
const AGENT_PER_PEER: u64 = 96 * KIB;
/// The orchestrator with no agents (measured).
const ORCHESTRATOR_BASE: u64 = 2 * MIB;
/// The orchestrator's ports and bookkeeping for one agent (measured).
const ORCHESTRATOR_PER_AGENT: u64 = 256 * KIB;
/// A cell centre (`Vec2`).
const CENTRE: u64 = 16;
/// A PDF's mass per cell.
const MASS: u64 = 8;
/// A particle: position and weight.
const PARTICLE: u64 = 24;
/// A pair in memory: agent, step, pose, the readings' vector...
const PAIR: u64 = 64;
/// ... and one reading per target.
const READING: u64 = 32;
/// A pair on the wire: header fields, then a reading per target.
const PAIR_WIRE: u64 = 16;
const READING_WIRE: u64 = 24;
/// With trimming, FIFO holds the pairs of the times not yet known to be
/// everywhere: about the network's diameter and a few steps of track-list
/// round trip. Without it, every time (or the window).
const TRIMMED_TIMES: u64 = 24;
/// iceoryx2 hands out slices from 4 KiB, in powers of two.
const MIN_SLICE: u64 = 4096;
/// A report without PDFs: header, pose, readings, per estimate figures.
const REPORT_BASE: u64 = 4096;
const ESTIMATE: u64 = 160;
/// The scoreboard's link set of one step: two sorted sets per robot, and
/// each link in two of them.
const LINKS_PER_ROBOT: u64 = 96;
const LINKS_PER_LINK: u64 = 24;

/// Whose memory a [`Term`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Whose {
    /// Each agent process holds this much.
    Agent,
    Orchestrator,
}

/// One counted item of the estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub whose: Whose,
    /// Bytes; an agent's term is per agent.
    pub bytes: u64,
    /// What is counted, as the product it is: `fifo: 1,024 targets x 16
    /// PDFs x 4,000,000 cells x 8 bytes (...)`.
    pub what: String,
    /// The config key that drives it, for the refusal.
    key: Key,
}

impl Term {
    /// The config key that drives this term (`field`, `targets`, `robots`,
    /// `record.pdf_steps`, `run.steps`).
    pub fn key(&self) -> String {
        self.key.to_string()
    }
}

/// The estimate of one scenario: see the module doc for what is counted.
#[derive(Debug, Clone, PartialEq)]
pub struct MemoryEstimate {
    pub agents: u64,
    pub terms: Vec<Term>,
}

impl MemoryEstimate {
    /// What one agent process needs.
    pub fn per_agent(&self) -> u64 {
        self.sum(Whose::Agent)
    }

    pub fn orchestrator(&self) -> u64 {
        self.sum(Whose::Orchestrator)
    }

    /// Every agent and the orchestrator.
    pub fn total(&self) -> u64 {
        self.agents.saturating_mul(self.per_agent()).saturating_add(self.orchestrator())
    }

    /// The term that adds the most to the total (an agent's counted once
    /// per agent).
    pub fn biggest(&self) -> Option<&Term> {
        self.terms.iter().max_by_key(|t| self.share(t))
    }

    /// What `term` adds to the total.
    pub fn share(&self, term: &Term) -> u64 {
        match term.whose {
            Whose::Agent => term.bytes.saturating_mul(self.agents),
            Whose::Orchestrator => term.bytes,
        }
    }

    fn sum(&self, whose: Whose) -> u64 {
        self.terms.iter().filter(|t| t.whose == whose).fold(0, |a, t| a.saturating_add(t.bytes))
    }
}

impl fmt::Display for MemoryEstimate {
    /// `about 63.0 MiB (6 agents x 9.3 MiB + the orchestrator's 7.2 MiB)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "about {} ({} agent{} x {} + the orchestrator's {})",
            bytes(self.total()),
            self.agents,
            if self.agents == 1 { "" } else { "s" },
            bytes(self.per_agent()),
            bytes(self.orchestrator())
        )
    }
}

/// The estimate of `s` (see the module doc).
pub fn estimate(s: &Scenario) -> MemoryEstimate {
    Estimator::new(s).terms()
}

/// Refuses `s` if it needs more than `available`, at the key that drives
/// its biggest term.
pub(crate) fn check(s: &Scenario, available: &Available) -> Result<MemoryEstimate, Problem> {
    let e = estimate(s);
    if e.total() <= available.bytes {
        return Ok(e);
    }
    let Some(big) = e.biggest() else { return Ok(e) };
    let per = match big.whose {
        Whose::Agent if e.agents > 1 => " per agent",
        _ => "",
    };
    Err(big.key.problem(format!(
        "the scenario needs {e}, more than this machine has available, {available}; the most is {} = {}{per}",
        big.what,
        bytes(big.bytes)
    )))
}

/// The sizes the terms are products of, as `u64`.
struct Estimator<'a> {
    s: &'a Scenario,
    n: u64,
    targets: u64,
    moving: u64,
    cells: u64,
    estimators: u64,
    particles: u64,
}

impl<'a> Estimator<'a> {
    fn new(s: &'a Scenario) -> Self {
        let moving = s.targets.iter().filter(|t| !t.model.is_static()).count();
        Self {
            s,
            n: to_u64(s.n_robots()),
            targets: to_u64(s.n_targets()),
            moving: to_u64(moving),
            cells: to_u64(s.grid.cells()),
            estimators: to_u64(s.estimators.len()),
            particles: to_u64(DEFAULT_PARTICLES.get()),
        }
    }

    /// `targets` if there are several (fewer targets is the fix), else
    /// `field` (a coarser grid is).
    fn belief_key(&self) -> Key {
        if self.targets > 1 {
            Key::root().field("targets")
        } else {
            Key::root().field("field")
        }
    }

    fn terms(&self) -> MemoryEstimate {
        let mut terms = Vec::new();
        let robots = Key::root().field("robots");
        let field = Key::root().field("field");
        let pdf_key = Key::root().field("record").field("pdf_steps");
        let (n, cells, t) = (self.n, self.cells, self.targets);
        let peers = n.saturating_sub(1);
        let agent = |bytes: u64, key: &Key, what: String| Term { whose: Whose::Agent, bytes, what, key: key.clone() };
        let orch = |bytes: u64, key: &Key, what: String| Term { whose: Whose::Orchestrator, bytes, what, key: key.clone() };

        terms.push(agent(AGENT_BASE, &robots, "the agent process".into()));
        if peers > 0 {
            terms.push(agent(
                mul(&[peers, AGENT_PER_PEER]),
                &robots,
                format!("{} peers x 96 KiB of transport ports (a subscriber each)", count(peers)),
            ));
        }
        let grids = self.estimators + 1;
        terms.push(agent(
            mul(&[grids, cells, CENTRE]),
            &field,
            format!("{grids} grids x {} cells x 16 bytes (cell centres: the agent's and each estimator's)", count(cells)),
        ));
        for &kind in &self.s.estimators {
            let (belief_bytes, what) = self.beliefs(kind);
            terms.push(agent(belief_bytes, &self.belief_key(), what));
            if let Some((sums, what)) = self.replay_sums(kind) {
                terms.push(agent(sums, &self.belief_key(), what));
            }
        }
        let pf = self.s.estimators.iter().any(|k| matches!(k, EstimatorKind::LifoPf | EstimatorKind::FifoPf));
        // Prediction's two buffers, an update's sum (two arrays), map and
        // new masses.
        let working = mul(&[6, cells, MASS]) + if pf { mul(&[3, self.particles, PARTICLE]) } else { 0 };
        terms.push(agent(
            working,
            &field,
            format!("a filter step's working set: 6 x {} cells x 8 bytes{}", count(cells), if pf { " and 3 particle sets" } else { "" }),
        ));

        let (held, message) = self.pairs();
        if held > 0 {
            terms.push(agent(held, &robots, "the pairs the buffers hold".into()));
            let copies = 1 + 2 * peers;
            terms.push(agent(
                mul(&[copies, message]),
                &robots,
                format!("a step's messages: {} x {} (the one sent, every peer's raw and decoded)", count(copies), bytes(message)),
            ));
        }
        let round = if self.s.estimators.contains(&EstimatorKind::Cbdf) { mul(&[t, cells, MASS]) } else { 0 };
        let largest = message.max(round);
        let samples = self.samples(peers);
        terms.push(agent(
            mul(&[samples, grown(slice(largest))]) + mul(&[peers, largest]),
            &robots,
            format!(
                "shared memory: {} samples x {} of the agent's messages (and the smaller ones replaced), and the {} of each peer's it reads",
                count(samples),
                bytes(slice(largest)),
                bytes(largest)
            ),
        ));

        let pdfs = !self.s.pdf_steps.is_empty();
        let report_pdfs = if pdfs { mul(&[self.estimators, t, cells, MASS]) } else { 0 };
        let report = REPORT_BASE + mul(&[self.estimators, t, ESTIMATE]) + report_pdfs;
        let report_key = if pdfs { &pdf_key } else { &robots };
        let samples = self.samples(1);
        // Reports grow once, to their PDF steps' size: what the outbox
        // replaced then holds the small ones.
        let small = slice(report - report_pdfs);
        let replaced = if small < slice(report) { small } else { 0 };
        terms.push(agent(
            mul(&[2, report]) + mul(&[samples, slice(report) + replaced]),
            report_key,
            if pdfs {
                format!(
                    "a report with {} estimators x {} targets x {} cells x 8 bytes of PDFs, built, encoded and in {samples} samples",
                    self.estimators,
                    count(t),
                    count(cells)
                )
            } else {
                format!("a report, built, encoded and in {samples} samples")
            },
        ));

        terms.push(orch(ORCHESTRATOR_BASE, &robots, "the orchestrator process".into()));
        terms.push(orch(
            mul(&[n, ORCHESTRATOR_PER_AGENT]),
            &robots,
            format!("{} agents x 256 KiB of ports and bookkeeping", count(n)),
        ));
        terms.push(orch(
            mul(&[cells, CENTRE]) + mul(&[2 * t + 3, cells, MASS]),
            &self.belief_key(),
            format!(
                "CF: {} targets x 2 PDFs x {} cells x 8 bytes (the filter's and the recorded copy), 3 more for a step, and the grid",
                count(t),
                count(cells)
            ),
        ));
        if pdfs {
            terms.push(orch(
                mul(&[3, n, report_pdfs]),
                &pdf_key,
                format!(
                    "the reports of a step that records PDFs: {} agents x {} (read in shared memory, raw and decoded)",
                    count(n),
                    bytes(mul(&[3, report_pdfs]))
                ),
            ));
        }
        let links = self.links_per_step();
        let steps = u64::from(self.s.steps);
        terms.push(orch(
            mul(&[steps, LINKS_PER_ROBOT * n + mul(&[LINKS_PER_LINK, links])]),
            &Key::root().field("run").field("steps"),
            format!("the link set of each of {} steps ({} robots, about {} links)", count(steps), count(n), count(links)),
        ));
        MemoryEstimate { agents: n, terms }
    }

    fn samples(&self, subscribers: u64) -> u64 {
        let limits = crate::run_loop::limits(self.s.n_robots(), self.s);
        to_u64(transport::iox::outbox_samples(usize::try_from(subscribers).unwrap_or(usize::MAX), &limits))
    }

    fn pairs(&self) -> (u64, u64) {
        let (n, t) = (self.n, self.targets);
        let steps = u64::from(self.s.steps);
        let pair = PAIR + mul(&[READING, t]);
        let wire = PAIR_WIRE + mul(&[READING_WIRE, t]);
        let (mut held, mut message) = (0u64, 0u64);
        for kind in &self.s.estimators {
            let pairs = match kind {
                EstimatorKind::Lifo | EstimatorKind::LifoPf => n,
                EstimatorKind::Fifo | EstimatorKind::FifoPf => {
                    let fifo = self.s.fifo;
                    let times = if fifo.trimming { TRIMMED_TIMES.min(steps) } else { steps };
                    let times = fifo.window.map_or(times, |w| times.min(u64::from(w)));
                    // The track list: a row per robot, a bit per robot.
                    message = message.saturating_add(mul(&[n, 8 + n.div_ceil(8)]));
                    mul(&[n, times])
                }
                EstimatorKind::Cbdf => 0,
            };
            held = held.saturating_add(mul(&[pairs, pair]));
            message = message.saturating_add(mul(&[pairs, wire]));
        }
        (held, message)
    }

    /// Links up in a step, at most: the topology's possible links, or for
    /// `random_geometric` the pairs whose distance is within the radius if
    /// robots were spread evenly over the field.
    fn links_per_step(&self) -> u64 {
        let n = self.n;
        let all = mul(&[n, n.saturating_sub(1)]);
        match &self.s.network.topology {
            Topology::Complete => all,
            Topology::RandomGeometric { radius } => {
                let g = &self.s.grid;
                let area = (g.x_max - g.x_min) * (g.y_max - g.y_min);
                let fraction = (std::f64::consts::PI * radius * radius / area).clamp(0.0, 1.0);
                // `as` saturates; the fraction is in [0, 1].
                (all as f64 * fraction).ceil() as u64
            }
            other => other.possible_links(self.s.n_robots()).map_or(all, |l| to_u64(l.len())),
        }
    }
}

/// A product that saturates rather than wraps.
fn mul(factors: &[u64]) -> u64 {
    factors.iter().fold(1, |a: u64, &b| a.saturating_mul(b))
}

/// The slice iceoryx2 allocates for `bytes`: a power of two, at least 4 KiB.
fn slice(bytes: u64) -> u64 {
    bytes.max(MIN_SLICE).checked_next_power_of_two().unwrap_or(u64::MAX)
}

/// A publisher's segments for messages of up to `slice`: one that grew to
/// it keeps the smaller ones it replaced a few sends more (less in all).
fn grown(slice: u64) -> u64 {
    slice.saturating_mul(if slice > MIN_SLICE { 2 } else { 1 })
}

fn to_u64(v: usize) -> u64 {
    u64::try_from(v).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests;
