//! How a run ends: the signals that stop it as Ctrl-C does, and the exit
//! status `swarm run` gives (README, "Exit status").

use std::collections::BTreeMap;
use std::fmt;

use protocol::AgentId;
use serde_json::Value;
use tokio::signal::unix::{signal, Signal, SignalKind};

/// `swarm run`'s exit status when the run itself went through (1 is an
/// error, 2 a usage error): README, "Exit status".
pub const EXIT_STOPPED: u8 = 3;
pub const EXIT_AGENT_LOST: u8 = 4;

/// How a run ended, as the exit status tells it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ending {
    /// Every step ran; every robot lost was killed on request.
    Complete,
    /// Stopped before the end: by a signal, or with no agent left.
    Stopped { signal: Option<&'static str>, steps_completed: u32, steps: u32 },
    /// Robots lost that nobody asked to kill (crashed, killed from
    /// outside, hung until the end, exited on their own).
    AgentsLost { agents: Vec<AgentId> },
}

impl Ending {
    /// A stop comes first (agents hit by the same Ctrl-C are not the
    /// news), then unasked losses, then a run cut short by requested kills
    /// of every robot.
    pub fn of(
        stopped_early: bool,
        signal: Option<&'static str>,
        lost_unasked: &[AgentId],
        steps_completed: u32,
        steps: u32,
    ) -> Self {
        let stopped = Ending::Stopped { signal, steps_completed, steps };
        if stopped_early {
            stopped
        } else if !lost_unasked.is_empty() {
            Ending::AgentsLost { agents: lost_unasked.to_vec() }
        } else if steps_completed < steps {
            stopped
        } else {
            Ending::Complete
        }
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            Ending::Complete => 0,
            Ending::Stopped { .. } => EXIT_STOPPED,
            Ending::AgentsLost { .. } => EXIT_AGENT_LOST,
        }
    }
}

impl fmt::Display for Ending {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ending::Complete => write!(f, "complete"),
            Ending::Stopped { signal, steps_completed, steps } => {
                let by = signal.map_or_else(|| "with no agent left".to_owned(), |s| format!("by {s}"));
                write!(f, "stopped early {by} after step {steps_completed} of {steps}")
            }
            Ending::AgentsLost { agents } => {
                // One entry per process: a robot restarted and lost again
                // is named once.
                let mut robots = agents.clone();
                robots.sort_unstable();
                robots.dedup();
                let list: Vec<String> = robots.iter().map(ToString::to_string).collect();
                write!(f, "agent(s) {} lost without a requested kill", list.join(", "))
            }
        }
    }
}

/// The robots of `summary.json`'s `agents_lost` (one per lost process),
/// less `kills_requested` processes of each.
pub(super) fn unasked_losses(summary: &Value, kills_requested: &BTreeMap<AgentId, usize>) -> Vec<AgentId> {
    let mut requested = kills_requested.clone();
    let lost = summary["agents_lost"].as_array().map(Vec::as_slice).unwrap_or_default();
    lost.iter()
        .filter_map(|l| l["agent"].as_u64().and_then(|a| AgentId::try_from(a).ok()))
        .filter(|agent| match requested.get_mut(agent) {
            Some(n) if *n > 0 => {
                *n -= 1;
                false
            }
            _ => true,
        })
        .collect()
}

/// What stops a run as Ctrl-C does: SIGINT, SIGTERM (`kill`, `timeout`,
/// systemd, containers) and SIGHUP (the terminal went away), unless SIGHUP
/// was ignored when `swarm` started (`nohup`). Listening starts before any
/// agent does, so a signal during start-up is held until the loop reads it.
pub(super) struct StopSignals {
    interrupt: Option<Signal>,
    terminate: Option<Signal>,
    hangup: Option<Signal>,
}

impl StopSignals {
    pub(super) fn listen() -> Self {
        let listen = |name: &str, kind: SignalKind| match signal(kind) {
            Ok(s) => Some(s),
            Err(e) => {
                tracing::warn!("{name} will not stop the run cleanly: {e}");
                None
            }
        };
        Self {
            interrupt: listen("SIGINT", SignalKind::interrupt()),
            terminate: listen("SIGTERM", SignalKind::terminate()),
            hangup: if ignored(libc::SIGHUP) { None } else { listen("SIGHUP", SignalKind::hangup()) },
        }
    }

    /// The name of the next stop signal to arrive.
    pub(super) async fn recv(&mut self) -> &'static str {
        async fn next(s: &mut Option<Signal>) {
            // None: not listening, or tokio's signal driver is gone.
            if let Some(s) = s {
                if s.recv().await.is_some() {
                    return;
                }
            }
            std::future::pending::<()>().await;
        }
        tokio::select! {
            () = next(&mut self.interrupt) => "SIGINT",
            () = next(&mut self.terminate) => "SIGTERM",
            () = next(&mut self.hangup) => "SIGHUP",
        }
    }
}

/// Whether `signal` is ignored in this process now (before anything of
/// ours has handled it: as it was inherited).
fn ignored(signal: libc::c_int) -> bool {
    // SAFETY: a null new action only reads the current one into `old`,
    // plain old data that is valid zeroed.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn requested_kills_are_taken_off_the_losses_one_process_each() {
        let summary = json!({ "agents_lost": [
            { "agent": 2, "step": 5, "code": null, "signal": 9 },
            { "agent": 4, "step": 7, "code": 1, "signal": null },
            { "agent": 2, "step": 9, "code": null, "signal": 6 },
        ] });
        let none = BTreeMap::new();
        assert_eq!(unasked_losses(&summary, &none), [2, 4, 2]);
        let kill_2 = BTreeMap::from([(2, 1)]);
        assert_eq!(unasked_losses(&summary, &kill_2), [4, 2], "one kill of 2 covers one of its losses");
        let all = BTreeMap::from([(2, 2), (4, 1)]);
        assert_eq!(unasked_losses(&summary, &all), Vec::<AgentId>::new());
        assert_eq!(unasked_losses(&json!({}), &none), Vec::<AgentId>::new());
    }

    #[test]
    fn the_exit_status_puts_a_stop_before_a_loss() {
        assert_eq!(Ending::of(false, None, &[], 20, 20), Ending::Complete);
        assert_eq!(Ending::of(false, None, &[], 20, 20).exit_code(), 0);
        let stopped = Ending::of(true, Some("SIGTERM"), &[3], 7, 20);
        assert_eq!(stopped.exit_code(), EXIT_STOPPED);
        assert_eq!(stopped.to_string(), "stopped early by SIGTERM after step 7 of 20");
        let lost = Ending::of(false, None, &[5, 3, 5], 20, 20);
        assert_eq!(lost.exit_code(), EXIT_AGENT_LOST);
        assert_eq!(lost.to_string(), "agent(s) 3, 5 lost without a requested kill");
        // Every robot killed on request: the run ends short, not by a signal.
        let emptied = Ending::of(false, None, &[], 12, 20);
        assert_eq!(emptied.exit_code(), EXIT_STOPPED);
        assert_eq!(emptied.to_string(), "stopped early with no agent left after step 12 of 20");
    }
}
