//! The Zenoh backend (`swarm run --transport zenoh`, issue 14): the same
//! bytes on the same names as the iceoryx2 backend, over TCP, so that the
//! robots of one run can later span machines.
//!
//! Layout: the orchestrator opens a Zenoh *router* session ([`router`])
//! that listens on one explicit endpoint, `tcp/127.0.0.1:PORT` with a port
//! free when the run starts, and hands it to every agent process in
//! [`crate::ZENOH_ENDPOINT_VAR`]. Each agent opens a *client* session
//! ([`agent`]) connected to that endpoint and nothing else: no multicast
//! or gossip scouting, no listening socket of its own, so a run never
//! meets another run (each has its own router, and every key carries its
//! swarm id). Every message goes agent -> router -> subscriber: a star.
//!
//! Keys are the iceoryx2 service names ([`protocol::service`]), which are
//! valid key expressions: `swarm/<id>/agent/<i>/buffer` (an agent's
//! messages to its peers), `.../command` (ticks and shutdowns to it),
//! `.../report` (its readiness and reports). The wake services have no key:
//! a subscriber's callback is its own wake-up.
//!
//! Every publication is reliable, blocking (`CongestionControl::Block`: a
//! full queue makes the sender wait, it never drops) and express (sent at
//! once rather than batched: one message per step and link). Zenoh's API
//! is async on its own tokio runtimes; the swarm's transport is
//! synchronous, so this backend uses only the blocking `Wait` API, and
//! subscriber callbacks (run on Zenoh's threads) copy the bytes into a
//! queue under a mutex with a condition variable, which the agent's or
//! the orchestrator's thread waits on with a timeout.
//!
//! What Zenoh does not give: an order between a peer's buffer and the
//! orchestrator's next tick, which travel different paths (the agent's
//! runtime waits for its neighbours' messages itself, see
//! [`crate::Transport::ordered`]).

pub mod agent;
pub mod router;

use std::net::{Ipv4Addr, TcpListener};

use ::zenoh::liveliness::LivelinessToken;
use ::zenoh::pubsub::Publisher;
use ::zenoh::qos::{CongestionControl, Priority};
use ::zenoh::{Config, Session, Wait};

/// Why a Zenoh session or one of its ports could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("zenoh config {key}: {reason}")]
    Config { key: String, reason: String },
    #[error("no free TCP port on 127.0.0.1: {0}")]
    Port(std::io::Error),
    #[error("cannot open the zenoh {mode} session on {endpoint}: {reason}")]
    Session {
        mode: &'static str,
        endpoint: String,
        reason: String,
    },
    #[error("{key} is not a zenoh key expression: {reason}")]
    Key { key: String, reason: String },
    #[error("cannot declare a {what} on {key}: {reason}")]
    Declare {
        what: &'static str,
        key: String,
        reason: String,
    },
    #[error("{var} is not a tcp/HOST:PORT endpoint: {value:?}")]
    Endpoint { var: &'static str, value: String },
}

/// Why bytes could not be published.
#[derive(Debug, thiserror::Error)]
#[error("cannot publish {len} bytes on {key}: {reason}")]
pub struct PublishError {
    pub key: String,
    pub len: usize,
    pub reason: String,
}

/// Which side of the star a session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    /// The orchestrator: listens on the endpoint.
    Router,
    /// An agent: connects to the endpoint.
    Client,
}

impl Role {
    fn mode(self) -> &'static str {
        match self {
            Role::Router => "router",
            Role::Client => "client",
        }
    }
}

fn set(config: &mut Config, key: &str, value: &str) -> Result<(), OpenError> {
    config
        .insert_json5(key, value)
        .map_err(|e| OpenError::Config {
            key: key.to_owned(),
            reason: e.to_string(),
        })
}

/// The config of one session of a run: explicit endpoints only.
fn config(role: Role, endpoint: &str) -> Result<Config, OpenError> {
    let mut config = Config::default();
    set(&mut config, "mode", &format!("{:?}", role.mode()))?;
    let endpoints = format!("[{endpoint:?}]");
    let (listen, connect) = match role {
        Role::Router => (endpoints.as_str(), "[]"),
        Role::Client => ("[]", endpoints.as_str()),
    };
    set(&mut config, "listen/endpoints", listen)?;
    set(&mut config, "connect/endpoints", connect)?;
    // Nobody is found but the endpoint: a run never meets another run or
    // a stray Zenoh program on the network.
    set(&mut config, "scouting/multicast/enabled", "false")?;
    set(&mut config, "scouting/gossip/enabled", "false")?;
    // No timestamps: nothing reads them, and a router would stamp every
    // sample it forwards.
    set(&mut config, "timestamping/enabled", "false")?;
    Ok(config)
}

/// Opens a session of `role` on `endpoint`.
fn open(role: Role, endpoint: &str) -> Result<Session, OpenError> {
    ::zenoh::open(config(role, endpoint)?)
        .wait()
        .map_err(|e| OpenError::Session {
            mode: role.mode(),
            endpoint: endpoint.to_owned(),
            reason: e.to_string(),
        })
}

/// An endpoint on 127.0.0.1 with a port that was free a moment ago (the
/// kernel's pick). Another program may take it before the router listens:
/// [`router::Router::open`] then tries another.
fn free_endpoint() -> Result<String, OpenError> {
    let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(OpenError::Port)?;
    let port = listener.local_addr().map_err(OpenError::Port)?.port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// Whether `value` is a TCP endpoint, `tcp/HOST:PORT`: HOST an IPv4
/// address, a bracketed IPv6 one or a name (a swarm across machines, issue
/// 14), PORT 1-65535.
pub fn is_tcp_endpoint(value: &str) -> bool {
    let Some((host, port)) = value.strip_prefix("tcp/").and_then(|a| a.rsplit_once(':')) else {
        return false;
    };
    let host_ok = match host.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
        Some(v6) => v6.parse::<std::net::Ipv6Addr>().is_ok(),
        None => {
            !host.is_empty()
                && host
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '.' || c == '-')
        }
    };
    host_ok && port.parse::<u16>().is_ok_and(|p| p > 0)
}

/// Whether `value` looks like the endpoint a router hands out.
fn check_endpoint(var: &'static str, value: &str) -> Result<(), OpenError> {
    if is_tcp_endpoint(value) {
        Ok(())
    } else {
        Err(OpenError::Endpoint {
            var,
            value: value.to_owned(),
        })
    }
}

/// Checks that a service name is a Zenoh key expression (no wildcard, no
/// empty chunk), so a message can never land on a key it was not sent to.
fn key(name: &str) -> Result<::zenoh::key_expr::KeyExpr<'static>, OpenError> {
    let ke = ::zenoh::key_expr::KeyExpr::try_from(name.to_owned()).map_err(|e| OpenError::Key {
        key: name.to_owned(),
        reason: e.to_string(),
    })?;
    if ke.as_str().contains(['*', '$']) {
        return Err(OpenError::Key {
            key: name.to_owned(),
            reason: "a wildcard".into(),
        });
    }
    Ok(ke)
}

/// A key expression that may hold wildcards (a liveliness subscription).
fn key_pattern(name: &str) -> Result<::zenoh::key_expr::KeyExpr<'static>, OpenError> {
    ::zenoh::key_expr::KeyExpr::try_from(name.to_owned()).map_err(|e| OpenError::Key {
        key: name.to_owned(),
        reason: e.to_string(),
    })
}

/// Declares this session's liveliness token on `name`: it disappears for
/// every subscriber when the session closes or its lease runs out (the
/// process died, or its host cannot be reached for a lease, 10 s).
fn token(session: &Session, name: &str) -> Result<LivelinessToken, OpenError> {
    session
        .liveliness()
        .declare_token(key(name)?)
        .wait()
        .map_err(|e| OpenError::Declare {
            what: "liveliness token",
            key: name.to_owned(),
            reason: e.to_string(),
        })
}

/// Watches the liveliness tokens matching `name`: `each(key, alive)` for
/// every token that appears (`true`, those already there included) or
/// disappears (`false`).
fn watch(
    session: &Session,
    name: &str,
    each: impl Fn(&str, bool) + Send + Sync + 'static,
) -> Result<::zenoh::pubsub::Subscriber<()>, OpenError> {
    session
        .liveliness()
        .declare_subscriber(key_pattern(name)?)
        .history(true)
        .callback(move |sample| {
            each(
                sample.key_expr().as_str(),
                sample.kind() == ::zenoh::sample::SampleKind::Put,
            )
        })
        .wait()
        .map_err(|e| OpenError::Declare {
            what: "liveliness subscriber",
            key: name.to_owned(),
            reason: e.to_string(),
        })
}

/// A publisher on one key with the backend's QoS: reliable, blocking,
/// express.
struct Outlet {
    publisher: Publisher<'static>,
    key: String,
}

impl Outlet {
    fn declare(session: &Session, name: &str) -> Result<Self, OpenError> {
        let publisher = session
            .declare_publisher(key(name)?)
            .congestion_control(CongestionControl::Block)
            .priority(Priority::Data)
            .express(true)
            .wait()
            .map_err(|e| OpenError::Declare {
                what: "publisher",
                key: name.to_owned(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            publisher,
            key: name.to_owned(),
        })
    }

    /// Hands `bytes` to Zenoh (a copy: the caller keeps its buffer). Blocks
    /// while the link's queue is full.
    fn send(&self, bytes: &[u8]) -> Result<(), PublishError> {
        self.publisher
            .put(bytes.to_vec())
            .wait()
            .map_err(|e| PublishError {
                key: self.key.clone(),
                len: bytes.len(),
                reason: e.to_string(),
            })
    }
}

/// Declares a subscriber on `name` whose callback gets each sample's bytes
/// (copied into one `Vec`, whatever Zenoh's fragments were).
fn subscribe(
    session: &Session,
    name: &str,
    each: impl Fn(Vec<u8>) + Send + Sync + 'static,
) -> Result<::zenoh::pubsub::Subscriber<()>, OpenError> {
    session
        .declare_subscriber(key(name)?)
        .callback(move |sample| each(sample.payload().to_bytes().into_owned()))
        .wait()
        .map_err(|e| OpenError::Declare {
            what: "subscriber",
            key: name.to_owned(),
            reason: e.to_string(),
        })
}

#[cfg(test)]
#[path = "zenoh/tests.rs"]
mod tests;
