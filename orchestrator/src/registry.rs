//! Which swarms are running on this machine, for `swarm list`.
//!
//! Every run writes one small JSON file, `<swarm id>.json`, into a
//! per-user folder while it runs, and removes it when it ends ([`Entry`]
//! is dropped). A run killed with `-9` leaves its file behind; readers
//! skip (and remove) files whose process is gone. The folder is
//! `$SWARM_RUNS_DIR` when set (the tests use their own), else
//! `$XDG_RUNTIME_DIR/swarm-runs`, else `/tmp/swarm-runs-<uid>`; it is made
//! mode 0700, and one owned by another user is not used.

use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The environment variable that moves the registry (tests).
pub const RUNS_DIR_VAR: &str = "SWARM_RUNS_DIR";

/// What a running swarm says of itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    /// The run's swarm id (as in `run.json`).
    pub swarm_id: String,
    /// The record folder, absolute.
    pub run_dir: PathBuf,
    /// The scenario's name.
    pub name: String,
    /// The orchestrator's pid.
    pub pid: u32,
    /// Robots in the scenario.
    pub agents: usize,
    /// Steps asked for.
    pub steps: u32,
    /// Unix seconds at start.
    pub started: u64,
    /// The live view's address (`swarm run --live`), if it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live: Option<String>,
}

/// The registry folder (not made).
pub fn dir() -> PathBuf {
    if let Some(d) = std::env::var_os(RUNS_DIR_VAR).filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_RUNTIME_DIR").filter(|d| !d.is_empty()) {
        return Path::new(&d).join("swarm-runs");
    }
    // SAFETY: getuid has no preconditions and cannot fail.
    let uid = unsafe { libc::getuid() };
    PathBuf::from(format!("/tmp/swarm-runs-{uid}"))
}

/// Makes the folder (0700) and checks that it is ours.
fn ensure(dir: &Path) -> std::io::Result<()> {
    match std::fs::DirBuilder::new().recursive(true).mode(0o700).create(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(e),
    }
    let meta = std::fs::symlink_metadata(dir)?;
    // SAFETY: as above.
    let uid = unsafe { libc::getuid() };
    if !meta.is_dir() || (meta.uid() != uid && uid != 0) {
        return Err(std::io::Error::other(format!("{} is not a folder of this user", dir.display())));
    }
    Ok(())
}

/// A run's entry; removed from the registry when dropped.
pub struct Entry {
    path: PathBuf,
}

impl Entry {
    /// Registers `entry` (written under a hidden name, then renamed).
    pub fn register(entry: &RunEntry) -> std::io::Result<Self> {
        let dir = dir();
        ensure(&dir)?;
        let path = dir.join(format!("{}.json", entry.swarm_id));
        let tmp = dir.join(format!(".{}.json.tmp", entry.swarm_id));
        let text = serde_json::to_string_pretty(entry).map_err(std::io::Error::other)?;
        std::fs::write(&tmp, text)?;
        std::fs::rename(&tmp, &path)?;
        Ok(Self { path })
    }
}

impl Drop for Entry {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether process `pid` is alive (a zombie counts as dead).
pub fn pid_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat.rsplit_once(") ").is_some_and(|(_, rest)| rest.starts_with('Z')),
        Err(_) => false,
    }
}

/// The runs registered in `dir` whose orchestrator is alive, oldest first.
/// Files of dead runs are removed (best effort); unreadable ones skipped.
pub fn running_in(dir: &Path) -> Vec<RunEntry> {
    let Ok(read) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out = Vec::new();
    for file in read.flatten() {
        let path = file.path();
        let name = file.file_name();
        let name = name.to_string_lossy();
        if name.starts_with('.') || !name.ends_with(".json") {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&path) else { continue };
        let Ok(entry) = serde_json::from_str::<RunEntry>(&text) else { continue };
        if pid_alive(entry.pid) {
            out.push(entry);
        } else {
            let _ = std::fs::remove_file(&path);
        }
    }
    out.sort_by(|a, b| (a.started, &a.swarm_id).cmp(&(b.started, &b.swarm_id)));
    out
}

/// The runs of this user that are alive.
pub fn running() -> Vec<RunEntry> {
    running_in(&dir())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(id: &str, pid: u32, started: u64) -> RunEntry {
        RunEntry {
            swarm_id: id.into(),
            run_dir: "/tmp/r".into(),
            name: "s".into(),
            pid,
            agents: 3,
            steps: 10,
            started,
            live: None,
        }
    }

    #[test]
    fn live_entries_are_listed_dead_ones_removed() {
        let dir = std::env::temp_dir().join(format!("swarm-registry-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        ensure(&dir).unwrap();
        let me = std::process::id();
        let write = |e: &RunEntry| std::fs::write(dir.join(format!("{}.json", e.swarm_id)), serde_json::to_string(e).unwrap()).unwrap();
        write(&entry("b", me, 2));
        write(&entry("a", me, 1));
        // No such pid (beyond pid_max).
        write(&entry("dead", 4_000_000_000, 0));
        std::fs::write(dir.join("junk.json"), "{").unwrap();
        let ids: Vec<String> = running_in(&dir).into_iter().map(|e| e.swarm_id).collect();
        assert_eq!(ids, ["a", "b"]);
        assert!(!dir.join("dead.json").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
