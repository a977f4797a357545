//! `swarm clean`.

use anyhow::{bail, Result};

/// Remove what dead runs left in shared memory (`/dev/shm`, `/tmp/iceoryx2`).
/// Resources of runs that are still alive are left alone. Each run is
/// cleaned on its own; one that cannot be is named with the reason, the
/// others are cleaned anyway, and the exit status is then non-zero.
#[derive(clap::Args)]
pub struct Args {}

pub fn main(_args: &Args) -> Result<()> {
    let report = transport::clean::clean_dead_runs();
    println!("{report}");
    if report.failed.is_empty() {
        return Ok(());
    }
    for failure in &report.failed {
        let swarm = failure.swarm();
        eprintln!("swarm clean: {failure}");
        eprintln!("  (once no process of run {swarm} is left, its files can go by hand: swarm_{swarm}_* under /dev/shm and /tmp/iceoryx2)");
    }
    let names: Vec<String> = report.failed.iter().map(|f| f.swarm().to_string()).collect();
    bail!("{} run(s) could not be cleaned: {}", names.len(), names.join(", "))
}
