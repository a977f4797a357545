//! Finding and removing what dead runs left in shared memory. Every
//! iceoryx2 file of a run carries the prefix `swarm_<id>_`, so leftovers
//! are found by name (segments directly in `/dev/shm`, node and service
//! files in the run's own folder under [`iox::ROOT`], or in
//! `/tmp/iceoryx2` for runs of earlier versions); a run counts as dead when
//! none of its nodes belongs to a living process.
//!
//! Each run is judged and cleaned on its own: one that cannot be (its
//! nodes cannot be read, a file will not go) is reported with the reason
//! and the others are cleaned all the same.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::iox;
use iceoryx2::prelude::*;
use protocol::SwarmId;

/// Where iceoryx2 keeps its files: `/dev/shm` holds [`iox::ROOT`] too.
const ROOTS: [&str; 2] = ["/dev/shm", "/tmp/iceoryx2"];

/// The run folders' parent, relative to a root (see [`iox::run_root`]).
fn runs_folder(root: &Path) -> PathBuf {
    let name = Path::new(iox::ROOT).file_name().unwrap_or_default();
    root.join(name)
}

/// How often a run's nodes are read before it is given up on: a node that
/// its process is removing at that moment (its files go one by one) reads
/// as undefined.
const INSPECT_TRIES: u32 = 3;
const INSPECT_PAUSE: Duration = Duration::from_millis(100);

/// Why one run could not be cleaned.
#[derive(Debug, thiserror::Error)]
pub enum CleanError {
    #[error("cannot read the nodes of run {swarm}: {reason}")]
    Inspect { swarm: SwarmId, reason: String },
    #[error("cannot tell whether run {swarm} is alive: {reason}")]
    Unknown { swarm: SwarmId, reason: String },
    #[error("cannot remove {failed} of the files of run {swarm}, e.g. {path}: {source}")]
    Remove { swarm: SwarmId, failed: usize, path: PathBuf, source: std::io::Error },
}

impl CleanError {
    pub fn swarm(&self) -> SwarmId {
        match self {
            CleanError::Inspect { swarm, .. } | CleanError::Unknown { swarm, .. } | CleanError::Remove { swarm, .. } => {
                *swarm
            }
        }
    }
}

#[derive(Debug, Default)]
pub struct CleanReport {
    /// Dead runs whose files are all gone, with how many went.
    pub runs_removed: Vec<(SwarmId, usize)>,
    pub runs_alive: Vec<SwarmId>,
    pub files_removed: usize,
    /// Runs left (wholly or partly) in place, with the reason.
    pub failed: Vec<CleanError>,
}

impl fmt::Display for CleanReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (swarm, files) in &self.runs_removed {
            writeln!(f, "removed run {swarm}: {files} file(s)")?;
        }
        write!(
            f,
            "removed {} file(s) of {} dead run(s); {} run(s) still alive left alone",
            self.files_removed,
            self.runs_removed.len(),
            self.runs_alive.len()
        )?;
        if !self.failed.is_empty() {
            write!(f, "; {} run(s) could not be cleaned", self.failed.len())?;
        }
        Ok(())
    }
}

/// What a run's nodes say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveness {
    Alive,
    Dead,
}

/// Every file under `roots` whose name carries a run prefix.
fn run_files(roots: &[&Path]) -> Vec<(SwarmId, PathBuf)> {
    let mut out = Vec::new();
    for root in roots {
        walk(root, &mut out);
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

fn roots() -> [&'static Path; 2] {
    ROOTS.map(Path::new)
}

/// The swarm ids that have files on this machine.
pub fn runs_present() -> BTreeSet<SwarmId> {
    run_files(&roots()).into_iter().map(|(id, _)| id).collect()
}

/// Files of run `swarm` still on this machine.
pub fn files_of(swarm: SwarmId) -> Vec<PathBuf> {
    files_in(&roots(), swarm)
}

fn files_in(roots: &[&Path], swarm: SwarmId) -> Vec<PathBuf> {
    run_files(roots).into_iter().filter(|(id, _)| *id == swarm).map(|(_, p)| p).collect()
}

/// Whether any node of `swarm` belongs to a living process. Read from the
/// nodes' monitors alone: creating a node of our own, as this once did,
/// needs the run's node-counter segment, which iceoryx2 makes writable by
/// every local user, so one overwritten file made the run uninspectable.
pub fn liveness(swarm: SwarmId) -> Result<Liveness, CleanError> {
    let mut last = None;
    for attempt in 0..INSPECT_TRIES {
        if attempt > 0 {
            std::thread::sleep(INSPECT_PAUSE);
        }
        match read_nodes(swarm) {
            Ok(liveness) => return Ok(liveness),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(CleanError::Inspect { swarm, reason: "not tried".into() }))
}

fn read_nodes(swarm: SwarmId) -> Result<Liveness, CleanError> {
    let inspect = |e: iox::SetupError| CleanError::Inspect { swarm, reason: e.to_string() };
    // A run of an earlier version keeps its nodes under iceoryx2's default
    // root; one still running must not be taken for dead.
    let (mut alive, mut unknown) = (0usize, Vec::new());
    for config in [iox::config(swarm).map_err(inspect)?, iox::legacy_config(swarm).map_err(inspect)?] {
        list_nodes(swarm, &config, &mut alive, &mut unknown)?;
    }
    match (alive, unknown.first()) {
        // A live node settles it, whatever the others are.
        (1.., _) => Ok(Liveness::Alive),
        (0, Some(reason)) => Err(CleanError::Unknown { swarm, reason: reason.clone() }),
        (0, None) => Ok(Liveness::Dead),
    }
}

fn list_nodes(swarm: SwarmId, config: &Config, alive: &mut usize, unknown: &mut Vec<String>) -> Result<(), CleanError> {
    Node::<iox::Svc>::list(config, |state| {
        match &state {
            NodeState::Alive(_) => *alive += 1,
            NodeState::Dead(_) => {}
            NodeState::Inaccessible(id) => unknown.push(format!("node {} is not readable by this user", id.value())),
            NodeState::Undefined(id) => unknown.push(format!("node {} is in an undefined state", id.value())),
        }
        CallbackProgression::Continue
    })
    .map_err(|e| CleanError::Inspect { swarm, reason: format!("listing them failed ({e:?})") })
}

/// Files of one run that went, and the ones that would not.
struct Removal {
    removed: usize,
    failed: Vec<(PathBuf, std::io::Error)>,
}

fn remove_files(roots: &[&Path], swarm: SwarmId) -> Removal {
    let mut removal = Removal { removed: 0, failed: Vec::new() };
    let mut parents = BTreeSet::new();
    for path in files_in(roots, swarm) {
        // A link is removed, never followed.
        let is_dir = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir());
        match if is_dir { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) } {
            Ok(()) => removal.removed += 1,
            // Gone meanwhile (its run's last process, another clean).
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => removal.failed.push((path.clone(), e)),
        }
        if let Some(parent) = path.parent() {
            parents.insert(parent.to_path_buf());
        }
    }
    // iceoryx2 keeps a node's files in a folder named by the node id alone
    // (`<root>/nodes/<id>/`), which no prefix finds; it goes once the
    // run's files in it are gone. `remove_dir` takes only empty ones, and
    // never a root or the shared `nodes`/`services` folders.
    for dir in parents {
        let in_nodes = dir.parent().is_some_and(|p| p.file_name().is_some_and(|n| n == "nodes"));
        if in_nodes && roots.iter().any(|r| dir.starts_with(r) && dir != *r) {
            let _ = std::fs::remove_dir(&dir);
        }
    }
    // The run's own folder (named by the bare id, so no prefix finds it
    // either) and its emptied `nodes` and `services`; anything else left
    // in it keeps it.
    for root in roots {
        let folder = runs_folder(root).join(swarm.to_string());
        for dir in [folder.join("nodes"), folder.join("services"), folder.clone()] {
            let _ = std::fs::remove_dir(&dir);
        }
    }
    removal
}

/// Removes every file of run `swarm`; returns how many went. Call it only
/// when no process of the run is left: some iceoryx2 files (the node
/// registry's management segment) are never removed by the last process.
pub fn remove_run(swarm: SwarmId) -> usize {
    remove_files(&roots(), swarm).removed
}

/// Removes every file of runs with no living node, each run on its own.
pub fn clean_dead_runs() -> CleanReport {
    clean_in(&roots(), liveness)
}

fn clean_in(roots: &[&Path], mut liveness: impl FnMut(SwarmId) -> Result<Liveness, CleanError>) -> CleanReport {
    let mut report = CleanReport::default();
    let runs: BTreeSet<SwarmId> = run_files(roots).into_iter().map(|(id, _)| id).collect();
    for swarm in runs {
        match liveness(swarm) {
            Ok(Liveness::Alive) => report.runs_alive.push(swarm),
            Err(e) => report.failed.push(e),
            Ok(Liveness::Dead) => {
                let removal = remove_files(roots, swarm);
                report.files_removed += removal.removed;
                let failed = removal.failed.len();
                match removal.failed.into_iter().next() {
                    None => report.runs_removed.push((swarm, removal.removed)),
                    Some((path, source)) => report.failed.push(CleanError::Remove { swarm, failed, path, source }),
                }
            }
        }
    }
    sweep_empty_run_folders(roots);
    report
}

/// Run folders that hold no file any more (their run's last process removed
/// every file but could not remove the folders): only empty folders go.
fn sweep_empty_run_folders(roots: &[&Path]) {
    for root in roots {
        let Ok(entries) = std::fs::read_dir(runs_folder(root)) else { continue };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.len() == 16 && u64::from_str_radix(&name, 16).is_ok() {
                let folder = entry.path();
                if let Ok(nodes) = std::fs::read_dir(folder.join("nodes")) {
                    for node in nodes.flatten() {
                        let _ = std::fs::remove_dir(node.path());
                    }
                }
                for dir in [folder.join("nodes"), folder.join("services"), folder] {
                    let _ = std::fs::remove_dir(&dir);
                }
            }
        }
    }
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

    /// A scratch pair of roots laid out like iceoryx2's.
    struct Roots(PathBuf);

    impl Roots {
        fn new(name: &str) -> Roots {
            let base = std::env::temp_dir().join(format!("transport-clean-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&base);
            std::fs::create_dir_all(base.join("shm")).unwrap();
            std::fs::create_dir_all(base.join("iox/nodes")).unwrap();
            std::fs::create_dir_all(base.join("iox/services")).unwrap();
            Roots(base)
        }

        fn paths(&self) -> [PathBuf; 2] {
            [self.0.join("shm"), self.0.join("iox")]
        }

        /// A run's files: one in shm, one service, one node folder.
        fn add_run(&self, swarm: SwarmId) {
            let p = format!("swarm_{swarm}_");
            std::fs::write(self.0.join(format!("shm/{p}x.data")), b"x").unwrap();
            std::fs::write(self.0.join(format!("iox/services/{p}y.service")), b"y").unwrap();
            let node = self.0.join(format!("iox/nodes/{}", swarm.0));
            std::fs::create_dir_all(&node).unwrap();
            std::fs::write(node.join(format!("{p}node.details")), b"z").unwrap();
        }
    }

    impl Drop for Roots {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn each_run_is_cleaned_on_its_own() {
        let dir = Roots::new("each");
        let (dead, alive, broken) = (SwarmId(1), SwarmId(2), SwarmId(3));
        for s in [dead, alive, broken] {
            dir.add_run(s);
        }
        let paths = dir.paths();
        let roots: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
        let report = clean_in(&roots, |s| match s {
            s if s == alive => Ok(Liveness::Alive),
            s if s == broken => Err(CleanError::Inspect { swarm: s, reason: "garbage".into() }),
            _ => Ok(Liveness::Dead),
        });
        assert_eq!(report.runs_removed, [(dead, 3)]);
        assert_eq!(report.runs_alive, [alive]);
        assert_eq!(report.failed.len(), 1);
        assert_eq!(report.failed[0].swarm(), broken);
        assert!(files_in(&roots, dead).is_empty());
        assert_eq!(files_in(&roots, alive).len(), 3);
        assert_eq!(files_in(&roots, broken).len(), 3);
        // The dead run's node folder went with its files; the shared
        // folders and the others' stay.
        assert!(!dir.0.join("iox/nodes/1").exists());
        assert!(dir.0.join("iox/nodes/2").exists() && dir.0.join("iox/services").exists());
        assert!(report.to_string().contains("removed run 0000000000000001: 3 file(s)"), "{report}");
        assert!(report.to_string().contains("1 run(s) could not be cleaned"), "{report}");
    }

    #[test]
    fn a_run_folder_goes_with_its_files_and_others_stay() {
        let dir = Roots::new("folder");
        let (dead, alive, empty) = (SwarmId(4), SwarmId(5), SwarmId(6));
        let runs = dir.0.join("shm").join(runs_folder(Path::new("")));
        for s in [dead, alive, empty] {
            let folder = runs.join(s.to_string());
            std::fs::create_dir_all(folder.join("nodes/77")).unwrap();
            std::fs::create_dir_all(folder.join("services")).unwrap();
            if s != empty {
                std::fs::write(folder.join(format!("nodes/77/swarm_{s}_node.details")), b"n").unwrap();
                std::fs::write(folder.join(format!("services/swarm_{s}_x.service")), b"s").unwrap();
            }
        }
        let paths = dir.paths();
        let roots: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
        let report = clean_in(&roots, |s| Ok(if s == alive { Liveness::Alive } else { Liveness::Dead }));
        assert_eq!(report.runs_removed, [(dead, 2)]);
        assert!(!runs.join(dead.to_string()).exists(), "the dead run's folder stayed");
        assert!(!runs.join(empty.to_string()).exists(), "an emptied run folder stayed");
        assert_eq!(files_in(&roots, alive).len(), 2);
        assert!(runs.exists());
    }

    #[test]
    fn a_link_is_removed_not_followed() {
        let dir = Roots::new("link");
        let swarm = SwarmId(9);
        let outside = dir.0.join("outside");
        std::fs::create_dir_all(&outside).unwrap();
        std::fs::write(outside.join("keep"), b"k").unwrap();
        std::os::unix::fs::symlink(&outside, dir.0.join(format!("shm/swarm_{swarm}_link"))).unwrap();
        let paths = dir.paths();
        let roots: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
        let report = clean_in(&roots, |_| Ok(Liveness::Dead));
        assert_eq!(report.runs_removed, [(swarm, 1)]);
        assert!(outside.join("keep").exists());
    }

    #[test]
    fn a_run_nobody_ever_started_is_dead() {
        // No node files at all: iceoryx2 lists nothing.
        assert_eq!(liveness(SwarmId(0x5eed_0000_0000_0001)).unwrap(), Liveness::Dead);
    }
}
