//! iceoryx2 plumbing shared by agents and the orchestrator: one place that
//! sizes every service from the swarm size, because the process that creates
//! a service fixes its capacities and every opener must ask for the same.
//! (iceoryx2's defaults - 8 subscribers, 20 nodes - break a 9-agent mesh.)

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::SwarmId;

/// Ports of this process: `ipc::Service` is not `Send`, so each process
/// (or thread) creates its own.
pub type Svc = ipc::Service;
pub type BytesPublisher = Publisher<Svc, [u8], ()>;
pub type BytesSubscriber = Subscriber<Svc, [u8], ()>;

/// Room for processes beyond the swarm: a restarted agent whose dead
/// predecessor is not yet cleaned up, a test's injector, a monitor.
const SPARE: usize = 4;

/// Why an iceoryx2 resource could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("iceoryx2 config: {0}")]
    Config(String),
    #[error("cannot create the iceoryx2 node: {0}")]
    Node(String),
    #[error("cannot open service {service}: {reason}")]
    Service { service: String, reason: String },
    #[error("cannot create a port on {service}: {reason}")]
    Port { service: String, reason: String },
}

fn service_error(service: &str, e: impl std::fmt::Debug) -> SetupError {
    SetupError::Service { service: service.to_owned(), reason: format!("{e:?}") }
}

fn port_error(service: &str, e: impl std::fmt::Debug) -> SetupError {
    SetupError::Port { service: service.to_owned(), reason: format!("{e:?}") }
}

/// The iceoryx2 config of a run: every file it creates in `/dev/shm` and
/// `/tmp/iceoryx2` carries the run's prefix, so parallel runs (and tests)
/// never collide and a dead run's leftovers can be found by name.
pub fn config(swarm: SwarmId) -> Result<Config, SetupError> {
    let mut config = Config::default();
    let prefix = protocol::service::resource_prefix(swarm);
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| SetupError::Config(format!("{e:?}")))?;
    Ok(config)
}

/// A node of this run. `signals` decides whether iceoryx2 installs its own
/// SIGTERM/SIGINT handler: agents let it (a wait then reports the request);
/// the orchestrator leaves signals to tokio.
pub fn node(swarm: SwarmId, name: &str, signals: SignalHandlingMode) -> Result<Node<Svc>, SetupError> {
    let config = config(swarm)?;
    let name = NodeName::new(name).map_err(|e| SetupError::Node(format!("{e:?}")))?;
    NodeBuilder::new()
        .config(&config)
        .name(&name)
        .signal_handling_mode(signals)
        .create::<Svc>()
        .map_err(|e| SetupError::Node(format!("{e:?}")))
}

fn service_name(name: &str) -> Result<ServiceName, SetupError> {
    ServiceName::new(name).map_err(|e| service_error(name, e))
}

/// A byte-slice publish-subscribe service, sized for `n_agents`.
/// `subscribers` is how many processes listen to it in normal operation.
pub fn bytes_service(
    node: &Node<Svc>,
    name: &str,
    n_agents: usize,
    subscribers: usize,
    limits: &TransportLimits,
) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, [u8], ()>, SetupError>
{
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<[u8]>()
        .max_publishers(SPARE)
        .max_subscribers(subscribers + SPARE)
        .max_nodes(n_agents + 1 + SPARE)
        .subscriber_max_buffer_size(limits.subscriber_buffer as usize)
        // No history: a late subscriber would get a publisher's last
        // sample only if the publisher happened to look for new subscribers
        // before its next send, which makes a restarted agent's first step
        // depend on timing. It hears its neighbours from their next send on,
        // like everyone, and never acts on its predecessor's last tick.
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| service_error(name, e))
}

/// An event service with `notifiers` expected notifiers.
pub fn event_service(
    node: &Node<Svc>,
    name: &str,
    n_agents: usize,
    notifiers: usize,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, SetupError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(notifiers + SPARE)
        .max_listeners(SPARE)
        .max_nodes(n_agents + 1 + SPARE)
        .open_or_create()
        .map_err(|e| service_error(name, e))
}

pub fn publisher(
    node: &Node<Svc>,
    name: &str,
    n_agents: usize,
    subscribers: usize,
    limits: &TransportLimits,
) -> Result<BytesPublisher, SetupError> {
    bytes_service(node, name, n_agents, subscribers, limits)?
        .publisher_builder()
        .initial_max_slice_len(4096)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(|e| port_error(name, e))
}

pub fn subscriber(
    node: &Node<Svc>,
    name: &str,
    n_agents: usize,
    subscribers: usize,
    limits: &TransportLimits,
) -> Result<BytesSubscriber, SetupError> {
    bytes_service(node, name, n_agents, subscribers, limits)?
        .subscriber_builder()
        .create()
        .map_err(|e| port_error(name, e))
}

pub fn notifier(
    node: &Node<Svc>,
    name: &str,
    n_agents: usize,
    notifiers: usize,
) -> Result<iceoryx2::port::notifier::Notifier<Svc>, SetupError> {
    event_service(node, name, n_agents, notifiers)?
        .notifier_builder()
        .create()
        .map_err(|e| port_error(name, e))
}

pub fn listener(
    node: &Node<Svc>,
    name: &str,
    n_agents: usize,
    notifiers: usize,
) -> Result<iceoryx2::port::listener::Listener<Svc>, SetupError> {
    event_service(node, name, n_agents, notifiers)?
        .listener_builder()
        .create()
        .map_err(|e| port_error(name, e))
}

/// Why bytes could not be sent.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    #[error("cannot loan {len} bytes: {reason}")]
    Loan { len: usize, reason: String },
    #[error("cannot send: {0}")]
    Send(String),
}

/// Copies `bytes` into shared memory and delivers them to every subscriber.
pub fn send_bytes(publisher: &BytesPublisher, bytes: &[u8]) -> Result<(), SendError> {
    let sample = publisher
        .loan_slice_uninit(bytes.len())
        .map_err(|e| SendError::Loan { len: bytes.len(), reason: format!("{e:?}") })?;
    sample
        .write_from_slice(bytes)
        .send()
        .map(|_| ())
        .map_err(|e| SendError::Send(format!("{e:?}")))
}

/// Takes every sample waiting on `subscriber`, copying each out of shared
/// memory. Receive failures end the drain; the caller counts what it got.
pub fn drain(subscriber: &BytesSubscriber, mut each: impl FnMut(Vec<u8>)) {
    loop {
        match subscriber.receive() {
            Ok(Some(sample)) => each(sample.payload().to_vec()),
            Ok(None) => break,
            Err(e) => {
                tracing::warn!("receive failed: {e:?}");
                break;
            }
        }
    }
}
