//! The orchestrator side: accept connections on the run's socket and hand
//! each request to the clock, which answers between steps.
//!
//! Only the run's owner may steer it, and no client can wear it down:
//! - the socket is mode 0600 whatever the umask, and each peer's uid is
//!   checked (`SO_PEERCRED`): the socket's owner or root, nobody else;
//! - an accept that fails (out of file descriptors, ...) is logged and
//!   retried after a short pause, never the end of the loop;
//! - a request must come whole within [`Limits::request_deadline`] and be
//!   at most [`MAX_REQUEST`] bytes, refused on its length prefix;
//! - at most [`Limits::connections`] are served at once. At the cap, the
//!   oldest connection still waiting for its request is closed to make
//!   room, so idle ones cannot lock `swarm ctl` out (closing the newest
//!   would, and so would queueing behind them until their deadlines).

use std::collections::BTreeMap;
use std::future::Future;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use protocol::control::{ControlReply, ControlRequest};
use protocol::{decode, encode};
use tokio::net::{UnixListener, UnixStream};
use tokio::sync::oneshot;
use tracing::{debug, warn};

use super::frame::{self, tokio_io, FrameError, MAX_REQUEST};
use crate::supervise::ClockInput;

/// What the server allows each connection, and how many at once.
#[derive(Debug, Clone)]
pub struct Limits {
    pub connections: usize,
    /// From accept to the last byte of the request.
    pub request_deadline: Duration,
    /// For writing the reply to a client that does not read it.
    pub reply_deadline: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            connections: 64,
            request_deadline: Duration::from_secs(2),
            reply_deadline: Duration::from_secs(5),
        }
    }
}

/// Pauses after a failed accept, doubling from the first to the last.
const ACCEPT_PAUSE_FIRST: Duration = Duration::from_millis(10);
const ACCEPT_PAUSE_LAST: Duration = Duration::from_millis(250);

/// Listens until dropped; removes the socket file then.
pub struct Server {
    path: PathBuf,
    task: tokio::task::JoinHandle<()>,
}

impl Server {
    pub fn start(run_dir: &Path, clock: Sender<ClockInput>) -> std::io::Result<Self> {
        Self::start_with(run_dir, clock, Limits::default())
    }

    pub fn start_with(run_dir: &Path, clock: Sender<ClockInput>, limits: Limits) -> std::io::Result<Self> {
        let path = super::socket_path(run_dir);
        let listener = bind_private(&path)?;
        listener.set_nonblocking(true)?;
        let listener = UnixListener::from_std(listener)?;
        // The socket was created by this process: its owner is who we run as.
        let owner = std::fs::symlink_metadata(&path)?.uid();
        let table = Arc::new(Mutex::new(Table::new(limits.connections)));
        let task = tokio::spawn(accept_loop(listener, move |stream| {
            admit(stream, owner, &table, &clock, &limits);
        }));
        Ok(Self { path, task })
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.task.abort();
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Binds the socket where nobody else can reach it yet: in a fresh 0700
/// folder beside `path`, chmod 0600 there, then renamed into place. Bound
/// at `path` and chmod-ed after, it would have the umask's mode for a
/// moment (0777 under umask 000); a private umask would be the whole
/// process's, whose other threads are writing the record meanwhile.
fn bind_private(path: &Path) -> std::io::Result<std::os::unix::net::UnixListener> {
    let _ = std::fs::remove_file(path);
    let dir = path.parent().unwrap_or(Path::new("."));
    // Short: a socket's path has at most 107 bytes, and this one must fit
    // wherever `control.sock` does.
    let private = dir.join(format!(".c{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&private);
    std::fs::DirBuilder::new().mode(0o700).create(&private)?;
    let bound = private.join("s");
    let listener = std::os::unix::net::UnixListener::bind(&bound).and_then(|listener| {
        std::fs::set_permissions(&bound, std::fs::Permissions::from_mode(0o600))?;
        std::fs::rename(&bound, path)?;
        Ok(listener)
    });
    let _ = std::fs::remove_dir_all(&private);
    listener
}

/// Where connections come from (a trait so the loop can be tested with
/// failures no real listener gives on demand).
trait Accept {
    fn next_connection(&mut self) -> impl Future<Output = std::io::Result<UnixStream>> + Send;
}

impl Accept for UnixListener {
    async fn next_connection(&mut self) -> std::io::Result<UnixStream> {
        self.accept().await.map(|(stream, _)| stream)
    }
}

/// Accepts for as long as the server lives. A failure (EMFILE when the
/// process is out of descriptors, ECONNABORTED, ...) leaves the pending
/// connection in the backlog, so the loop pauses before trying again
/// rather than spinning; the first failure of a streak is a warning.
async fn accept_loop(mut listener: impl Accept, mut admit: impl FnMut(UnixStream)) {
    let mut pause = ACCEPT_PAUSE_FIRST;
    let mut failures = 0u64;
    loop {
        match listener.next_connection().await {
            Ok(stream) => {
                if failures > 0 {
                    warn!(failures, "control socket: accepting again");
                    failures = 0;
                    pause = ACCEPT_PAUSE_FIRST;
                }
                admit(stream);
                // Let the connection just admitted read its request before
                // a burst of others can push it out of the table.
                tokio::task::yield_now().await;
            }
            Err(e) => {
                if failures == 0 {
                    warn!("control socket: accept failed ({e}); retrying");
                } else {
                    debug!("control socket: accept failed again ({e})");
                }
                failures += 1;
                tokio::time::sleep(pause).await;
                pause = (pause * 2).min(ACCEPT_PAUSE_LAST);
            }
        }
    }
}

/// The connections being served. Each waits for its request (and may be
/// closed to make room) or for the clock's answer (and is left alone: the
/// clock answers every request between steps).
struct Table {
    cap: usize,
    next: u64,
    /// By age: the oldest first. The sender closes that connection.
    waiting: BTreeMap<u64, oneshot::Sender<()>>,
    answering: usize,
}

impl Table {
    fn new(cap: usize) -> Self {
        Table { cap: cap.max(1), next: 0, waiting: BTreeMap::new(), answering: 0 }
    }

    /// A place for a new connection: a free one, or that of the oldest
    /// connection still waiting for its request, which is told to close.
    /// `None` when every place holds a request the clock has not answered.
    fn enter(&mut self) -> Option<(u64, oneshot::Receiver<()>)> {
        if self.waiting.len() + self.answering >= self.cap {
            let (_, close) = self.waiting.pop_first()?;
            let _ = close.send(());
        }
        let id = self.next;
        self.next += 1;
        let (close, closed) = oneshot::channel();
        self.waiting.insert(id, close);
        Some((id, closed))
    }

    /// `id`'s request is in: its place is no longer up for the taking.
    /// False if it was taken meanwhile.
    fn answering(&mut self, id: u64) -> bool {
        let was_waiting = self.waiting.remove(&id).is_some();
        self.answering += usize::from(was_waiting);
        was_waiting
    }

    fn leave(&mut self, id: u64, answering: bool) {
        if answering {
            self.answering = self.answering.saturating_sub(1);
        } else {
            self.waiting.remove(&id);
        }
    }
}

/// A connection's place in the table, given back when the connection ends.
struct Place {
    table: Arc<Mutex<Table>>,
    id: u64,
    answering: bool,
}

impl Place {
    fn lock(&self) -> std::sync::MutexGuard<'_, Table> {
        // The table is consistent after every statement; a panic while
        // holding it leaves nothing to repair.
        self.table.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn start_answering(&mut self) -> bool {
        let answering = self.lock().answering(self.id);
        self.answering = answering;
        answering
    }
}

impl Drop for Place {
    fn drop(&mut self) {
        let (id, answering) = (self.id, self.answering);
        self.lock().leave(id, answering);
    }
}

/// Who may steer the run: the socket's owner, and root.
fn check_peer(stream: &UnixStream, owner: u32) -> Result<(), String> {
    let cred = stream.peer_cred().map_err(|e| format!("cannot tell who connected: {e}"))?;
    let who = if owner == 0 { "root".to_owned() } else { format!("uid {owner} and root") };
    match cred.uid() {
        uid if uid == owner || uid == 0 => Ok(()),
        uid => Err(format!("uid {uid} may not control this run (only {who} may)")),
    }
}

fn admit(stream: UnixStream, owner: u32, table: &Arc<Mutex<Table>>, clock: &Sender<ClockInput>, limits: &Limits) {
    if let Err(reason) = check_peer(&stream, owner) {
        warn!("control socket: refused a connection: {reason}");
        // Told why, in one non-blocking write (a reply this small fits the
        // empty socket buffer), and closed: no place, no task.
        if let Ok(bytes) = frame::framed(&encode(&ControlReply::Refused { reason })) {
            let _ = stream.try_write(&bytes);
        }
        return;
    }
    let entered = table.lock().unwrap_or_else(PoisonError::into_inner).enter();
    let Some((id, closed)) = entered else {
        debug!("control socket: every place holds a request in progress; connection closed");
        return;
    };
    let place = Place { table: Arc::clone(table), id, answering: false };
    tokio::spawn(serve(stream, place, closed, clock.clone(), limits.clone()));
}

async fn serve(
    mut stream: UnixStream,
    mut place: Place,
    closed: oneshot::Receiver<()>,
    clock: Sender<ClockInput>,
    limits: Limits,
) {
    let read = tokio::time::timeout(limits.request_deadline, tokio_io::read(&mut stream, MAX_REQUEST));
    let request = tokio::select! {
        read = read => read,
        // Told to make room (or the table is gone): close.
        _ = closed => {
            debug!("control connection without a request closed to make room");
            return;
        }
    };
    let reply = match request {
        Err(_) => {
            debug!("control connection sent no request within {:?}; closed", limits.request_deadline);
            return;
        }
        // Refused on the length alone; the client hears why.
        Ok(Err(e @ FrameError::TooLarge { .. })) => ControlReply::Refused { reason: format!("request {e}") },
        Ok(Err(e)) => {
            debug!("control connection dropped: {e}");
            return;
        }
        Ok(Ok(bytes)) => {
            if !place.start_answering() {
                return;
            }
            match decode::<ControlRequest>(&bytes) {
                Ok(request) => ask(&clock, request).await,
                Err(e) => ControlReply::Refused { reason: format!("undecodable request: {e}") },
            }
        }
    };
    let _ = tokio::time::timeout(limits.reply_deadline, tokio_io::write(&mut stream, &encode(&reply))).await;
}

/// Hands `request` to the clock and waits for its answer: the one way
/// in for `swarm ctl` and the live page alike.
pub(crate) async fn ask(clock: &Sender<ClockInput>, request: ControlRequest) -> ControlReply {
    let (tx, rx) = oneshot::channel();
    if clock.send(ClockInput::Control { action: request.action, reply: tx }).is_err() {
        return ControlReply::Refused { reason: "the run is finishing".into() };
    }
    rx.await.unwrap_or(ControlReply::Refused { reason: "the run finished first".into() })
}

#[cfg(test)]
#[path = "server_tests.rs"]
mod tests;
