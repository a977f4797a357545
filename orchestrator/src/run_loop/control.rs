//! Live and scheduled actions. Every action except pause and resume takes
//! effect at a step boundary: a `swarm ctl` command at the start of the
//! next step, a scheduled one at the start of its step. Link actions change
//! the link control, which shapes that step's links; kills and restarts
//! are carried out before that step's ticks, and under the lockstep clock
//! the loop waits until the process has died or is ready, so the record
//! says exactly when they happened. A refused action changes nothing.

use std::time::{Duration, Instant};

use protocol::control::{Action, ControlReply, Status};
use protocol::{AgentId, Step};
use serde_json::{json, Value};

use super::roster::{id, Liveness};
use super::{startup_timeout, Clock, ClockError, INPUT_SLICE};
use crate::links::control::check_exists;
use crate::supervise::SupervisorRequest;
use protocol::orchestrator_to_agent::ClockMode;

/// How long the lockstep clock waits for a killed process to be reaped.
const KILL_WAIT: Duration = Duration::from_secs(10);

/// A kill or restart waiting for its step.
#[derive(Debug, Clone)]
pub(super) struct ProcessAction {
    pub action: Action,
    pub source: &'static str,
    pub at: Step,
}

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

    /// Applies what takes effect at step `k`, before its links and ticks:
    /// the scheduled actions due, then the kills and restarts in the order
    /// they were accepted.
    pub(super) fn apply_due(&mut self, k: Step) -> Result<(), ClockError> {
        while self.pending.scheduled.front().is_some_and(|a| a.at <= k) {
            let Some(scheduled) = self.pending.scheduled.pop_front() else { break };
            if let Err(reason) = self.act(&scheduled.action, "schedule", k)? {
                self.record.event(k, "control_refused", json!({ "action": scheduled.action.name(), "reason": reason }))?;
            }
        }
        let (due, later): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pending.process).into_iter().partition(|p| p.at <= k);
        self.pending.process = later;
        for p in due {
            self.record.event(k, "control", Self::event(&p.action, p.source, k))?;
            match p.action {
                Action::Kill { agent } => {
                    self.roster.request_kill(agent);
                    let _ = self.supervisor.send(SupervisorRequest::Kill { agent });
                    self.await_exit(agent)?;
                }
                Action::Restart { agent } => self.request_restart(agent, k),
                _ => {}
            }
        }
        self.await_restarts()
    }

    /// Under lockstep, waits until `agent`'s process has been reaped, so it
    /// makes no step it was killed before.
    fn await_exit(&mut self, agent: AgentId) -> Result<(), ClockError> {
        if self.scenario.clock != ClockMode::Lockstep {
            return Ok(());
        }
        let deadline = Instant::now() + KILL_WAIT;
        while self.roster.get(agent) != Some(Liveness::Gone) && Instant::now() < deadline && !self.stop {
            self.wait_input(INPUT_SLICE)?;
        }
        Ok(())
    }

    /// Under lockstep, waits until every restarted process is ready (or
    /// failed), so it joins at exactly the step it was restarted for.
    pub(super) fn await_restarts(&mut self) -> Result<(), ClockError> {
        if self.scenario.clock != ClockMode::Lockstep {
            return Ok(());
        }
        let deadline = Instant::now() + startup_timeout(1);
        while self.roster.any_restarting() && Instant::now() < deadline && !self.stop {
            self.take_reports(deadline, &mut Default::default())?;
            self.drain_inputs()?;
        }
        Ok(())
    }

    fn event(action: &Action, source: &str, effective_step: Step) -> Value {
        json!({
            "action": action.name(),
            "detail": serde_json::to_value(action).unwrap_or(Value::Null),
            "source": source,
            "effective_step": effective_step,
        })
    }

    /// Whether `agent` will run at the next step boundary, after the kills
    /// and restarts already accepted for it.
    fn projected(&self, agent: AgentId) -> Option<(Liveness, bool)> {
        let mut state = self.roster.get(agent)?;
        let mut restarting = self.roster.is_restarting(agent);
        for p in &self.pending.process {
            match p.action {
                Action::Kill { agent: a } if a == agent => (state, restarting) = (Liveness::Gone, false),
                Action::Restart { agent: a } if a == agent => (state, restarting) = (Liveness::Starting, true),
                _ => {}
            }
        }
        Some((state, restarting))
    }

    /// Carries out `action` at `effective_step`, or says why not. Link
    /// actions are recorded at the step they take effect; so are kills and
    /// restarts, which wait for it in the pending list.
    fn act(&mut self, action: &Action, source: &'static str, effective_step: Step) -> Result<Result<(), String>, ClockError> {
        let n = self.roster.len();
        let no_such = |agent: AgentId| format!("there is no agent {agent} (agents are 0..{})", n.saturating_sub(1));
        // Under `--transport memory` there is no process of one robot.
        let no_process = match action {
            Action::Kill { agent } => self.transport.refuses(&format!("a kill of agent {agent}")),
            Action::Restart { agent } => self.transport.refuses(&format!("a restart of agent {agent}")),
            _ => None,
        };
        let outcome = if let Some(reason) = no_process {
            Err(reason)
        } else {
            match action {
                Action::Status => Ok(()),
                Action::Pause => {
                    self.pacer.paused = true;
                    Ok(())
                }
                Action::Resume => {
                    self.pacer.paused = false;
                    Ok(())
                }
                Action::Kill { agent } => match self.projected(*agent) {
                    None => Err(no_such(*agent)),
                    Some((Liveness::Gone, _)) => Err(format!("agent {agent} is not running")),
                    Some((_, true)) => Err(format!("agent {agent} is being restarted; kill it once it runs")),
                    Some(_) => Ok(()),
                },
                Action::Restart { agent } => match self.projected(*agent) {
                    None => Err(no_such(*agent)),
                    Some((Liveness::Gone, _)) => Ok(()),
                    Some(_) => Err(format!("agent {agent} is still running; kill it first")),
                },
                link_action => check_exists(link_action, self.possible.as_ref())
                    .and_then(|()| self.links.apply(link_action, n))
                    .map_err(|e| e.to_string()),
            }
        };
        if outcome.is_ok() {
            match action {
                Action::Kill { .. } | Action::Restart { .. } => {
                    self.pending.process.push(ProcessAction { action: action.clone(), source, at: effective_step });
                }
                Action::Pause | Action::Resume => self.record.event(self.step, "control", Self::event(action, source, self.step))?,
                _ if effective_step > self.step => self.pending.taking_effect.push(Self::event(action, source, effective_step)),
                _ => self.record.event(self.step, "control", Self::event(action, source, effective_step))?,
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
