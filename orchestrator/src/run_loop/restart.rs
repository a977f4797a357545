//! Restarting agents: on request (`swarm ctl restart`) and by the
//! scenario's restart policy when a process fails during the run.

use protocol::{encode, AgentId, Step};
use serde_json::json;

use super::{Clock, ClockError};
use crate::supervise::{RestartPolicy, SupervisorRequest};

impl Clock<'_, '_> {
    /// Asks the supervisor for a new process for `agent` that joins at
    /// `first_step`.
    pub(super) fn request_restart(&mut self, agent: AgentId, first_step: Step) {
        // Free the dead process's ports before its successor opens the
        // same services.
        let _ = self.bus.cleanup_dead();
        let mut spec = self.scenario.agent_spec(self.swarm, agent, self.limits);
        spec.first_step = first_step.max(1);
        // A planned robot resumes from where it stopped.
        if let Some(m) = spec.mission.as_mut() {
            m.kinematics.start = self.world.robot_pose(usize::from(agent), spec.first_step);
        }
        spec.previous_last_step = self.roster.last_reported(agent);
        self.roster.set_restarting(agent, true);
        let _ = self.supervisor.send(SupervisorRequest::Restart { agent, spec: encode(&spec) });
    }

    /// `agent`'s process ended while the run goes on: under `on-failure`,
    /// a failure (non-zero code or a signal, not a requested kill) gets a
    /// new process, up to the limit; each attempt and a give-up are
    /// recorded.
    pub(super) fn after_exit(&mut self, agent: AgentId, code: Option<i32>) -> Result<(), ClockError> {
        let i = usize::from(agent);
        let requested = self.roster.take_kill_request(agent);
        let RestartPolicy::OnFailure { limit } = self.scenario.supervision.restart else { return Ok(()) };
        let failed = code != Some(0);
        if requested || !failed || self.stop || self.step >= self.scenario.steps {
            return Ok(());
        }
        let Some(attempts) = self.roster.restarts.get_mut(i) else { return Ok(()) };
        if *attempts >= limit {
            self.record.event(self.step, "restart_gave_up", json!({ "agent": agent, "restarts": *attempts, "limit": limit }))?;
            return Ok(());
        }
        *attempts += 1;
        let attempt = *attempts;
        let first_step = self.step + 1;
        self.record.event(
            self.step,
            "restart_attempt",
            json!({ "agent": agent, "attempt": attempt, "limit": limit, "first_step": first_step }),
        )?;
        // Asked for between steps: freeing the dead ports takes time that
        // the step in progress must not lose waiting for its reports.
        self.roster.pending_restarts.push(agent);
        Ok(())
    }

    /// Asks for the restarts decided during the last step; they join at `k`.
    pub(super) fn start_pending_restarts(&mut self, k: Step) {
        for agent in std::mem::take(&mut self.roster.pending_restarts) {
            self.request_restart(agent, k);
        }
    }
}
