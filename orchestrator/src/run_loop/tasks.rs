//! The loop's side of a task run (issue 16): the person picks a task
//! before the tick, and after the reports the robot's move, the person's
//! step and what is done ([`TaskWorld`]).

use std::collections::BTreeMap;

use protocol::agent_to_orchestrator::Report;
use protocol::{AgentId, Step};

use super::{Clock, ClockError};
use crate::world::tasks::TaskWorld;

impl Clock<'_, '_> {
    pub(super) fn prepare_tasks(&mut self, k: Step) -> Result<(), ClockError> {
        if let Some(t) = self.tasks.as_mut() {
            t.prepare(k)?;
        }
        Ok(())
    }

    /// The task run as the live page draws it (only when it is served).
    pub(super) fn live_tasks(&self, reports: &BTreeMap<AgentId, Report>) -> Option<serde_json::Value> {
        let t = self.tasks.as_ref().filter(|_| self.all_pdfs)?;
        Some(t.live_json(reports.get(&0).and_then(|r| r.teamwork.as_deref())))
    }

    /// Step `k`'s end for a task run; the robot (agent 0) is driven where
    /// its accepted move took it.
    pub(super) fn advance_tasks(&mut self, k: Step, reports: &BTreeMap<AgentId, Report>) -> Result<(), ClockError> {
        let Some(t) = self.tasks.as_mut() else { return Ok(()) };
        let report = reports.get(&0).and_then(|r| r.teamwork.as_deref());
        let pose = t.advance(k, report, &mut self.record)?;
        self.world.drive(0, pose);
        Ok(())
    }
}

/// The task world of `scenario`, its files in the record's folder.
pub(super) fn task_world(
    scenario: &crate::scenario::Scenario,
    record: &record::Record,
    web: Option<crate::world::web_person::WebPerson>,
) -> Result<Option<TaskWorld>, ClockError> {
    Ok(scenario.tasks.as_ref().map(|t| TaskWorld::new(t, scenario.seed, record.dir(), web)).transpose()?)
}
