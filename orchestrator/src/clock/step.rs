//! The three parts of a step: its links and truth, the exchange with the
//! agents, and what is recorded and scored.

use std::collections::BTreeMap;

use protocol::agent_to_orchestrator::Report;
use protocol::orchestrator_to_agent::{Command, Tick};
use protocol::{encode, AgentId, Header, Step};
use serde_json::json;
use tracing::info_span;

use super::{Clock, ClockError};
use crate::links::LinkSet;
use record::{EstimateRow, CF, CF_AGENT};
use crate::world::WorldState;

impl Clock<'_> {
    /// Applies what takes effect at `k`, computes and records the truth and
    /// the links of step `k`.
    pub(super) fn begin_step(&mut self, k: Step) -> Result<LinkSet, ClockError> {
        self.apply_scheduled(k)?;
        for event in std::mem::take(&mut self.taking_effect) {
            self.record.event(k, "control", event)?;
        }
        let state = self.world.state(k);
        let base = self.scenario.network.links_at(k, &state.robots);
        let links = self.links.effective(&base, k);
        for (t, p) in state.targets.iter().enumerate() {
            self.record.truth(k, t, *p)?;
        }
        for (i, p) in state.robots.iter().enumerate() {
            self.record.robot(k, i, *p)?;
        }
        for (from, to) in links.edges() {
            self.record.link(k, from, to)?;
        }
        self.record_obstacles(k, &state)?;
        self.current = links.clone();
        Ok(links)
    }

    fn tick(&self, i: usize, k: Step, previous: &LinkSet, links: &LinkSet, state: &WorldState) -> Tick {
        let id = Self::id(i);
        Tick {
            header: Header { swarm: self.swarm, sender: Header::ORCHESTRATOR, step: k },
            pose: state.robots[i],
            truth: state.targets.clone(),
            links_in: previous.in_neighbours(id),
            links_out: links.out_neighbours(id),
            links_in_now: links
                .in_neighbours(id)
                .into_iter()
                .filter(|&j| self.agents.get(usize::from(j)) == Some(&super::Liveness::Live))
                .collect(),
            want_pdf: self.scenario.wants_pdf(k),
            obstacles: state.obstacles.clone(),
        }
    }

    /// Ticks every live agent and collects their reports.
    pub(super) fn exchange(&mut self, k: Step, previous: &LinkSet, links: &LinkSet) -> Result<BTreeMap<AgentId, Report>, ClockError> {
        let _span = info_span!("step", k).entered();
        let state = self.world.state(k);
        let live = self.live();
        for &i in &live {
            let tick = self.tick(i, k, previous, links, &state);
            if let Err(e) = self.bus.command(Self::id(i), &encode(&Command::Tick(tick))) {
                self.record.event(k, "tick_failed", json!({ "agent": i, "reason": e.to_string() }))?;
            }
        }
        self.collect(k, &live)
    }

    /// CF, the record and the score of step `k`.
    pub(super) fn finish_step(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, links: &LinkSet) -> Result<(), ClockError> {
        let state = self.world.state(k);
        let grid = self.scenario.grid;
        let cf = self.cf.step(k, reports, &state);
        for e in &cf {
            let truth = state.targets[usize::from(e.target)];
            self.record.estimate(&EstimateRow::new(k, CF_AGENT, CF, e, truth))?;
            if let Some(pdf) = &e.pdf {
                self.record.pdf(CF, CF_AGENT, e.target, k, &grid, pdf)?;
            }
        }
        self.score.cf(k, &cf, &state);
        for (agent, report) in reports {
            for r in &report.readings {
                self.record.measurement(k, *agent, r.target, &r.reading)?;
            }
            for e in &report.estimates {
                let truth = state.targets[usize::from(e.target)];
                let name = e.estimator.name();
                self.record.estimate(&EstimateRow::new(k, i64::from(*agent), name, e, truth))?;
                if let Some(pdf) = &e.pdf {
                    self.record.pdf(name, i64::from(*agent), e.target, k, &grid, pdf)?;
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
        self.score.step(k, reports, &state, links);
        self.apply_plans(k, reports, &state)?;
        self.record.flush_step()?;
        self.progress.inc(1);
        Ok(())
    }
}
