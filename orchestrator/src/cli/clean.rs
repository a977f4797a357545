//! `swarm clean`.

use anyhow::Result;

/// Remove what dead runs left in shared memory (`/dev/shm`, `/tmp/iceoryx2`).
/// Resources of runs that are still alive are left alone.
#[derive(clap::Args)]
pub struct Args {}

pub fn main(_args: &Args) -> Result<()> {
    let report = transport::clean::clean_dead_runs()?;
    println!("{report}");
    Ok(())
}
