//! One CB hop over iceoryx2 and over Zenoh (issue 14): agent 0 broadcasts
//! its buffer, agent 1 (a thread of this process, with ports of its own)
//! takes it and broadcasts it back, agent 0 takes that. One iteration is
//! that round trip, so a hop is half of it; criterion's throughput is the
//! bytes of both hops per second with one message in flight. Sizes: a
//! LIFO CB of ring6 (about 200 bytes), a FIFO window of a long run (4 KiB),
//! and a CbDF round's whole 100 x 100 PDF (80 KB).
//!
//!     cargo bench -p transport --features zenoh --bench hop
//!
//! Over Zenoh both agents are clients of a router in this process on
//! 127.0.0.1, as in `swarm run --transport zenoh`: each hop is two TCP
//! legs through the router.

use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::SwarmId;
use transport::ports::IoxPorts;
use transport::zenoh::agent::ZenohPorts;
use transport::zenoh::router::Router;
use transport::Transport;

const SIZES: [usize; 3] = [200, 4096, 80_000];
const STOP: &[u8] = b"stop";
const WAIT: Duration = Duration::from_secs(10);

fn limits() -> TransportLimits {
    TransportLimits {
        max_message_bytes: 1 << 20,
        subscriber_buffer: 4,
    }
}

fn never() -> bool {
    false
}

/// Waits for the next peer message and returns its bytes.
fn take(ports: &mut dyn Transport) -> Vec<u8> {
    let deadline = Instant::now() + WAIT;
    loop {
        if let Some(a) = ports.drain_peers().into_iter().next() {
            return a.bytes;
        }
        assert!(Instant::now() < deadline, "no message within {WAIT:?}");
        ports.wait_peers(Duration::from_millis(100));
    }
}

/// Agent 1: sends back whatever comes, until [`STOP`].
fn echo(mut ports: Box<dyn Transport>, ready: mpsc::Sender<()>) {
    let _ = ready.send(());
    loop {
        let bytes = take(ports.as_mut());
        if bytes == STOP {
            return;
        }
        ports.broadcast(&bytes).unwrap();
        ports.wake_peers(&[0]).unwrap();
    }
}

/// Until the first round trip makes it (a subscription young enough to
/// miss the first sends).
fn connect(ports: &mut dyn Transport) {
    for _ in 0..200 {
        ports.broadcast(b"hello").unwrap();
        ports.wake_peers(&[1]).unwrap();
        ports.wait_peers(Duration::from_millis(50));
        if !ports.drain_peers().is_empty() {
            thread::sleep(Duration::from_millis(100));
            let _ = ports.drain_peers();
            return;
        }
    }
    panic!("the echo never answered");
}

fn round_trips(c: &mut Criterion, name: &str, mut me: Box<dyn Transport>) {
    connect(me.as_mut());
    let mut group = c.benchmark_group(format!("hop/{name}"));
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for size in SIZES {
        let bytes: Vec<u8> = (0..size).map(|i| (i % 251) as u8).collect();
        group.throughput(Throughput::Bytes(2 * size as u64));
        group.bench_with_input(BenchmarkId::from_parameter(size), &bytes, |b, bytes| {
            b.iter(|| {
                me.broadcast(bytes).unwrap();
                me.wake_peers(&[1]).unwrap();
                assert_eq!(take(me.as_mut()).len(), bytes.len());
            })
        });
    }
    group.finish();
    me.broadcast(STOP).unwrap();
    me.wake_peers(&[1]).unwrap();
}

fn iox(c: &mut Criterion) {
    let swarm = SwarmId(0xbe_0001 ^ u64::from(std::process::id()) << 24);
    let (ready, up) = mpsc::channel();
    let peer = thread::spawn(move || {
        echo(
            Box::new(IoxPorts::open(swarm, 1, 2, &limits()).unwrap()),
            ready,
        )
    });
    up.recv().unwrap();
    let me = Box::new(IoxPorts::open(swarm, 0, 2, &limits()).unwrap());
    round_trips(c, "iox", me);
    peer.join().unwrap();
    transport::clean::remove_run(swarm);
}

fn zenoh(c: &mut Criterion) {
    let swarm = SwarmId(0xbe_0002 ^ u64::from(std::process::id()) << 24);
    let router = Router::open(swarm, 2).unwrap();
    let endpoint = router.endpoint().to_owned();
    let (ready, up) = mpsc::channel();
    let at = endpoint.clone();
    let peer = thread::spawn(move || {
        echo(
            Box::new(ZenohPorts::open(swarm, 1, 2, &at, never).unwrap()),
            ready,
        )
    });
    up.recv().unwrap();
    let me = Box::new(ZenohPorts::open(swarm, 0, 2, &endpoint, never).unwrap());
    round_trips(c, "zenoh", me);
    peer.join().unwrap();
}

criterion_group!(benches, iox, zenoh);
criterion_main!(benches);
