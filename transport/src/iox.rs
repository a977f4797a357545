//! iceoryx2 plumbing shared by agents and the orchestrator: one place that
//! sizes every service from the swarm size, because the process that creates
//! a service fixes its capacities and every opener must ask for the same.
//! (iceoryx2's defaults - 8 subscribers, 20 nodes - break a 9-agent mesh.)
//!
//! What a 64-agent mesh cost with iceoryx2's defaults, and what is set
//! here instead (measured, docs in scripts/scale.sh):
//! - every service open listed and read every node of the service to look
//!   for dead ones (O(N) per open, O(N^3) for the swarm): off; a node's
//!   creation still cleans up dead nodes, and the orchestrator does at the
//!   end of a run;
//! - the node and service files lived on `/tmp` (ext4 here): a per-run
//!   folder on tmpfs instead ([`run_root`]);
//! - every subscriber kept room for 128 expired connections (480 KiB of
//!   heap each) and every connection to a dynamically growing publisher a
//!   table of 255 segments (290 KiB): [`SPARE`] expired connections, and
//!   [`Outbox`], a fixed-size publisher that is replaced by a bigger one
//!   when a message outgrows it;
//! - a publisher preallocated subscribers x (buffer + 2) samples, all of
//!   them zeroed at creation: [`Outbox`] holds buffer + 2
//!   ([`outbox_samples`]).

use std::collections::VecDeque;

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
pub const SPARE: usize = 4;

/// Where every run keeps its node and service files, one folder per run
/// ([`run_root`]): on tmpfs, beside the shared-memory segments.
pub const ROOT: &str = "/dev/shm/swarm-iceoryx2";

/// The smallest sample an [`Outbox`] starts with.
const MIN_SLICE: usize = 4096;

/// The iceoryx2 root folder of run `swarm`. Its name is the bare swarm id,
/// without the resource prefix, so that a search for the prefix finds the
/// files inside it rather than stopping at the folder.
pub fn run_root(swarm: SwarmId) -> String {
    format!("{ROOT}/{swarm}")
}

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
    let root = run_root(swarm);
    config.global.set_root_path(&Path::new(root.as_bytes()).map_err(|e| SetupError::Config(format!("{e:?}")))?);
    config.global.service.cleanup_dead_nodes_on_open = false;
    config.defaults.publish_subscribe.subscriber_expired_connection_buffer = SPARE;
    Ok(config)
}

/// The config runs had before [`run_root`]: iceoryx2's default root
/// (`/tmp/iceoryx2`), so that `swarm clean` can still judge their runs.
pub fn legacy_config(swarm: SwarmId) -> Result<Config, SetupError> {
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
        .max_publishers(max_publishers(limits))
        .max_subscribers(subscribers + SPARE)
        .max_nodes(n_agents + 1 + SPARE)
        .subscriber_max_buffer_size(limits.subscriber_buffer as usize)
        // [`drain`] holds one sample at a time, and only while copying it.
        .subscriber_max_borrowed_samples(1)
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

/// A growing publisher on any service, for injectors and tools that send a
/// few messages (iceoryx2's dynamic segments; agents and the orchestrator
/// use [`Outbox`]).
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
    #[error("cannot replace the publisher on {service} for {len}-byte messages: {reason}")]
    Regrow { service: String, len: usize, reason: String },
}

/// The samples an [`Outbox`] for `subscribers` preallocates: each
/// subscriber's queue holds only the latest `subscriber_buffer` samples
/// (safe overflow gives the oldest back), so those, one being written and
/// one held by a subscriber caught in the middle of its copy. With one
/// subscriber (the orchestrator, or an agent taking commands), which drains
/// at every step, two queued are enough. Running out (stopped processes,
/// a reader far behind) means a replacement, never a lost message.
pub fn outbox_samples(subscribers: usize, limits: &TransportLimits) -> usize {
    let queued = if subscribers <= 1 { 2 } else { limits.subscriber_buffer as usize };
    queued + 2
}

type BytesService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, [u8], ()>;

/// A publisher whose shared memory is fixed-size (one segment, which every
/// subscriber maps with a single view) and no bigger than its largest
/// message needs: a message that does not fit, or a loan that finds every
/// sample still held (subscribers stopped in the middle of a copy), replaces
/// it with a new one. The new one connects to every subscriber when it is
/// created. The old one is kept for `subscriber_buffer` more sends: a
/// subscriber that has not yet connected to it (it connects when it next
/// looks) would lose what it holds if it went at once, and after that many
/// sends its queue would have dropped those samples anyway, as a single
/// publisher's would (so no reader loses more than with one publisher).
/// Each kept one costs every subscriber a connection and a mapped segment
/// until it goes: descriptors grow for a few steps while messages grow.
pub struct Outbox {
    service: BytesService,
    name: String,
    /// Samples to preallocate ([`outbox_samples`]).
    samples: usize,
    /// Sends a replaced publisher is kept for.
    keep: usize,
    slice: usize,
    publisher: Option<BytesPublisher>,
    /// Replaced publishers, oldest first, with the sends left to them.
    retired: VecDeque<(BytesPublisher, usize)>,
}

/// Publishers a service must admit: an outbox's current one and up to
/// `subscriber_buffer` replaced ones, and [`SPARE`] for others (a restarted
/// agent's predecessor not yet cleaned up, an injector).
fn max_publishers(limits: &TransportLimits) -> usize {
    limits.subscriber_buffer as usize + 1 + SPARE
}

impl Outbox {
    /// Opens (or creates) the service and its first publisher.
    pub fn open(
        node: &Node<Svc>,
        name: &str,
        n_agents: usize,
        subscribers: usize,
        limits: &TransportLimits,
    ) -> Result<Self, SetupError> {
        let service = bytes_service(node, name, n_agents, subscribers, limits)?;
        let mut outbox = Self {
            service,
            name: name.to_owned(),
            samples: outbox_samples(subscribers, limits),
            keep: limits.subscriber_buffer as usize,
            slice: MIN_SLICE,
            publisher: None,
            retired: VecDeque::new(),
        };
        outbox.replace(MIN_SLICE).map_err(|e| port_error(name, e))?;
        Ok(outbox)
    }

    fn replace(&mut self, slice: usize) -> Result<(), String> {
        if let Some(old) = self.publisher.take() {
            self.retired.push_back((old, self.keep));
        }
        // Never more than the service admits (only a loan failing at every
        // send, with every subscriber stopped mid-copy, gets here).
        while self.retired.len() > self.keep {
            self.retired.pop_front();
        }
        let samples = self.samples;
        let publisher = self
            .service
            .publisher_builder()
            .initial_max_slice_len(slice)
            .allocation_strategy(AllocationStrategy::Static)
            .max_loaned_samples(1)
            .override_sample_preallocation(move |_| samples)
            .create()
            .map_err(|e| format!("{e:?}"))?;
        self.slice = slice;
        self.publisher = Some(publisher);
        Ok(())
    }

    fn current(&self) -> Result<&BytesPublisher, SendError> {
        self.publisher.as_ref().ok_or_else(|| SendError::Send(format!("no publisher on {}", self.name)))
    }

    /// Copies `bytes` into shared memory and delivers them to every
    /// subscriber.
    pub fn send(&mut self, bytes: &[u8]) -> Result<(), SendError> {
        let regrow = |this: &mut Self, slice: usize| {
            this.replace(slice).map_err(|reason| SendError::Regrow { service: this.name.clone(), len: bytes.len(), reason })
        };
        if bytes.len() > self.slice || self.publisher.is_none() {
            regrow(self, bytes.len().next_power_of_two().max(MIN_SLICE))?;
        }
        let sent = match send_bytes(self.current()?, bytes) {
            Err(SendError::Loan { .. }) => {
                regrow(self, self.slice)?;
                send_bytes(self.current()?, bytes)
            }
            other => other,
        };
        for (_, left) in &mut self.retired {
            *left = left.saturating_sub(1);
        }
        self.retired.retain(|(_, left)| *left > 0);
        sent
    }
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
    drain_in_place(subscriber, |bytes| each(bytes.to_vec()));
}

/// [`drain`], each sample's bytes lent in place, in shared memory: what
/// `each` does not copy is never copied.
pub fn drain_in_place(subscriber: &BytesSubscriber, mut each: impl FnMut(&[u8])) {
    loop {
        match subscriber.receive() {
            Ok(Some(sample)) => each(sample.payload()),
            Ok(None) => break,
            Err(e) => {
                tracing::warn!("receive failed: {e:?}");
                break;
            }
        }
    }
}
