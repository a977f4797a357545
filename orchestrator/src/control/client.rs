//! The `swarm ctl` side: send one request, wait for its reply.

use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::time::Duration;

use protocol::control::{Action, ControlReply, ControlRequest};
use protocol::{decode, encode};

use super::frame::{self, FrameError, MAX_FRAME};

#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("no swarm is running in {dir} (cannot connect to {socket}: {source})")]
    Connect { dir: String, socket: String, source: std::io::Error },
    #[error("the swarm in {dir} does not take connections (none accepted within {waited:?})")]
    ConnectTimeout { dir: String, waited: Duration },
    #[error(transparent)]
    Frame(#[from] FrameError),
}

/// How long to wait for the orchestrator's answer (it answers between
/// steps, so a paused or slow step can take a while).
const REPLY_TIMEOUT: Duration = Duration::from_secs(30);

/// How long a connection may wait in the socket's backlog: a connect
/// blocks while it is full, and an orchestrator that has stopped
/// accepting would hold `swarm ctl` forever.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// Connects in a thread of its own, which is left behind if the connect
/// never returns (std has no connect timeout for Unix sockets; the
/// process ends soon after).
fn connect(socket: PathBuf) -> Option<std::io::Result<UnixStream>> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(UnixStream::connect(&socket));
    });
    rx.recv_timeout(CONNECT_TIMEOUT).ok()
}

pub fn send(run_dir: &Path, action: Action) -> Result<ControlReply, ClientError> {
    let socket = super::socket_path(run_dir);
    let dir = || run_dir.display().to_string();
    let mut stream = match connect(socket.clone()) {
        Some(Ok(stream)) => stream,
        Some(Err(source)) => {
            return Err(ClientError::Connect { dir: dir(), socket: socket.display().to_string(), source })
        }
        None => return Err(ClientError::ConnectTimeout { dir: dir(), waited: CONNECT_TIMEOUT }),
    };
    stream.set_read_timeout(Some(REPLY_TIMEOUT)).map_err(FrameError::Io)?;
    stream.set_write_timeout(Some(REPLY_TIMEOUT)).map_err(FrameError::Io)?;
    // A server that refuses at once (another user) answers and hangs up,
    // maybe before the request is written: its answer still counts.
    let sent = frame::write(&mut stream, &encode(&ControlRequest { action }));
    match frame::read(&mut stream, MAX_FRAME) {
        Ok(bytes) => Ok(decode::<ControlReply>(&bytes).map_err(FrameError::Decode)?),
        Err(read) => Err(sent.err().unwrap_or(read).into()),
    }
}
