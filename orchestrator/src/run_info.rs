//! What `run.json` holds: the resolved scenario and the run's provenance.

use protocol::SwarmId;
use serde_json::Value;

use crate::scenario::Scenario;
use crate::supervise::{AgentProgram, TransportKind};

/// The scenario part of `run.json`, with a task run's `tasks` (issue 16).
fn scenario_json(scenario: &Scenario) -> Value {
    let mut v = scenario.record_json();
    if let Some(t) = &scenario.tasks {
        v["tasks"] = t.json();
    }
    v
}

/// `run.json`: the scenario as `record::RunInfo`, with the provenance.
pub(super) fn run_json(scenario: &Scenario, swarm: SwarmId, program: &AgentProgram, pids: &[u32], transport: TransportKind) -> Value {
    let provenance = record::run_info::Provenance {
        version: env!("CARGO_PKG_VERSION"),
        commit: env!("SWARM_GIT_COMMIT"),
        swarm_id: swarm.to_string(),
        agent_program: program.path.display().to_string(),
        pids,
        transport: transport.name(),
    };
    match record::RunInfo::of_scenario(scenario_json(scenario), provenance) {
        Ok(info) => {
            let mut json = info.to_json();
            if let (Value::Object(keys), false) = (&mut json, scenario.supervision.hosts.is_empty()) {
                keys.insert("hosts".into(), scenario.supervision.hosts.to_json());
            }
            json
        }
        // The scenario's own JSON lacks a key RunInfo requires: a bug,
        // and the record still gets the scenario rather than nothing.
        Err(e) => {
            tracing::error!("run.json without its provenance: {e}");
            scenario_json(scenario)
        }
    }
}
