//! Live and scheduled actions. Link actions change the link control, which
//! takes effect when the next step's links are computed; process actions
//! go to the supervisor at once. A refused action changes nothing.

use protocol::control::{Action, ControlReply, Status};
use serde_json::{json, Value};

use super::roster::{id, Liveness};
use super::{Clock, ClockError};
use crate::supervise::SupervisorRequest;

impl Clock<'_, '_> {
    /// Answers one `swarm ctl` request.
    pub(super) fn control(&mut self, action: Action) -> Result<ControlReply, ClockError> {
        if action == Action::Status {
            return Ok(ControlReply::Status(self.status()));
        }
        let effective_step = self.step + 1;
        Ok(match self.act(&action, "ctl", effective_step)? {
            Ok(()) => ControlReply::Accepted { effective_step },
            Err(reason) => {
                self.record.event(self.step, "control_refused", json!({ "action": action.name(), "reason": reason }))?;
                ControlReply::Refused { reason }
            }
        })
    }

    /// Applies scheduled actions due at step `k` (before its links).
    pub(super) fn apply_scheduled(&mut self, k: protocol::Step) -> Result<(), ClockError> {
        while self.pending.scheduled.front().is_some_and(|a| a.at <= k) {
            let Some(scheduled) = self.pending.scheduled.pop_front() else { break };
            if let Err(reason) = self.act(&scheduled.action, "schedule", k)? {
                self.record.event(k, "control_refused", json!({ "action": scheduled.action.name(), "reason": reason }))?;
            }
        }
        Ok(())
    }

    fn event(action: &Action, source: &str, effective_step: protocol::Step) -> Value {
        json!({
            "action": action.name(),
            "detail": serde_json::to_value(action).unwrap_or(Value::Null),
            "source": source,
            "effective_step": effective_step,
        })
    }

    /// Carries out `action`, or says why not. Link actions are recorded at
    /// the step they take effect; process actions at once.
    fn act(&mut self, action: &Action, source: &str, effective_step: protocol::Step) -> Result<Result<(), String>, ClockError> {
        let n = self.roster.len();
        let agent_state = |agent: u16| self.roster.get(agent);
        let outcome = match action {
            Action::Status => Ok(()),
            Action::Pause => {
                self.pacer.paused = true;
                Ok(())
            }
            Action::Resume => {
                self.pacer.paused = false;
                Ok(())
            }
            Action::Kill { agent } => match agent_state(*agent) {
                None => Err(format!("there is no agent {agent} (agents are 0..{})", n.saturating_sub(1))),
                Some(Liveness::Gone) => Err(format!("agent {agent} is not running")),
                Some(_) => {
                    self.roster.request_kill(*agent);
                    let _ = self.supervisor.send(SupervisorRequest::Kill { agent: *agent });
                    Ok(())
                }
            },
            Action::Restart { agent } => match agent_state(*agent) {
                None => Err(format!("there is no agent {agent} (agents are 0..{})", n.saturating_sub(1))),
                Some(Liveness::Gone) => {
                    self.request_restart(*agent, effective_step);
                    Ok(())
                }
                Some(_) => Err(format!("agent {agent} is still running; kill it first")),
            },
            link_action => self.links.apply(link_action, n).map_err(|e| e.to_string()),
        };
        if outcome.is_ok() {
            let event = Self::event(action, source, effective_step);
            let is_link = !matches!(action, Action::Kill { .. } | Action::Restart { .. } | Action::Pause | Action::Resume);
            if is_link && effective_step > self.step {
                self.pending.taking_effect.push(event);
            } else {
                self.record.event(self.step, "control", event)?;
            }
        }
        Ok(outcome)
    }

    fn status(&self) -> Status {
        Status {
            step: self.step,
            steps: self.scenario.steps,
            paused: self.pacer.paused,
            live: self.roster.live().into_iter().map(id).collect(),
            links_up: self.current.edges(),
        }
    }
}
