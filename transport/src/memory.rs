//! An in-process transport: agents as threads (or plain objects) of one
//! process, exchanging the same bytes the iceoryx2 transport would carry.
//! Tests use the whole hub; `swarm run --transport memory` uses it for the
//! peers only, with the orchestrator over iceoryx2 ([`hosted`]).

pub mod hosted;

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

use protocol::AgentId;

use super::{Arrival, Transport, TransportError, Wake};

#[derive(Default)]
struct State {
    commands: Vec<VecDeque<Vec<u8>>>,
    inboxes: Vec<Vec<Arrival>>,
    reports: VecDeque<(AgentId, Vec<u8>)>,
}

/// The shared medium. Clone it to hand to each endpoint.
#[derive(Clone, Default)]
pub struct Hub {
    inner: Arc<(Mutex<State>, Condvar)>,
}

impl Hub {
    pub fn new(n: usize) -> Self {
        let state = State {
            commands: vec![VecDeque::new(); n],
            inboxes: vec![Vec::new(); n],
            reports: VecDeque::new(),
        };
        Self { inner: Arc::new((Mutex::new(state), Condvar::new())) }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panicking test thread poisons the lock; the data is still usable.
        self.inner.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The endpoint of agent `me`.
    pub fn endpoint(&self, me: AgentId) -> MemoryPorts {
        MemoryPorts { hub: self.clone(), me }
    }

    /// Queues a command for `agent`, as the orchestrator would.
    pub fn send_command(&self, agent: AgentId, bytes: Vec<u8>) {
        if let Some(q) = self.lock().commands.get_mut(usize::from(agent)) {
            q.push_back(bytes);
        }
        self.inner.1.notify_all();
    }

    /// Puts bytes on `to`'s subscription of `owner`'s buffer service, as an
    /// injector on that service would.
    pub fn inject(&self, to: AgentId, owner: AgentId, bytes: Vec<u8>) {
        if let Some(inbox) = self.lock().inboxes.get_mut(usize::from(to)) {
            inbox.push(Arrival { owner, bytes });
        }
    }

    /// Waits until at least `count` reports are queued (or the timeout
    /// passes) and takes them all.
    pub fn take_reports(&self, count: usize, timeout: Duration) -> Vec<(AgentId, Vec<u8>)> {
        let guard = self.lock();
        let (mut state, _) = self
            .inner
            .1
            .wait_timeout_while(guard, timeout, |s| s.reports.len() < count)
            .unwrap_or_else(|p| p.into_inner());
        state.reports.drain(..).collect()
    }
}

pub struct MemoryPorts {
    hub: Hub,
    me: AgentId,
}

impl Transport for MemoryPorts {
    fn next_command(&mut self, timeout: Duration) -> Result<Wake, TransportError> {
        let me = usize::from(self.me);
        let guard = self.hub.lock();
        let (mut state, _) = self
            .hub
            .inner
            .1
            .wait_timeout_while(guard, timeout, |s| s.commands.get(me).is_some_and(VecDeque::is_empty))
            .unwrap_or_else(|p| p.into_inner());
        let queue = state.commands.get_mut(me).ok_or(TransportError::Disconnected)?;
        Ok(queue.pop_front().map_or(Wake::Idle, Wake::Command))
    }

    fn drain_peers(&mut self) -> Vec<Arrival> {
        let me = usize::from(self.me);
        self.hub.lock().inboxes.get_mut(me).map(std::mem::take).unwrap_or_default()
    }

    fn broadcast(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let mut state = self.hub.lock();
        for (i, inbox) in state.inboxes.iter_mut().enumerate() {
            if i != usize::from(self.me) {
                inbox.push(Arrival { owner: self.me, bytes: bytes.to_vec() });
            }
        }
        drop(state);
        self.hub.inner.1.notify_all();
        Ok(())
    }

    fn send_up(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.hub.lock().reports.push_back((self.me, bytes.to_vec()));
        self.hub.inner.1.notify_all();
        Ok(())
    }

    fn wake_peers(&mut self, _peers: &[AgentId]) -> Result<(), TransportError> {
        // `broadcast` already woke everyone waiting on the hub.
        Ok(())
    }

    fn wait_peers(&mut self, timeout: Duration) {
        let me = usize::from(self.me);
        let guard = self.hub.lock();
        let _ = self
            .hub
            .inner
            .1
            .wait_timeout_while(guard, timeout, |s| s.inboxes.get(me).is_some_and(Vec::is_empty));
    }
}
