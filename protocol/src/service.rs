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
}
