//! The orchestrator side: accept connections on the run's socket and hand
//! each request to the clock, which answers between steps.

use std::path::{Path, PathBuf};
use std::sync::mpsc::Sender;

use protocol::control::{ControlReply, ControlRequest};
use protocol::{decode, encode};
use tokio::net::{UnixListener, UnixStream};
use tokio::sync::oneshot;
use tracing::debug;

use super::frame::tokio_io;
use crate::supervise::ClockInput;

/// Listens until dropped; removes the socket file then.
pub struct Server {
    path: PathBuf,
    task: tokio::task::JoinHandle<()>,
}

impl Server {
    pub fn start(run_dir: &Path, clock: Sender<ClockInput>) -> std::io::Result<Self> {
        let path = super::socket_path(run_dir);
        let _ = std::fs::remove_file(&path);
        let listener = UnixListener::bind(&path)?;
        let task = tokio::spawn(async move {
            while let Ok((stream, _)) = listener.accept().await {
                tokio::spawn(serve(stream, clock.clone()));
            }
        });
        Ok(Self { path, task })
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.task.abort();
        let _ = std::fs::remove_file(&self.path);
    }
}

async fn serve(mut stream: UnixStream, clock: Sender<ClockInput>) {
    let reply = match tokio_io::read(&mut stream).await.map(|b| decode::<ControlRequest>(&b)) {
        Ok(Ok(request)) => {
            let (tx, rx) = oneshot::channel();
            if clock.send(ClockInput::Control { action: request.action, reply: tx }).is_err() {
                ControlReply::Refused { reason: "the run is finishing".into() }
            } else {
                rx.await.unwrap_or(ControlReply::Refused { reason: "the run finished first".into() })
            }
        }
        Ok(Err(e)) => ControlReply::Refused { reason: format!("undecodable request: {e}") },
        Err(e) => {
            debug!("control connection dropped: {e}");
            return;
        }
    };
    let _ = tokio_io::write(&mut stream, &encode(&reply)).await;
}
