//! Who is in the run: each robot's process state, and what the restart
//! policy and `swarm ctl` have asked for it.

use protocol::orchestrator_to_agent::Gone;
use protocol::{AgentId, Step};

/// A robot's process, as the loop knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveness {
    /// Process started, `Ready` not yet received.
    Starting,
    Live,
    Gone,
}

#[derive(Debug)]
pub struct Roster {
    state: Vec<Liveness>,
    /// The last step each robot's current or previous process reported.
    last_reported: Vec<Step>,
    /// Restarts made so far under the restart policy.
    pub restarts: Vec<u32>,
    /// Robots killed on request, whose exit is no failure to restart.
    kill_requested: Vec<bool>,
    /// Restarts the policy decided on, asked for before the next step.
    pub pending_restarts: Vec<AgentId>,
    /// Robots whose new process was asked for and is not ready yet.
    restarting: Vec<bool>,
    /// Restarted robots whose `Ready` came before the supervisor said the
    /// process started.
    ready_early: Vec<bool>,
}

pub fn id(i: usize) -> AgentId {
    AgentId::try_from(i).unwrap_or(AgentId::MAX)
}

impl Roster {
    pub fn new(n: usize) -> Self {
        Self {
            state: vec![Liveness::Starting; n],
            last_reported: vec![0; n],
            restarts: vec![0; n],
            kill_requested: vec![false; n],
            pending_restarts: Vec::new(),
            restarting: vec![false; n],
            ready_early: vec![false; n],
        }
    }

    pub fn len(&self) -> usize {
        self.state.len()
    }

    pub fn get(&self, agent: AgentId) -> Option<Liveness> {
        self.state.get(usize::from(agent)).copied()
    }

    pub fn set(&mut self, agent: AgentId, to: Liveness) {
        if let Some(s) = self.state.get_mut(usize::from(agent)) {
            *s = to;
        }
    }

    pub fn is_live(&self, i: usize) -> bool {
        self.state.get(i) == Some(&Liveness::Live)
    }

    /// The robots whose process runs and said it is ready.
    pub fn live(&self) -> Vec<usize> {
        (0..self.state.len()).filter(|&i| self.is_live(i)).collect()
    }

    pub fn any_starting(&self) -> bool {
        self.state.contains(&Liveness::Starting)
    }

    /// Robots still starting give up on starting: they are gone.
    pub fn give_up_starting(&mut self) -> Vec<usize> {
        let stuck: Vec<usize> = (0..self.state.len()).filter(|&i| self.state[i] == Liveness::Starting).collect();
        for &i in &stuck {
            self.state[i] = Liveness::Gone;
        }
        stuck
    }

    /// A new process was asked for (`true`), or it is ready, failed to
    /// start or died (`false`).
    pub fn set_restarting(&mut self, agent: AgentId, restarting: bool) {
        if let Some(r) = self.restarting.get_mut(usize::from(agent)) {
            *r = restarting;
        }
        if !restarting {
            self.set_ready_early(agent, false);
        }
    }

    pub fn is_restarting(&self, agent: AgentId) -> bool {
        self.restarting.get(usize::from(agent)).copied().unwrap_or(false)
    }

    pub fn set_ready_early(&mut self, agent: AgentId, early: bool) {
        if let Some(r) = self.ready_early.get_mut(usize::from(agent)) {
            *r = early;
        }
    }

    pub fn ready_early(&self, agent: AgentId) -> bool {
        self.ready_early.get(usize::from(agent)).copied().unwrap_or(false)
    }

    pub fn any_restarting(&self) -> bool {
        self.restarting.contains(&true)
    }

    pub fn reported(&mut self, agent: AgentId, step: Step) {
        if let Some(last) = self.last_reported.get_mut(usize::from(agent)) {
            *last = step;
        }
    }

    pub fn last_reported(&self, agent: AgentId) -> Step {
        self.last_reported.get(usize::from(agent)).copied().unwrap_or(0)
    }

    /// The robots with no process (and none being started for them), each
    /// with the last step it reported: the tick's `gone`.
    pub fn gone(&self) -> Vec<Gone> {
        (0..self.state.len())
            .filter(|&i| self.state[i] == Liveness::Gone && !self.restarting[i])
            .map(|i| Gone { agent: id(i), last_step: self.last_reported[i] })
            .collect()
    }

    pub fn request_kill(&mut self, agent: AgentId) {
        if let Some(k) = self.kill_requested.get_mut(usize::from(agent)) {
            *k = true;
        }
    }

    /// Whether the exit being handled was asked for (and forgets it).
    pub fn take_kill_request(&mut self, agent: AgentId) -> bool {
        self.kill_requested.get_mut(usize::from(agent)).map(std::mem::take).unwrap_or(false)
    }
}
