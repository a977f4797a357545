use std::collections::VecDeque;
use std::io::ErrorKind;
use std::time::Instant;

use protocol::control::{Action, Status};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

use super::*;

#[test]
fn the_table_makes_room_from_the_oldest_connection_still_waiting() {
    let mut table = Table::new(2);
    let (a, mut a_closed) = table.enter().unwrap();
    let (b, mut b_closed) = table.enter().unwrap();
    assert!(table.answering(b));
    // Full: the oldest waiting one (a) goes; b's request is in, b stays.
    let (c, mut c_closed) = table.enter().unwrap();
    assert_eq!(a_closed.try_recv(), Ok(()));
    assert!(b_closed.try_recv().is_err());
    assert!(!table.answering(a), "a was closed");
    table.leave(a, false);
    assert!(table.answering(c));
    // Both places answering: nothing to take, the newcomer is refused.
    assert!(table.enter().is_none());
    assert!(c_closed.try_recv().is_err());
    table.leave(b, true);
    assert!(table.enter().is_some());
}

/// A listener that gives the results it holds, in order, then nothing.
struct Flaky {
    results: VecDeque<std::io::Result<UnixStream>>,
    _peers: Vec<UnixStream>,
}

impl Accept for Flaky {
    async fn next_connection(&mut self) -> std::io::Result<UnixStream> {
        match self.results.pop_front() {
            Some(r) => r,
            None => std::future::pending().await,
        }
    }
}

#[tokio::test]
async fn the_accept_loop_goes_on_after_errors() {
    let (ours, theirs) = UnixStream::pair().unwrap();
    let mut results: VecDeque<std::io::Result<UnixStream>> = VecDeque::new();
    for _ in 0..3 {
        results.push_back(Err(std::io::Error::from_raw_os_error(24))); // EMFILE
    }
    results.push_back(Err(std::io::Error::from(ErrorKind::ConnectionAborted)));
    results.push_back(Ok(ours));
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let started = Instant::now();
    let task = tokio::spawn(accept_loop(Flaky { results, _peers: vec![theirs] }, move |s| {
        let _ = tx.send(s);
    }));
    let admitted = tokio::time::timeout(Duration::from_secs(5), rx.recv()).await;
    task.abort();
    assert!(matches!(admitted, Ok(Some(_))), "the connection after the errors was never admitted");
    // It paused between tries (10 + 20 + 40 + 80 ms), never spun.
    assert!(started.elapsed() >= Duration::from_millis(150), "{:?}", started.elapsed());
}

/// A scratch run folder and a clock that answers every request with a
/// status, from its own thread like the real one.
fn fixture(name: &str) -> (PathBuf, Sender<ClockInput>) {
    let dir = std::env::temp_dir().join(format!("orchestrator-control-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<ClockInput>();
    std::thread::spawn(move || {
        while let Ok(input) = rx.recv() {
            if let ClockInput::Control { reply, .. } = input {
                let status = Status { step: 7, steps: 10, paused: false, live: vec![0, 1], links_up: vec![(0, 1)] };
                let _ = reply.send(ControlReply::Status(status));
            }
        }
    });
    (dir, tx)
}

async fn request(path: &Path, action: Action) -> ControlReply {
    let mut stream = UnixStream::connect(path).await.unwrap();
    tokio_io::write(&mut stream, &encode(&ControlRequest { action })).await.unwrap();
    decode(&tokio_io::read(&mut stream, frame::MAX_FRAME).await.unwrap()).unwrap()
}

/// Reads until the server closes `stream`; how long that took, or `None`
/// if it was still open after `within`.
async fn closed_within(stream: &mut UnixStream, within: Duration) -> Option<Duration> {
    let start = Instant::now();
    let mut buf = [0u8; 256];
    loop {
        match tokio::time::timeout(within.saturating_sub(start.elapsed()), stream.read(&mut buf)).await {
            Err(_) => return None,
            Ok(Ok(0) | Err(_)) => return Some(start.elapsed()),
            Ok(Ok(_)) => {}
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_server_answers_and_bounds_its_connections() {
    let (dir, clock) = fixture("bounds");
    let limits = Limits { connections: 4, request_deadline: Duration::from_millis(300), ..Limits::default() };
    let server = Server::start_with(&dir, clock, limits).unwrap();
    let path = super::super::socket_path(&dir);
    let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
    assert!(std::fs::read_dir(&dir).unwrap().count() == 1, "the private folder is left over");
    assert!(matches!(request(&path, Action::Status).await, ControlReply::Status(s) if s.step == 7));

    // Silent: closed at the deadline.
    let mut idle = UnixStream::connect(&path).await.unwrap();
    let took = closed_within(&mut idle, Duration::from_secs(5)).await.expect("an idle connection stays open");
    assert!(took >= Duration::from_millis(250) && took < Duration::from_secs(2), "{took:?}");

    // Too large: refused on the length, with the reason.
    let mut big = UnixStream::connect(&path).await.unwrap();
    big.write_all(&(1u32 << 20).to_le_bytes()).await.unwrap();
    let reply: ControlReply = decode(&tokio_io::read(&mut big, frame::MAX_FRAME).await.unwrap()).unwrap();
    assert!(matches!(&reply, ControlReply::Refused { reason } if reason.contains("more than 65536")), "{reply:?}");

    // Twice the cap idle: the status still gets through.
    let mut held = Vec::new();
    for _ in 0..8 {
        held.push(UnixStream::connect(&path).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    let answered = tokio::time::timeout(Duration::from_secs(2), request(&path, Action::Status)).await;
    assert!(matches!(answered, Ok(ControlReply::Status(_))), "{answered:?}");
    // Those beyond the cap were closed at once (made room for newer ones).
    let mut closed = 0;
    for s in &mut held {
        closed += usize::from(closed_within(s, Duration::from_millis(100)).await.is_some());
    }
    assert!(closed >= 4, "only {closed} of 8 idle connections closed before their deadline");

    drop(server);
    assert!(!path.exists(), "the socket outlived the server");
    let _ = std::fs::remove_dir_all(&dir);
}
