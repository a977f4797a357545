//! Service names, derived from the swarm id so that runs never share one.

use crate::{AgentId, SwarmId};

/// Prefix of every iceoryx2 resource of a run (shared-memory and node files
/// in `/dev/shm` and `/tmp/iceoryx2`), so a run's leftovers can be found and
/// removed by name.
pub fn resource_prefix(swarm: SwarmId) -> String {
    format!("swarm_{swarm}_")
}

/// Agent `id` publishes its communication buffer here.
pub fn agent_buffer(swarm: SwarmId, id: AgentId) -> String {
    format!("swarm/{swarm}/agent/{id}/buffer")
}

/// The orchestrator sends agent `id` its [`Command`](crate::orchestrator_to_agent::Command)s here.
pub fn agent_command(swarm: SwarmId, id: AgentId) -> String {
    format!("swarm/{swarm}/agent/{id}/command")
}

/// Event service that wakes agent `id` when a command is waiting.
pub fn agent_wake(swarm: SwarmId, id: AgentId) -> String {
    format!("swarm/{swarm}/agent/{id}/wake")
}

/// Agent `id` sends its [`Upward`](crate::agent_to_orchestrator::Upward) messages here.
pub fn agent_report(swarm: SwarmId, id: AgentId) -> String {
    format!("swarm/{swarm}/agent/{id}/report")
}

/// Event service that wakes the orchestrator when a report is waiting.
pub fn orchestrator_wake(swarm: SwarmId) -> String {
    format!("swarm/{swarm}/orchestrator/wake")
}

/// The liveliness token of agent `id`'s process `pid` over Zenoh: there
/// while its session is, gone when the process dies or its host becomes
/// unreachable (the session's lease runs out). The pid tells one process
/// of a robot from its restarted successor.
pub fn agent_alive(swarm: SwarmId, id: AgentId, pid: u32) -> String {
    format!("swarm/{swarm}/alive/agent/{id}/{pid}")
}

/// Every agent's liveliness token of a run: `(id, pid)` of a key that
/// [`agent_alive`] made, if it is one.
pub fn parse_agent_alive(swarm: SwarmId, key: &str) -> Option<(AgentId, u32)> {
    let rest = key.strip_prefix(&format!("swarm/{swarm}/alive/agent/"))?;
    let (id, pid) = rest.split_once('/')?;
    Some((id.parse().ok()?, pid.parse().ok()?))
}

/// The key expression matching every [`agent_alive`] token of a run.
pub fn agents_alive(swarm: SwarmId) -> String {
    format!("swarm/{swarm}/alive/agent/*/*")
}

/// The orchestrator's liveliness token over Zenoh: an agent whose
/// orchestrator's token disappears exits, on whatever host it runs.
pub fn orchestrator_alive(swarm: SwarmId) -> String {
    format!("swarm/{swarm}/alive/orchestrator")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_differ_between_swarms_and_agents() {
        let a = SwarmId(1);
        let b = SwarmId(2);
        assert_ne!(agent_buffer(a, 0), agent_buffer(b, 0));
        assert_ne!(agent_buffer(a, 0), agent_buffer(a, 1));
        assert_eq!(agent_buffer(a, 3), "swarm/0000000000000001/agent/3/buffer");
        assert!(resource_prefix(a).contains(&a.to_string()));
    }

    #[test]
    fn liveliness_keys_give_back_their_agent_and_pid() {
        let a = SwarmId(7);
        assert_eq!(parse_agent_alive(a, &agent_alive(a, 12, 4321)), Some((12, 4321)));
        assert_eq!(parse_agent_alive(SwarmId(8), &agent_alive(a, 12, 4321)), None);
        assert_eq!(parse_agent_alive(a, &orchestrator_alive(a)), None);
        assert_eq!(parse_agent_alive(a, "swarm/0000000000000007/alive/agent/x/1"), None);
    }
}
