//! The `swarm ctl` side: send one request, wait for its reply.

use std::os::unix::net::UnixStream;
use std::path::Path;
use std::time::Duration;

use protocol::control::{Action, ControlReply, ControlRequest};
use protocol::{decode, encode};

use super::frame::{self, FrameError};

#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("no swarm is running in {dir} (cannot connect to {socket}: {source})")]
    Connect { dir: String, socket: String, source: std::io::Error },
    #[error(transparent)]
    Frame(#[from] FrameError),
}

/// How long to wait for the orchestrator's answer (it answers between
/// steps, so a paused or slow step can take a while).
const REPLY_TIMEOUT: Duration = Duration::from_secs(30);

pub fn send(run_dir: &Path, action: Action) -> Result<ControlReply, ClientError> {
    let socket = super::socket_path(run_dir);
    let mut stream = UnixStream::connect(&socket).map_err(|source| ClientError::Connect {
        dir: run_dir.display().to_string(),
        socket: socket.display().to_string(),
        source,
    })?;
    stream.set_read_timeout(Some(REPLY_TIMEOUT)).map_err(FrameError::Io)?;
    frame::write(&mut stream, &encode(&ControlRequest { action }))?;
    let bytes = frame::read(&mut stream)?;
    Ok(decode::<ControlReply>(&bytes).map_err(FrameError::Decode)?)
}
