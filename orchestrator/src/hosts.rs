//! Where the robots run (issue 14): `[[hosts]]` places every robot on a
//! host, each with the launcher prefix that starts a process there, and
//! `[zenoh] listen` says where the run's Zenoh router (in `swarm`) listens.
//!
//! One router, a star: every agent, on whatever host, is a Zenoh client of
//! the orchestrator's router, and robots on one host talk over Zenoh too
//! (through the router), not over iceoryx2. One transport per run keeps
//! one ordering rule (the bounded peer wait of `agent::peer_wait`) and one
//! record; mixing shared memory within a host with Zenoh between hosts
//! would need every message published on both and a bridge per host
//! (there is no iceoryx2 0.10 bridge to Zenoh), for a saving that only
//! matters once a host holds many robots (Zenoh costs 15-50% more CPU per
//! agent-step than iceoryx2 on one machine, measured at 6 to 64 agents).

use std::path::PathBuf;

use protocol::AgentId;
use serde_json::{json, Value};

/// One host of a swarm across machines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Host {
    /// `hosts[i].name`, unique.
    pub name: String,
    /// The robots whose processes run here, ascending.
    pub robots: Vec<AgentId>,
    /// The argv prefix that runs a program on this host, e.g.
    /// `["ssh", "robot-b"]` or `["ip", "netns", "exec", "b"]`; empty: a
    /// child of `swarm` on its own machine. The agent's environment goes
    /// through `env K=V ...` after it, since ssh does not forward it.
    pub launcher: Vec<String>,
    /// The Zenoh endpoint this host's agents connect to (`tcp/HOST:PORT`):
    /// how the router is reached from here. `None`: `[zenoh] listen`.
    pub endpoint: Option<String>,
    /// The agent program's path on this host; `None`: the one beside
    /// `swarm` (the same path on every host).
    pub program: Option<PathBuf>,
}

/// `[zenoh]` and `[[hosts]]`; empty for a run on one machine.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Hosts {
    /// Where the router listens, an address of the orchestrator's machine
    /// that every host reaches; `None`: a free port of 127.0.0.1.
    pub listen: Option<String>,
    /// Every robot is on exactly one of them (or there are none).
    pub hosts: Vec<Host>,
}

impl Hosts {
    /// Nothing said: every robot on this machine, a router on 127.0.0.1.
    pub fn is_empty(&self) -> bool {
        self.listen.is_none() && self.hosts.is_empty()
    }

    /// The host robot `agent` runs on, if hosts are given.
    pub fn of(&self, agent: AgentId) -> Option<&Host> {
        self.hosts.iter().find(|h| h.robots.contains(&agent))
    }

    /// The endpoint robot `agent`'s process connects to: its host's, else
    /// where the router listens (`router`, what the bus opened).
    pub fn endpoint_of(&self, agent: AgentId, router: &str) -> String {
        self.of(agent).and_then(|h| h.endpoint.clone()).unwrap_or_else(|| router.to_owned())
    }

    /// `run.json`'s `hosts`: `null` for a run on one machine.
    pub fn to_json(&self) -> Value {
        if self.is_empty() {
            return Value::Null;
        }
        let hosts: Vec<Value> = self
            .hosts
            .iter()
            .map(|h| {
                json!({
                    "name": h.name,
                    "robots": h.robots,
                    "launcher": h.launcher,
                    "endpoint": h.endpoint,
                    "program": h.program.as_ref().map(|p| p.display().to_string()),
                })
            })
            .collect();
        json!({ "listen": self.listen, "hosts": hosts })
    }
}
