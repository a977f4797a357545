//! Finding and removing what dead runs left in shared memory. Every
//! iceoryx2 file of a run carries the prefix `swarm_<id>_`, so leftovers
//! are found by name; a run counts as dead when none of its nodes belongs
//! to a living process.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::iox;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use protocol::SwarmId;

/// Where iceoryx2 keeps its files.
const ROOTS: [&str; 2] = ["/dev/shm", "/tmp/iceoryx2"];

#[derive(Debug, thiserror::Error)]
pub enum CleanError {
    #[error("cannot inspect run {swarm}: {reason}")]
    Inspect { swarm: SwarmId, reason: String },
}

#[derive(Debug, Default)]
pub struct CleanReport {
    pub runs_removed: Vec<SwarmId>,
    pub runs_alive: Vec<SwarmId>,
    pub files_removed: usize,
}

impl fmt::Display for CleanReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "removed {} file(s) of {} dead run(s); {} run(s) still alive left alone",
            self.files_removed,
            self.runs_removed.len(),
            self.runs_alive.len()
        )
    }
}

/// Every file under the iceoryx2 roots whose name carries a run prefix.
fn run_files() -> Vec<(SwarmId, PathBuf)> {
    let mut out = Vec::new();
    for root in ROOTS {
        walk(Path::new(root), &mut out);
    }
    out
}

fn walk(dir: &Path, out: &mut Vec<(SwarmId, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(id) = parse_prefix(&name) {
            out.push((id, path));
        } else if entry.file_type().is_ok_and(|t| t.is_dir()) {
            walk(&path, out);
        }
    }
}

/// `swarm_<16 hex>_...` -> the swarm id.
fn parse_prefix(name: &str) -> Option<SwarmId> {
    let rest = name.strip_prefix("swarm_")?;
    let hex = rest.get(..16)?;
    if rest.as_bytes().get(16) != Some(&b'_') {
        return None;
    }
    u64::from_str_radix(hex, 16).ok().map(SwarmId)
}

/// The swarm ids that have files on this machine.
pub fn runs_present() -> BTreeSet<SwarmId> {
    run_files().into_iter().map(|(id, _)| id).collect()
}

/// Files of run `swarm` still on this machine.
pub fn files_of(swarm: SwarmId) -> Vec<PathBuf> {
    run_files().into_iter().filter(|(id, _)| *id == swarm).map(|(_, p)| p).collect()
}

/// Whether any node of `swarm` belongs to a living process, after letting
/// iceoryx2 clean up the dead ones.
fn alive(swarm: SwarmId) -> Result<bool, CleanError> {
    let inspect = |reason: String| CleanError::Inspect { swarm, reason };
    let node = iox::node(swarm, "swarm-clean", SignalHandlingMode::Disabled).map_err(|e| inspect(e.to_string()))?;
    let _ = node.try_cleanup_dead_nodes();
    let mut others = 0;
    let me = *node.id();
    let config = node.config().clone();
    Node::<iox::Svc>::list(&config, |state| {
        if let NodeState::Alive(view) = &state {
            if view.id() != &me {
                others += 1;
            }
        }
        CallbackProgression::Continue
    })
    .map_err(|e| inspect(format!("{e:?}")))?;
    Ok(others > 0)
}

/// Removes every file of run `swarm`; returns how many went. Call it only
/// when no process of the run is left: some iceoryx2 files (the node
/// registry's management segment) are never removed by the last process.
pub fn remove_run(swarm: SwarmId) -> usize {
    files_of(swarm)
        .into_iter()
        .filter(|path| if path.is_dir() { std::fs::remove_dir_all(path) } else { std::fs::remove_file(path) }.is_ok())
        .count()
}

/// Removes every file of runs with no living node.
pub fn clean_dead_runs() -> Result<CleanReport, CleanError> {
    let mut report = CleanReport::default();
    for swarm in runs_present() {
        let before = files_of(swarm).len();
        // Asking iceoryx2 first removes what it knows of the dead nodes.
        if alive(swarm)? {
            report.runs_alive.push(swarm);
            continue;
        }
        remove_run(swarm);
        report.files_removed += before.saturating_sub(files_of(swarm).len());
        report.runs_removed.push(swarm);
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_parsed_strictly() {
        assert_eq!(parse_prefix("swarm_00000000000000ff_abc"), Some(SwarmId(255)));
        assert_eq!(parse_prefix("swarm_00000000000000ff"), None);
        assert_eq!(parse_prefix("swarm_zz000000000000ff_x"), None);
        assert_eq!(parse_prefix("iox2_something"), None);
    }
}
