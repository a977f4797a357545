//! What reaches the clock from outside its thread: process exits and
//! starts, Ctrl-C, live commands.

use std::sync::mpsc::{RecvTimeoutError, TryRecvError};
use std::time::Duration;

use protocol::Step;
use serde_json::json;
use tracing::warn;

use record::{Record, RecordError};

use super::observe::{Loss, Observer};
use super::roster::Liveness;
use super::{Clock, ClockError};
use crate::supervise::ClockInput;

impl Clock<'_, '_> {
    /// Handles every input already waiting.
    pub(super) fn drain_inputs(&mut self) -> Result<(), ClockError> {
        self.check_reach()?;
        loop {
            match self.inputs.try_recv() {
                Ok(input) => self.on_input(input)?,
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return Ok(()),
            }
        }
    }

    /// Waits up to `timeout` for one input, then handles all waiting.
    pub(super) fn wait_input(&mut self, timeout: Duration) -> Result<(), ClockError> {
        match self.inputs.recv_timeout(timeout) {
            Ok(input) => self.on_input(input)?,
            Err(RecvTimeoutError::Timeout) => {}
            // Nobody can send any more: nothing to wait for.
            Err(RecvTimeoutError::Disconnected) => std::thread::sleep(timeout),
        }
        self.drain_inputs()
    }

    fn on_input(&mut self, input: ClockInput) -> Result<(), ClockError> {
        match input {
            ClockInput::Control { action, reply } => {
                let answer = self.control(action)?;
                let _ = reply.send(answer);
            }
            ClockInput::Started { agent, pid } => {
                self.roster.set(agent, Liveness::Starting);
                self.record.event(self.step, "agent_start", json!({ "agent": agent, "pid": pid, "restart": true }))?;
                if self.roster.ready_early(agent) {
                    self.mark_ready(agent)?;
                }
            }
            ClockInput::StartFailed { agent, reason } => {
                self.roster.set_restarting(agent, false);
                self.record.event(self.step, "agent_start_failed", json!({ "agent": agent, "reason": reason }))?;
            }
            ClockInput::Stop => {
                self.stop = true;
                record_lifecycle(&mut self.record, &mut self.observers, self.step, false, ClockInput::Stop)?;
            }
            exited @ ClockInput::Exited { .. } => {
                let ClockInput::Exited { agent, code, pid, signal } = exited else { return Ok(()) };
                if self.exited_after_unreachable(agent) {
                    // Counted lost once already, when it became unreachable.
                    let fields = json!({ "agent": agent, "pid": pid, "code": code, "signal": signal, "lost": true });
                    self.record.event(self.step, "agent_exit", fields)?;
                    return self.after_exit(agent, code);
                }
                self.roster.set(agent, Liveness::Gone);
                self.roster.set_restarting(agent, false);
                record_lifecycle(&mut self.record, &mut self.observers, self.step, false, exited)?;
                self.after_exit(agent, code)?;
            }
        }
        Ok(())
    }
}

/// Records what happened to a process. `finished`: the run is over, so a
/// clean exit is the expected end, not a loss.
pub fn record_lifecycle(
    record: &mut Record,
    observers: &mut [&mut dyn Observer],
    step: Step,
    finished: bool,
    input: ClockInput,
) -> Result<(), RecordError> {
    match input {
        ClockInput::Stop => record.event(step, "stop_requested", json!({})),
        ClockInput::Exited { agent, pid, code, signal } => {
            let lost = !finished || code != Some(0);
            if lost {
                warn!(agent, ?code, ?signal, step, "agent lost");
                let loss = Loss { agent, step, code, signal };
                observers.iter_mut().for_each(|o| o.lost(&loss));
            }
            record.event(
                step,
                "agent_exit",
                json!({ "agent": agent, "pid": pid, "code": code, "signal": signal, "lost": lost }),
            )
        }
        // After the run nothing is started and nothing is answered.
        ClockInput::Started { .. } | ClockInput::StartFailed { .. } | ClockInput::Control { .. } => Ok(()),
    }
}
