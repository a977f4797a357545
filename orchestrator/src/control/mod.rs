//! Live control of a running swarm: a Unix socket in the run folder, one
//! request and one reply per connection (`swarm ctl` is the client).

pub mod client;
pub mod frame;
pub mod server;

use std::path::{Path, PathBuf};

/// The control socket of the run recorded in `run_dir`.
pub fn socket_path(run_dir: &Path) -> PathBuf {
    run_dir.join("control.sock")
}
