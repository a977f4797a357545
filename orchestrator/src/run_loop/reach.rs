//! Agents on other hosts (issue 14): a process whose Zenoh liveliness
//! token went and whose exit has not come is on a host that died or cannot
//! be reached (its session's lease ran out, 10 s). It is recorded lost
//! (`agent_unreachable`, and in `summary.json`'s `agents_lost` with no
//! code or signal), and what runs it here (its launcher, e.g. ssh) is
//! ended. A process that died where `swarm` sees it exits first: its token
//! goes at the same moment, and [`UNREACHABLE_GRACE`] lets its exit come.

use std::time::{Duration, Instant};

use protocol::AgentId;
use serde_json::json;
use tracing::warn;

use super::observe::Loss;
use super::roster::Liveness;
use super::{Clock, ClockError};
use crate::supervise::SupervisorRequest;

/// How long after its token went an agent's exit may still come.
pub(super) const UNREACHABLE_GRACE: Duration = Duration::from_secs(2);

impl Clock<'_, '_> {
    /// Agent `agent`'s current process said it is ready as `pid` (its own
    /// pid, which its liveliness token carries).
    pub(super) fn ready_as(&mut self, agent: AgentId, pid: u32) {
        self.reach.ready.insert(agent, pid);
    }

    /// Agent `agent`'s process exited: its token's going is explained.
    /// Whether the robot was recorded lost already as unreachable.
    pub(super) fn exited_after_unreachable(&mut self, agent: AgentId) -> bool {
        self.reach.vanished.remove(&agent);
        self.reach.abandoned.remove(&agent)
    }

    /// Notes the tokens that went; records lost the live processes whose
    /// token went more than [`UNREACHABLE_GRACE`] ago without an exit.
    pub(super) fn check_reach(&mut self) -> Result<(), ClockError> {
        let now = Instant::now();
        for (agent, pid) in self.bus.vanished() {
            if self.reach.ready.get(&agent) == Some(&pid) {
                self.reach.vanished.insert(agent, (pid, now));
            }
        }
        let due: Vec<(AgentId, u32, Duration)> = self
            .reach
            .vanished
            .iter()
            .map(|(&a, &(pid, at))| (a, pid, now.duration_since(at)))
            .filter(|&(_, _, after)| after >= UNREACHABLE_GRACE)
            .collect();
        for (agent, pid, after) in due {
            self.reach.vanished.remove(&agent);
            if self.roster.get(agent) != Some(Liveness::Live) || self.reach.ready.get(&agent) != Some(&pid) {
                continue;
            }
            warn!(agent, pid, "agent unreachable: its liveliness went and no exit came");
            self.roster.set(agent, Liveness::Gone);
            self.roster.set_restarting(agent, false);
            self.reach.abandoned.insert(agent);
            let ms = u64::try_from(after.as_millis()).unwrap_or(u64::MAX);
            self.record.event(self.step, "agent_unreachable", json!({ "agent": agent, "pid": pid, "after_ms": ms }))?;
            let loss = Loss { agent, step: self.step, code: None, signal: None };
            self.observers.iter_mut().for_each(|o| o.lost(&loss));
            let _ = self.supervisor.send(SupervisorRequest::Abandon { agent });
        }
        Ok(())
    }
}
