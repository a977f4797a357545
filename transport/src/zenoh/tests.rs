//! The Zenoh backend on loopback: a router and agent clients in this test
//! process, exchanging the bytes the swarm sends.

use std::time::{Duration, Instant};

use protocol::{service, SwarmId};

use super::agent::ZenohPorts;
use super::router::Router;
use super::*;
use crate::{Arrival, Transport, Wake};

const WAIT: Duration = Duration::from_secs(10);

fn never() -> bool {
    false
}

/// A router and `n` connected agents of a swarm of its own, after the
/// swarm's handshake: every agent reports (as `Ready`), the router hears
/// them all, then sends every agent a command (as the first tick). A
/// publisher learns of a later subscription only through the router, and
/// drops what it sends before that; the handshake is what makes every
/// agent know every other's subscriptions before it sends.
fn star(swarm: u64, n: usize) -> (Router, Vec<ZenohPorts>) {
    let swarm = SwarmId(swarm);
    let router = Router::open(swarm, n).unwrap();
    let mut agents: Vec<ZenohPorts> = (0..n as u16)
        .map(|me| ZenohPorts::open(swarm, me, n, router.endpoint(), never).unwrap())
        .collect();
    for a in &mut agents {
        a.send_up(b"ready").unwrap();
    }
    let deadline = Instant::now() + WAIT;
    let mut ready = 0;
    while ready < n && Instant::now() < deadline {
        ready += router.reports(deadline).len();
    }
    assert_eq!(ready, n, "not every agent's report came");
    for (i, a) in agents.iter_mut().enumerate() {
        router.command(i as u16, b"go").unwrap();
        assert_eq!(a.next_command(WAIT).unwrap(), Wake::Command(b"go".to_vec()));
    }
    (router, agents)
}

/// Drains `ports` until `count` arrivals are in (or the wait is over).
fn arrivals(ports: &mut ZenohPorts, count: usize) -> Vec<Arrival> {
    let deadline = Instant::now() + WAIT;
    let mut got = Vec::new();
    while got.len() < count && Instant::now() < deadline {
        ports.wait_peers(Duration::from_millis(100));
        got.extend(ports.drain_peers());
    }
    got
}

/// Distinct bytes of `len`, so a reordering or a cut shows.
fn pattern(seed: u8, len: usize) -> Vec<u8> {
    (0..len)
        .map(|i| (i as u8).wrapping_mul(31).wrapping_add(seed))
        .collect()
}

#[test]
fn every_service_name_is_a_plain_key_expression() {
    for swarm in [SwarmId(0), SwarmId(1), SwarmId(u64::MAX)] {
        for id in [0, 1, 63, u16::MAX - 1] {
            for name in [
                service::agent_buffer(swarm, id),
                service::agent_command(swarm, id),
                service::agent_report(swarm, id),
            ] {
                assert_eq!(key(&name).unwrap().as_str(), name);
            }
        }
    }
    assert!(key("swarm/*/agent/1/buffer").is_err());
    assert!(key("swarm//agent").is_err());
}

#[test]
fn endpoints_are_checked() {
    assert!(check_endpoint("V", "tcp/127.0.0.1:7447").is_ok());
    for bad in [
        "",
        "127.0.0.1:7447",
        "udp/127.0.0.1:7447",
        "tcp/localhost",
        "tcp/127.0.0.1:99999",
    ] {
        assert!(check_endpoint("V", bad).is_err(), "{bad:?}");
    }
}

/// Messages of one sender arrive whole and in order, on the right owner,
/// from a few bytes to several MiB (which Zenoh cuts into fragments), and
/// never at the sender itself.
#[test]
fn a_broadcast_arrives_whole_and_in_order_at_every_peer() {
    let (_router, mut agents) = star(0x5a_01, 3);
    let sizes = [1, 200, 65_536, 70_000, 3 << 20, 17];
    let sent: Vec<Vec<u8>> = sizes
        .iter()
        .enumerate()
        .map(|(i, &len)| pattern(i as u8, len))
        .collect();
    for bytes in &sent {
        agents[0].broadcast(bytes).unwrap();
    }
    for peer in 1..3 {
        let got = arrivals(&mut agents[peer], sent.len());
        assert!(
            got.iter().all(|a| a.owner == 0),
            "peer {peer}: an arrival from another owner"
        );
        let lens: Vec<usize> = got.iter().map(|a| a.bytes.len()).collect();
        assert_eq!(lens, sizes, "peer {peer}");
        assert!(
            got.iter().zip(&sent).all(|(a, b)| &a.bytes == b),
            "peer {peer}: bytes changed"
        );
    }
    std::thread::sleep(Duration::from_millis(200));
    assert!(
        agents[0].drain_peers().is_empty(),
        "the sender heard itself"
    );
}

/// Commands reach their agent only, in order; reports come back with the
/// id of the key they came on; waiting with nothing to take is idle.
#[test]
fn commands_and_reports_go_between_router_and_agents() {
    let (router, mut agents) = star(0x5a_02, 2);
    assert_eq!(
        agents[0].next_command(Duration::from_millis(50)).unwrap(),
        Wake::Idle
    );
    for i in 0..20u8 {
        router
            .command(1, &pattern(i, 100 + usize::from(i)))
            .unwrap();
    }
    for i in 0..20u8 {
        assert_eq!(
            agents[1].next_command(WAIT).unwrap(),
            Wake::Command(pattern(i, 100 + usize::from(i)))
        );
    }
    assert_eq!(
        agents[0].next_command(Duration::from_millis(100)).unwrap(),
        Wake::Idle
    );
    assert!(
        router.command(2, b"x").is_err(),
        "a command to an agent the swarm does not have"
    );

    agents[1].send_up(b"one").unwrap();
    agents[0].send_up(b"two").unwrap();
    agents[1].send_up(b"three").unwrap();
    let deadline = Instant::now() + WAIT;
    let mut got = Vec::new();
    while got.len() < 3 && Instant::now() < deadline {
        got.extend(router.reports(deadline));
    }
    let from_1: Vec<&[u8]> = got
        .iter()
        .filter(|(id, _)| *id == 1)
        .map(|(_, b)| b.as_slice())
        .collect();
    assert_eq!(from_1, [b"one".as_slice(), b"three"]);
    assert!(got.iter().any(|(id, b)| *id == 0 && b == b"two"));
    assert!(router
        .reports(Instant::now() + Duration::from_millis(50))
        .is_empty());
}

/// Two runs side by side never hear each other: each has its router, and
/// every key carries its swarm id.
#[test]
fn two_runs_stay_apart() {
    let (_ra, mut a) = star(0x5a_03, 2);
    let (_rb, mut b) = star(0x5a_04, 2);
    a[0].broadcast(b"run a").unwrap();
    b[0].broadcast(b"run b").unwrap();
    assert_eq!(
        arrivals(&mut a[1], 1)
            .iter()
            .map(|x| x.bytes.as_slice())
            .collect::<Vec<_>>(),
        [b"run a".as_slice()]
    );
    assert_eq!(
        arrivals(&mut b[1], 1)
            .iter()
            .map(|x| x.bytes.as_slice())
            .collect::<Vec<_>>(),
        [b"run b".as_slice()]
    );
    std::thread::sleep(Duration::from_millis(200));
    assert!(a[1].drain_peers().is_empty() && b[1].drain_peers().is_empty());
}

#[test]
fn the_network_does_not_promise_the_order_of_peers_and_ticks() {
    let (_router, agents) = star(0x5a_05, 1);
    assert!(!agents[0].ordered());
}

#[test]
fn an_agent_without_a_router_fails_to_open() {
    let endpoint = free_endpoint().unwrap();
    let err = ZenohPorts::open(SwarmId(6), 0, 2, &endpoint, never)
        .err()
        .expect("opened with nobody listening");
    assert!(err.to_string().contains(&endpoint), "{err}");
}

#[test]
fn endpoints_may_name_their_host() {
    for good in [
        "tcp/10.77.0.1:7447",
        "tcp/robot-b.local:7447",
        "tcp/[::1]:7447",
    ] {
        assert!(is_tcp_endpoint(good), "{good:?}");
    }
    for bad in [
        "tcp/:7447",
        "tcp/a b:1",
        "tcp/host:0",
        "tcp/[nope]:1",
        "tcp/h:x",
    ] {
        assert!(!is_tcp_endpoint(bad), "{bad:?}");
    }
}

/// A dead agent process's token goes, and the router says which robot and
/// process: the supervision of agents on another host, where no exit
/// status comes back.
#[test]
fn the_router_hears_an_agent_vanish() {
    let (router, mut agents) = star(0x5a_07, 3);
    assert!(router.vanished().is_empty());
    drop(agents.remove(1));
    let deadline = Instant::now() + WAIT;
    let mut gone = Vec::new();
    while gone.is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
        gone = router.vanished();
    }
    assert_eq!(gone, [(1, std::process::id())]);
    std::thread::sleep(Duration::from_millis(200));
    assert!(router.vanished().is_empty(), "only the one that went");
}

/// An agent whose orchestrator's token goes stops waiting for commands,
/// but only after the commands that were sent before.
#[test]
fn an_agent_hears_its_orchestrator_go() {
    let (router, mut agents) = star(0x5a_08, 1);
    router.command(0, b"last").unwrap();
    std::thread::sleep(Duration::from_millis(200));
    drop(router);
    assert_eq!(
        agents[0].next_command(WAIT).unwrap(),
        Wake::Command(b"last".to_vec())
    );
    let started = Instant::now();
    match agents[0].next_command(WAIT) {
        Err(crate::TransportError::Disconnected) => {}
        other => panic!("expected the orchestrator gone, got {other:?}"),
    }
    assert!(started.elapsed() < WAIT);
}
