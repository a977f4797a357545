//! The three parts of a step: its links, the exchange with the agents, and
//! its end: the centralised filter, the planned robots' moves, and the
//! observers.

use std::collections::BTreeMap;

use protocol::agent_to_orchestrator::Report;
use protocol::orchestrator_to_agent::{Command, Tick};
use protocol::{encode, AgentId, Header, Step};
use serde_json::json;
use tracing::info_span;

use super::observe::StepView;
use super::roster::id;
use super::{Clock, ClockError};
use crate::links::LinkSet;
use crate::world::WorldState;

impl Clock<'_, '_> {
    /// Applies what takes effect at `k` and computes the links of step `k`.
    pub(super) fn begin_step(&mut self, k: Step) -> Result<LinkSet, ClockError> {
        self.apply_due(k)?;
        self.prepare_tasks(k)?;
        for event in std::mem::take(&mut self.pending.taking_effect) {
            self.record.event(k, "control", event)?;
        }
        let state = self.world.state(k);
        let base = self.scenario.network.links_at(k, &state.robots);
        let links = self.links.effective(&base, k);
        self.current = links.clone();
        Ok(links)
    }

    fn tick(&self, i: usize, k: Step, previous: &LinkSet, links: &LinkSet, state: &WorldState) -> Tick {
        let me = id(i);
        Tick {
            header: Header { swarm: self.swarm, sender: Header::ORCHESTRATOR, step: k },
            pose: state.robots[i],
            truth: state.targets.clone(),
            links_in: previous.in_neighbours(me),
            links_out: links.out_neighbours(me),
            links_in_now: links.in_neighbours(me).into_iter().filter(|&j| self.roster.is_live(usize::from(j))).collect(),
            want_pdf: self.all_pdfs || self.scenario.wants_pdf(k),
            obstacles: state.obstacles.clone(),
            gone: self.roster.gone(),
            people: state.people.clone(),
            teamwork: self.tasks.as_ref().map(|t| Box::new(t.tick())),
        }
    }

    /// Ticks every live agent and collects their reports.
    pub(super) fn exchange(&mut self, k: Step, previous: &LinkSet, links: &LinkSet) -> Result<BTreeMap<AgentId, Report>, ClockError> {
        let _span = info_span!("step", k).entered();
        let state = self.world.state(k);
        let live = self.roster.live();
        for &i in &live {
            let tick = self.tick(i, k, previous, links, &state);
            if let Err(e) = self.bus.command(id(i), &encode(&Command::Tick(tick))) {
                self.record.event(k, "tick_failed", json!({ "agent": i, "reason": e.to_string() }))?;
            }
        }
        self.collect(k, &live)
    }

    /// The end of step `k`: CF, the observers, then the planned robots'
    /// moves for step `k + 1`.
    pub(super) fn finish_step(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>, links: &LinkSet) -> Result<(), ClockError> {
        let state = self.world.state(k);
        let baseline = self.cf.step(k, reports, &state);
        let planned = self.planned(reports, &state);
        let tasks = self.live_tasks(reports);
        let view = StepView { k, state: &state, links, reports, baseline: &baseline, planned: &planned, tasks: tasks.as_ref() };
        for observer in &mut self.observers {
            observer.step(&view, &mut self.record)?;
        }
        self.apply_moves(k, &planned, &state)?;
        self.advance_tasks(k, reports)?;
        self.record.flush_step()?;
        Ok(())
    }
}
