//! `[zenoh]` and `[[hosts]]` (issue 14): which robots run where, how to
//! start a process there, and how its agents reach the router. See
//! `crate::hosts` for what the values mean and `configs/two-hosts-ssh.toml`
//! for an example.

use std::collections::BTreeMap;

use protocol::AgentId;

use super::check::{self, Checked};
use super::key::Key;
use super::raw::{RawHost, RawZenoh};
use crate::hosts::{Host, Hosts};

/// Most hosts in a run.
pub const MAX_HOSTS: usize = 256;

/// Whether `value` is `tcp/HOST:PORT` (HOST an IPv4 address, `[IPv6]` or
/// a name; PORT 1-65535), the one transport the swarm's Zenoh is built
/// with. The same rule as `transport::zenoh::is_tcp_endpoint`, which a
/// build without Zenoh does not have.
fn endpoint(key: &Key, value: &str) -> Checked<String> {
    let bad = || key.problem(format!("must be a Zenoh TCP endpoint tcp/HOST:PORT (e.g. \"tcp/10.0.0.1:7447\"), got {value:?}"));
    let (host, port) = value.strip_prefix("tcp/").and_then(|a| a.rsplit_once(':')).ok_or_else(bad)?;
    let host_ok = match host.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
        Some(v6) => v6.parse::<std::net::Ipv6Addr>().is_ok(),
        None => !host.is_empty() && host.chars().all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '-'),
    };
    if !host_ok || !port.parse::<u16>().is_ok_and(|p| p > 0) {
        return Err(bad());
    }
    Ok(value.to_owned())
}

fn name(key: &Key, value: &str) -> Checked<String> {
    let ok = !value.is_empty()
        && value.len() <= 64
        && value.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(value.to_owned())
    } else {
        Err(key.problem(format!("must be 1-64 letters, digits, '-', '_' or '.', got {value:?}")))
    }
}

pub(crate) fn hosts(zenoh_key: &Key, zenoh: Option<&RawZenoh>, key: &Key, raw: &[RawHost], n: usize) -> Checked<Hosts> {
    let listen = zenoh.map(|z| endpoint(&zenoh_key.field("listen"), &z.listen)).transpose()?;
    if raw.is_empty() {
        return Ok(Hosts { listen, hosts: Vec::new() });
    }
    if listen.is_none() {
        return Err(key.problem(
            "places robots on hosts, so it needs [zenoh] listen = \"tcp/ADDRESS:PORT\": where swarm's router listens, reachable from every host",
        ));
    }
    if raw.len() > MAX_HOSTS {
        return Err(key.problem(format!("at most {MAX_HOSTS} hosts, got {}", raw.len())));
    }
    let mut placed: BTreeMap<AgentId, String> = BTreeMap::new();
    let mut hosts = Vec::with_capacity(raw.len());
    for (i, h) in raw.iter().enumerate() {
        let hk = key.index(i);
        let name = name(&hk.field("name"), &h.name)?;
        if hosts.iter().any(|o: &Host| o.name == name) {
            return Err(hk.field("name").problem(format!("host {name:?} is listed twice")));
        }
        let mut robots = Vec::with_capacity(h.robots.len());
        for (j, &r) in h.robots.iter().enumerate() {
            let rk = hk.field("robots").index(j);
            let r = check::robot(&rk, r, n)?;
            if let Some(other) = placed.insert(r, name.clone()) {
                return Err(rk.problem(format!("robot {r} is already on host {other:?}")));
            }
            robots.push(r);
        }
        if robots.is_empty() {
            return Err(hk.field("robots").problem("must name at least one robot"));
        }
        robots.sort_unstable();
        let launcher = h.launcher.clone().unwrap_or_default();
        if let Some(j) = launcher.iter().position(|a| a.is_empty()) {
            return Err(hk.field("launcher").index(j).problem("must not be empty"));
        }
        let endpoint = h.endpoint.as_deref().map(|e| endpoint(&hk.field("endpoint"), e)).transpose()?;
        let program = match h.program.as_deref() {
            Some(p) if p.trim().is_empty() => return Err(hk.field("program").problem("must be a path to an executable, got \"\"")),
            p => p.map(Into::into),
        };
        hosts.push(Host { name, robots, launcher, endpoint, program });
    }
    if let Some(missing) = (0..n).filter_map(|i| AgentId::try_from(i).ok()).find(|r| !placed.contains_key(r)) {
        return Err(key.problem(format!("robot {missing} is on no host: with [[hosts]], every robot is on exactly one")));
    }
    Ok(Hosts { listen, hosts })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    const TEAM: &str = r#"
[run]
steps = 10
[field]
x = [0.0, 10.0]
y = [0.0, 10.0]
nx = 10
ny = 10
[network]
topology = "ring"
[[targets]]
motion = { kind = "static", at = [5.0, 5.0] }
[[robots]]
sensor = { kind = "range", sigma = 1.0 }
motion = { kind = "static", at = [1.0, 1.0] }
[[robots]]
sensor = { kind = "range", sigma = 1.0 }
motion = { kind = "static", at = [9.0, 9.0] }
[[robots]]
sensor = { kind = "range", sigma = 1.0 }
motion = { kind = "static", at = [9.0, 1.0] }
"#;

    fn parse(extra: &str) -> Result<crate::scenario::Scenario, super::super::ConfigError> {
        super::super::parse(&format!("{TEAM}{extra}"), Path::new("t.toml"))
    }

    const TWO: &str = r#"
[zenoh]
listen = "tcp/10.77.0.1:7447"
[[hosts]]
name = "base"
robots = [0, 2]
[[hosts]]
name = "field"
robots = [1]
launcher = ["ssh", "field.local"]
endpoint = "tcp/base.local:7447"
program = "/opt/swarm/agent"
"#;

    #[test]
    fn robots_are_placed_on_hosts() {
        assert!(parse("").unwrap().supervision.hosts.is_empty());
        let s = parse(TWO).unwrap();
        let h = &s.supervision.hosts;
        assert_eq!(h.listen.as_deref(), Some("tcp/10.77.0.1:7447"));
        assert_eq!(h.of(2).unwrap().name, "base");
        assert!(h.of(0).unwrap().launcher.is_empty());
        let field = h.of(1).unwrap();
        assert_eq!(field.launcher, ["ssh", "field.local"]);
        assert_eq!(h.endpoint_of(1, "tcp/10.77.0.1:7447"), "tcp/base.local:7447");
        assert_eq!(h.endpoint_of(0, "tcp/10.77.0.1:7447"), "tcp/10.77.0.1:7447");
        assert_eq!(field.program.as_deref(), Some(Path::new("/opt/swarm/agent")));
        let normal = crate::supervise::AgentProgram { path: "/bin/agent".into(), args: vec!["-v".into()] };
        assert_eq!(s.supervision.program(1, &normal).path, Path::new("/opt/swarm/agent"));
        assert_eq!(s.supervision.program(1, &normal).args, ["-v"]);
        assert_eq!(s.supervision.program(0, &normal), normal);
        assert_eq!(h.to_json()["hosts"][1]["launcher"][0], "ssh");
        // Only a listen address: one machine, a router where it says.
        let s = parse("[zenoh]\nlisten = \"tcp/127.0.0.1:7447\"\n").unwrap();
        assert!(!s.supervision.hosts.is_empty() && s.supervision.hosts.hosts.is_empty());
    }

    #[test]
    fn only_zenoh_reaches_other_hosts() {
        use crate::supervise::TransportKind;
        let s = parse(TWO).unwrap();
        for kind in [TransportKind::Iox, TransportKind::Memory] {
            let e = crate::run::check_transport(&s, kind).unwrap_err().to_string();
            assert!(e.contains("--transport zenoh") && e.contains(kind.name()), "{e}");
        }
        assert!(crate::run::check_transport(&s, TransportKind::Zenoh).is_ok());
    }

    #[test]
    fn bad_placements_are_refused_naming_the_key() {
        let host = |name: &str, robots: &str| format!("[[hosts]]\nname = \"{name}\"\nrobots = {robots}\n");
        let listen = "[zenoh]\nlisten = \"tcp/10.0.0.1:7447\"\n";
        for (extra, key, reason) in [
            (host("a", "[0, 1, 2]"), "hosts", "[zenoh] listen"),
            (format!("{listen}{}", host("a", "[0, 1]")), "hosts", "robot 2 is on no host"),
            (format!("{listen}{}{}", host("a", "[0, 1]"), host("b", "[1, 2]")), "hosts[1].robots[0]", "already on host \"a\""),
            (format!("{listen}{}{}", host("a", "[0, 1]"), host("a", "[2]")), "hosts[1].name", "twice"),
            (format!("{listen}{}", host("a", "[0, 1, 3]")), "hosts[0].robots[2]", ""),
            (format!("{listen}{}", host("a b", "[0, 1, 2]")), "hosts[0].name", "letters"),
            (format!("{listen}{}", host("a", "[]")), "hosts[0].robots", "at least one"),
            ("[zenoh]\nlisten = \"10.0.0.1:7447\"\n".to_owned(), "zenoh.listen", "tcp/HOST:PORT"),
            ("[zenoh]\nlisten = \"tcp/10.0.0.1:0\"\n".to_owned(), "zenoh.listen", "tcp/HOST:PORT"),
            (format!("{listen}{}launcher = [\"ssh\", \"\"]\n", host("a", "[0, 1, 2]")), "hosts[0].launcher[1]", "empty"),
            (format!("{listen}{}endpoint = \"udp/x:1\"\n", host("a", "[0, 1, 2]")), "hosts[0].endpoint", "tcp/HOST:PORT"),
            (format!("{listen}{}user = \"x\"\n", host("a", "[0, 1, 2]")), "hosts", "user"),
        ] {
            let e = parse(&extra).unwrap_err();
            assert!(e.key().is_some_and(|k| k.starts_with(key)), "{extra}: {e}");
            assert!(e.to_string().contains(reason), "{extra}: {e}");
        }
    }
}
