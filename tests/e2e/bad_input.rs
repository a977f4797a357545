//! Bad input at the edges: configs refused before anything starts, and
//! bytes injected on an agent's service dropped, counted, survived.

use std::path::Path;
use std::time::Duration;

use iceoryx2::prelude::*;
use protocol::agent_to_agent::AgentMessage;
use protocol::{encode, Header, SwarmId};

use crate::common::*;

/// Each broken config names the key its first line promises
/// (`# expect: KEY`), through the real `swarm check`.
#[test]
fn broken_configs_are_refused_naming_the_key() {
    let dir = repo().join("orchestrator/tests/fixtures/bad_configs");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let key = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect:"))
            .map(str::trim)
            .unwrap_or_else(|| panic!("{} lacks '# expect: KEY'", path.display()));
        let out = swarm(&["check", path.to_str().unwrap()]).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{} accepted", path.display());
        let file = path.file_name().unwrap().to_string_lossy();
        assert!(stderr.contains(key) && stderr.contains(&*file), "{file}: {stderr}");
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} broken configs");
    // A good one passes.
    let good = swarm(&["check", config("ring6-static-bearing.toml").to_str().unwrap()]).output().unwrap();
    assert!(good.status.success(), "{}", String::from_utf8_lossy(&good.stderr));
}

/// Opens agent 2's buffer service as a second publisher, the way a stray
/// process on the machine could, and sends garbage and a well-formed
/// message of another swarm.
fn inject(swarm_id: SwarmId, n: usize) {
    let node = transport::iox::node(swarm_id, "injector", SignalHandlingMode::Disabled).unwrap();
    let limits = protocol::orchestrator_to_agent::TransportLimits { max_message_bytes: 1 << 16, subscriber_buffer: 4 };
    let name = protocol::service::agent_buffer(swarm_id, 2);
    let publisher = transport::iox::publisher(&node, &name, n, n - 1, &limits).unwrap();
    let foreign = encode(&AgentMessage {
        header: Header { swarm: SwarmId(swarm_id.0 ^ 1), sender: 2, step: 3 },
        payloads: vec![],
        people: vec![],
    });
    for _ in 0..3 {
        transport::iox::send_bytes(&publisher, b"\x01garbage that is not a message").unwrap();
        transport::iox::send_bytes(&publisher, &foreign).unwrap();
        std::thread::sleep(Duration::from_millis(150));
    }
}

fn swarm_id(dir: &Path) -> SwarmId {
    let hex = json(&dir.join("run.json"))["swarm_id"].as_str().unwrap().to_owned();
    SwarmId(u64::from_str_radix(&hex, 16).unwrap())
}

#[test]
fn injected_garbage_and_foreign_messages_are_dropped_and_counted() {
    let out = out_dir("injection");
    let mut child = spawn("ring6-static-bearing.toml", &out, &["--steps", "40", "--rate", "10"]);
    wait_for("step 3", Duration::from_secs(60), || last_step(&out) >= 3);
    inject(swarm_id(&out), 6);
    let status = child.wait().unwrap();
    assert!(status.success(), "swarm failed after the injection");

    let events = events(&out);
    let rejected = |field: &str| -> u64 {
        events
            .iter()
            .filter(|e| e["event"] == "messages_rejected")
            .map(|e| e[field].as_u64().unwrap_or(0))
            .sum()
    };
    assert!(rejected("undecodable") >= 1, "garbage not counted");
    assert!(rejected("foreign_swarm") >= 1, "foreign message not counted");
    // The injection reached the subscribers of agent 2's service: the
    // other agents, never agent 2 itself.
    let victims: std::collections::BTreeSet<u64> = events
        .iter()
        .filter(|e| e["event"] == "messages_rejected")
        .map(|e| e["agent"].as_u64().unwrap())
        .collect();
    assert!(!victims.contains(&2), "agent 2 does not subscribe to its own service");
    assert_eq!(json(&out.join("summary.json"))["steps_completed"], 40);
    assert_eq!(estimates(&out).len(), 40 * 7);
}

/// `--rate` has the config's bounds and the rate used is in `run.json`.
#[test]
fn rate_override_is_checked_and_recorded() {
    let out = out_dir("rate_override");
    let cfg = config("ring6-static-bearing.toml");
    let refused = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--rate", "0"]).output().unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("rate"), "{}", String::from_utf8_lossy(&refused.stderr));
    assert!(!out.join("run.json").exists(), "nothing starts");
    run("ring6-static-bearing.toml", &out, &["--rate", "200", "--steps", "3"]);
    assert_eq!(json(&out.join("run.json"))["rate"], 200.0);
}
