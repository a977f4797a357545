//! Checks that a decoded message makes sense for this swarm. A message that
//! fails here is dropped and counted; it never reaches a filter.

use crate::agent_to_agent::{AgentMessage, Pair, Payload, TrackRow};
use crate::agent_to_orchestrator::{Report, Upward};
use crate::orchestrator_to_agent::{Command, Tick};
use crate::planning::PlanReport;
use crate::{Header, Step, SwarmId};

/// What a receiver knows about its swarm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    pub swarm: SwarmId,
    pub n_agents: usize,
    pub n_targets: usize,
    /// Cells of the grid: the length every PDF must have.
    pub cells: usize,
    /// The last step of the run; nothing may claim a later one.
    pub last_step: Step,
}

/// Why a well-formed message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Invalid {
    #[error("message of swarm {0}, not ours")]
    ForeignSwarm(SwarmId),
    #[error("sender {found} on a service owned by {owner}")]
    WrongSender { owner: u16, found: u16 },
    #[error("step {0} outside the run")]
    StepOutOfRange(Step),
    #[error("agent id {0} out of range")]
    AgentOutOfRange(u16),
    #[error("target id {0} out of range")]
    TargetOutOfRange(u16),
    #[error("non-finite number in {0}")]
    NonFinite(&'static str),
    #[error("{what}: {found} entries, at most {max}")]
    TooMany { what: &'static str, found: usize, max: usize },
    #[error("PDF of {found} cells, the grid has {expected}")]
    PdfSize { found: usize, expected: usize },
    #[error("track list of {rows} rows in a swarm of {expected}")]
    TrackList { rows: usize, expected: usize },
    #[error("track-list row with a bitmap of the wrong size or a time from the future")]
    TrackRow,
    #[error("consensus round {0} out of range")]
    Round(u32),
    #[error("pair of step {pair} in a message of step {message}")]
    PairFromFuture { pair: Step, message: Step },
}

/// Most consensus rounds a step may have.
pub const MAX_ROUNDS: u32 = 1000;

/// Checks the header against the service it arrived on.
pub fn check_header(h: &Header, ctx: &Context, owner: u16) -> Result<(), Invalid> {
    if h.swarm != ctx.swarm {
        return Err(Invalid::ForeignSwarm(h.swarm));
    }
    if h.sender != owner {
        return Err(Invalid::WrongSender { owner, found: h.sender });
    }
    if h.step > ctx.last_step {
        return Err(Invalid::StepOutOfRange(h.step));
    }
    Ok(())
}

fn at_most(what: &'static str, found: usize, max: usize) -> Result<(), Invalid> {
    if found > max {
        return Err(Invalid::TooMany { what, found, max });
    }
    Ok(())
}

fn finite(what: &'static str, ok: bool) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err(Invalid::NonFinite(what))
    }
}

fn check_pair(p: &Pair, ctx: &Context, message_step: Step) -> Result<(), Invalid> {
    if usize::from(p.agent) >= ctx.n_agents {
        return Err(Invalid::AgentOutOfRange(p.agent));
    }
    if p.step == 0 || p.step > message_step {
        return Err(Invalid::PairFromFuture { pair: p.step, message: message_step });
    }
    finite("pair pose", p.pose.is_finite())?;
    at_most("readings in a pair", p.readings.len(), ctx.n_targets)?;
    for r in &p.readings {
        if usize::from(r.target) >= ctx.n_targets {
            return Err(Invalid::TargetOutOfRange(r.target));
        }
        finite("reading", r.reading.is_finite())?;
    }
    Ok(())
}

/// A message that passes [`check_header`] and this is safe to fuse.
pub fn check_agent_message(m: &AgentMessage, ctx: &Context, owner: u16) -> Result<(), Invalid> {
    check_header(&m.header, ctx, owner)?;
    at_most("payloads", m.payloads.len(), crate::model::EstimatorKind::ALL.len())?;
    for payload in &m.payloads {
        // The particle-filter payloads carry the same buffers as their grid
        // twins and are held to the same bounds.
        match payload {
            Payload::Lifo(pairs) | Payload::LifoPf(pairs) => {
                at_most("LIFO pairs", pairs.len(), ctx.n_agents)?;
            }
            Payload::Fifo { pairs, track_list } | Payload::FifoPf { pairs, track_list } => {
                // At most one pair per robot and step: anything more is not a
                // buffer but a flood.
                at_most("FIFO pairs", pairs.len(), ctx.n_agents * m.header.step as usize)?;
                if track_list.len() != ctx.n_agents {
                    return Err(Invalid::TrackList { rows: track_list.len(), expected: ctx.n_agents });
                }
                let bitmap = TrackRow::bitmap_len(ctx.n_agents);
                if track_list.iter().any(|r| r.has.len() != bitmap || r.time > m.header.step + 1) {
                    return Err(Invalid::TrackRow);
                }
            }
            Payload::Cbdf { round, pdfs } => {
                if *round == 0 || *round > MAX_ROUNDS {
                    return Err(Invalid::Round(*round));
                }
                if pdfs.len() != ctx.n_targets {
                    return Err(Invalid::TooMany { what: "PDFs", found: pdfs.len(), max: ctx.n_targets });
                }
                for pdf in pdfs {
                    if pdf.len() != ctx.cells {
                        return Err(Invalid::PdfSize { found: pdf.len(), expected: ctx.cells });
                    }
                    finite("pdf", pdf.iter().all(|p| p.is_finite() && *p >= 0.0))?;
                }
            }
        }
        for p in payload.pairs() {
            check_pair(p, ctx, m.header.step)?;
        }
    }
    // One hop: a robot sends only its own readings of the step.
    at_most("person pairs", m.people.len(), MAX_PEOPLE)?;
    for p in &m.people {
        if p.agent != m.header.sender {
            return Err(Invalid::WrongSender { owner: m.header.sender, found: p.agent });
        }
        if p.step != m.header.step {
            return Err(Invalid::PairFromFuture { pair: p.step, message: m.header.step });
        }
        at_most("person samples", p.samples.len(), MAX_PERSON_SAMPLES)?;
        finite("person readings", p.samples.iter().flatten().all(|v| v.is_finite()))?;
    }
    Ok(())
}

pub fn check_tick(t: &Tick, ctx: &Context) -> Result<(), Invalid> {
    check_header(&t.header, ctx, Header::ORCHESTRATOR)?;
    finite("pose", t.pose.is_finite())?;
    at_most("targets", t.truth.len(), ctx.n_targets)?;
    finite("truth", t.truth.iter().all(|v| v.is_finite()))?;
    at_most("obstacles", t.obstacles.len(), MAX_OBSTACLES)?;
    finite("obstacles", t.obstacles.iter().all(|v| v.is_finite()))?;
    at_most("people", t.people.len(), MAX_PEOPLE)?;
    for samples in &t.people {
        at_most("person samples", samples.len(), MAX_PERSON_SAMPLES)?;
        finite("people", samples.iter().all(|v| v.is_finite()))?;
    }
    for &a in t.links_in.iter().chain(&t.links_out).chain(t.gone.iter().map(|g| &g.agent)) {
        if usize::from(a) >= ctx.n_agents {
            return Err(Invalid::AgentOutOfRange(a));
        }
    }
    if let Some(g) = t.gone.iter().find(|g| g.last_step >= t.header.step) {
        return Err(Invalid::StepOutOfRange(g.last_step));
    }
    if let Some(w) = &t.teamwork {
        at_most("tasks", w.done.len(), crate::teamwork::MAX_TASKS)?;
        finite("teamwork", w.person.is_finite() && w.robot.is_finite())?;
    }
    Ok(())
}

pub fn check_command(c: &Command, ctx: &Context) -> Result<(), Invalid> {
    match c {
        Command::Tick(t) => check_tick(t, ctx),
        Command::Shutdown(h) => check_header(h, ctx, Header::ORCHESTRATOR),
    }
}

fn check_report(r: &Report, ctx: &Context, owner: u16) -> Result<(), Invalid> {
    check_header(&r.header, ctx, owner)?;
    finite("pose", r.pose.is_finite())?;
    at_most("readings", r.readings.len(), ctx.n_targets)?;
    for reading in &r.readings {
        if usize::from(reading.target) >= ctx.n_targets {
            return Err(Invalid::TargetOutOfRange(reading.target));
        }
        finite("reading", reading.reading.is_finite())?;
    }
    at_most(
        "estimates",
        r.estimates.len(),
        ctx.n_targets * crate::model::EstimatorKind::ALL.len(),
    )?;
    for e in &r.estimates {
        if usize::from(e.target) >= ctx.n_targets {
            return Err(Invalid::TargetOutOfRange(e.target));
        }
        let numbers_ok = e.map.is_finite()
            && e.mean.is_finite()
            && e.cov.iter().all(|c| c.is_finite())
            && e.entropy.is_finite()
            && e.true_cell_mass.is_finite();
        finite("estimate", numbers_ok)?;
        if let Some(pdf) = &e.pdf {
            if pdf.len() != ctx.cells {
                return Err(Invalid::PdfSize { found: pdf.len(), expected: ctx.cells });
            }
            finite("pdf", pdf.iter().all(|p| p.is_finite()))?;
        }
    }
    if let Some(plan) = &r.plan {
        check_plan(plan)?;
    }
    at_most("people", r.people.len(), MAX_PEOPLE)?;
    for p in &r.people {
        at_most("person readings", p.readings.len(), MAX_PERSON_SAMPLES)?;
        at_most("person estimates", p.estimates.len(), crate::people::PersonEstimator::ALL.len())?;
        let ok = p.readings.iter().all(|v| v.is_finite())
            && p.estimates.iter().all(|e| {
                e.state.iter().all(|v| v.is_finite()) && e.turn_probability.is_finite() && e.predicted.len() <= MAX_HORIZON
                    && e.predicted.iter().all(|v| v.is_finite())
            });
        finite("person", ok)?;
    }
    if let Some(w) = &r.teamwork {
        at_most("belief", w.belief.len(), crate::teamwork::MAX_TASKS)?;
        if let Some(c) = &w.change {
            at_most("plan", c.person.len().max(c.robot.len()), crate::teamwork::MAX_TASKS)?;
        }
        finite("teamwork", w.is_finite())?;
    }
    Ok(())
}

/// Most people a tick or report may carry.
pub const MAX_PEOPLE: usize = 64;
/// Most sensor samples of one person in one step.
pub const MAX_PERSON_SAMPLES: usize = 1000;

/// Most obstacles a tick may carry.
pub const MAX_OBSTACLES: usize = 1024;
/// Longest planning horizon.
pub const MAX_HORIZON: usize = 64;

fn check_plan(p: &PlanReport) -> Result<(), Invalid> {
    at_most("planned", p.planned.len(), MAX_HORIZON)?;
    let kalman_ok = p.kalman.is_none_or(|k| k.mean.is_finite() && k.cov.iter().all(|c| c.is_finite()));
    let numbers_ok = p.next.is_finite()
        && p.speed.is_finite()
        && p.input.iter().all(|u| u.is_finite())
        && p.planned.iter().all(|v| v.is_finite())
        && !p.objective.is_nan()
        && p.pnd.is_none_or(f64::is_finite)
        && kalman_ok;
    finite("plan", numbers_ok)
}

pub fn check_upward(u: &Upward, ctx: &Context, owner: u16) -> Result<(), Invalid> {
    match u {
        Upward::Ready { header, .. } => check_header(header, ctx, owner),
        Upward::Report(r) => check_report(r, ctx, owner),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent_to_orchestrator::{Estimate, Inbox};
    use crate::model::EstimatorKind;
    use crate::sensor::Reading;
    use crate::{Pose, Vec2};

    const SWARM: SwarmId = SwarmId(9);

    fn ctx() -> Context {
        Context { swarm: SWARM, n_agents: 3, n_targets: 2, cells: 4, last_step: 50 }
    }

    fn header(sender: u16, step: Step) -> Header {
        Header { swarm: SWARM, sender, step }
    }

    fn pair(agent: u16, step: Step) -> Pair {
        Pair { agent, step, pose: Pose::default(), readings: vec![] }
    }

    fn fifo(step: Step, rows: usize, bitmap: usize) -> AgentMessage {
        AgentMessage {
            header: header(1, step),
            payloads: vec![Payload::Fifo {
                pairs: vec![pair(0, 1)],
                track_list: vec![TrackRow { time: 1, has: vec![0; bitmap] }; rows],
            }],
            people: vec![],
        }
    }

    #[test]
    fn person_pairs_are_the_senders_own_of_the_step() {
        use crate::people::PersonPair;
        use crate::Vec2;
        let msg = |agent: u16, step: Step, z: f64| AgentMessage {
            header: header(1, 3),
            payloads: vec![],
            people: vec![PersonPair { agent, step, person: 0, samples: vec![Some(Vec2::new(z, 1.0)), None] }],
        };
        assert_eq!(check_agent_message(&msg(1, 3, 2.0), &ctx(), 1), Ok(()));
        // A relayed pair (another robot's) or one of another step is refused.
        assert_eq!(check_agent_message(&msg(2, 3, 2.0), &ctx(), 1), Err(Invalid::WrongSender { owner: 1, found: 2 }));
        assert_eq!(check_agent_message(&msg(1, 2, 2.0), &ctx(), 1), Err(Invalid::PairFromFuture { pair: 2, message: 3 }));
        assert_eq!(check_agent_message(&msg(1, 3, f64::NAN), &ctx(), 1), Err(Invalid::NonFinite("person readings")));
    }

    #[test]
    fn headers_are_checked_against_swarm_owner_and_run_length() {
        assert_eq!(check_header(&header(1, 3), &ctx(), 1), Ok(()));
        let foreign = Header { swarm: SwarmId(8), ..header(1, 3) };
        assert_eq!(check_header(&foreign, &ctx(), 1), Err(Invalid::ForeignSwarm(SwarmId(8))));
        assert_eq!(check_header(&header(2, 3), &ctx(), 1), Err(Invalid::WrongSender { owner: 1, found: 2 }));
        assert_eq!(check_header(&header(1, 51), &ctx(), 1), Err(Invalid::StepOutOfRange(51)));
    }

    #[test]
    fn pairs_must_name_real_robots_and_targets_and_be_finite() {
        let msg = |p: Pair| AgentMessage { header: header(1, 3), payloads: vec![Payload::Lifo(vec![p])], people: vec![] };
        assert_eq!(check_agent_message(&msg(pair(2, 3)), &ctx(), 1), Ok(()));
        assert_eq!(check_agent_message(&msg(pair(3, 3)), &ctx(), 1), Err(Invalid::AgentOutOfRange(3)));
        assert!(matches!(check_agent_message(&msg(pair(0, 4)), &ctx(), 1), Err(Invalid::PairFromFuture { .. })));
        let mut p = pair(0, 2);
        p.readings = vec![crate::agent_to_agent::TargetReading { target: 2, reading: Reading::Miss }];
        assert_eq!(check_agent_message(&msg(p.clone()), &ctx(), 1), Err(Invalid::TargetOutOfRange(2)));
        p.readings[0] = crate::agent_to_agent::TargetReading { target: 1, reading: Reading::Scalar(f64::INFINITY) };
        assert_eq!(check_agent_message(&msg(p), &ctx(), 1), Err(Invalid::NonFinite("reading")));
        let flood = AgentMessage { header: header(1, 3), payloads: vec![Payload::Lifo(vec![pair(0, 1); 4])], people: vec![] };
        assert!(matches!(check_agent_message(&flood, &ctx(), 1), Err(Invalid::TooMany { .. })));
    }

    #[test]
    fn track_lists_have_one_row_per_robot_and_a_bitmap_of_the_swarm() {
        assert_eq!(check_agent_message(&fifo(3, 3, 1), &ctx(), 1), Ok(()));
        assert_eq!(check_agent_message(&fifo(3, 2, 1), &ctx(), 1), Err(Invalid::TrackList { rows: 2, expected: 3 }));
        assert_eq!(check_agent_message(&fifo(3, 3, 2), &ctx(), 1), Err(Invalid::TrackRow));
    }

    #[test]
    fn particle_payloads_are_held_to_their_twins_bounds() {
        let lifo_pf = |pairs: Vec<Pair>| AgentMessage { header: header(1, 3), payloads: vec![Payload::LifoPf(pairs)], people: vec![] };
        assert_eq!(check_agent_message(&lifo_pf(vec![pair(2, 3)]), &ctx(), 1), Ok(()));
        assert!(matches!(check_agent_message(&lifo_pf(vec![pair(0, 1); 4]), &ctx(), 1), Err(Invalid::TooMany { .. })));
        assert_eq!(check_agent_message(&lifo_pf(vec![pair(3, 3)]), &ctx(), 1), Err(Invalid::AgentOutOfRange(3)));
        let fifo_pf = |rows: usize, bitmap: usize| {
            let mut m = fifo(3, rows, bitmap);
            let Payload::Fifo { pairs, track_list } = m.payloads.remove(0) else { unreachable!() };
            m.payloads.push(Payload::FifoPf { pairs, track_list });
            m
        };
        assert_eq!(check_agent_message(&fifo_pf(3, 1), &ctx(), 1), Ok(()));
        assert_eq!(check_agent_message(&fifo_pf(2, 1), &ctx(), 1), Err(Invalid::TrackList { rows: 2, expected: 3 }));
        assert_eq!(check_agent_message(&fifo_pf(3, 2), &ctx(), 1), Err(Invalid::TrackRow));
    }

    #[test]
    fn reports_carry_pdfs_of_the_grid_and_finite_numbers() {
        let estimate = |pdf: Option<Vec<f64>>, entropy: f64| Estimate {
            estimator: EstimatorKind::Lifo,
            target: 0,
            map: Vec2::default(),
            mean: Vec2::default(),
            cov: [1.0, 0.0, 0.0, 1.0],
            entropy,
            true_cell_mass: 0.1,
            diverged: false,
            cb_pairs: 0,
            cb_bytes: 0,
            stored_lag: 0,
            lost_pairs: 0,
            sent_bytes: 0,
            recv_bytes: 0,
            pdf,
        };
        let up = |e: Estimate| {
            Upward::Report(Report { header: header(0, 1), pose: Pose::default(), readings: vec![], estimates: vec![e], inbox: Inbox::default(), plan: None, people: vec![], teamwork: None })
        };
        assert_eq!(check_upward(&up(estimate(Some(vec![0.25; 4]), 1.0)), &ctx(), 0), Ok(()));
        assert_eq!(
            check_upward(&up(estimate(Some(vec![0.5; 2]), 1.0)), &ctx(), 0),
            Err(Invalid::PdfSize { found: 2, expected: 4 })
        );
        assert_eq!(check_upward(&up(estimate(None, f64::NAN)), &ctx(), 0), Err(Invalid::NonFinite("estimate")));
        assert_eq!(
            check_upward(&up(estimate(None, 1.0)), &ctx(), 1),
            Err(Invalid::WrongSender { owner: 1, found: 0 })
        );
    }
}
