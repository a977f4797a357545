//! Helpers shared by the end-to-end tests: running `swarm`, reading the
//! record back (with the `record` crate's readers, as any tool would).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

pub use record::{estimates, measurements, plans, robots, topology, truth, RecordDir};

pub const SWARM: &str = env!("CARGO_BIN_EXE_swarm");

/// A program of another workspace package (`agent`, `swarm-saboteur`):
/// cargo builds every member's binaries into the folder of `swarm` (each
/// package that holds one has an integration test, which makes `cargo
/// test` link it), but can only name the binaries of this package.
pub fn sibling(name: &str) -> PathBuf {
    let path = Path::new(SWARM).with_file_name(name);
    assert!(path.is_file(), "{} is missing: build the whole workspace (cargo test --workspace)", path.display());
    path
}

/// Every file (and the `pdf/` folder) RECORD.md promises.
pub const RECORD_FILES: [&str; 9] = [
    "run.json",
    "truth.csv",
    "robots.csv",
    "topology.csv",
    "measurements.csv",
    "estimates.csv",
    "events.jsonl",
    "summary.json",
    "pdf",
];

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn config(name: &str) -> PathBuf {
    repo().join("configs").join(name)
}

/// A fresh folder for one test's record.
pub fn out_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    dir
}

pub fn swarm(args: &[&str]) -> Command {
    let mut cmd = Command::new(SWARM);
    cmd.args(args).current_dir(repo());
    cmd
}

/// Runs `swarm run CONFIG --out OUT EXTRA...` to the end.
pub fn run(config_name: &str, out: &Path, extra: &[&str]) -> Output {
    let cfg = config(config_name);
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let output = swarm(&args).output().expect("swarm starts");
    assert!(
        output.status.success(),
        "swarm run failed: {}\nstdout:\n{}\nstderr:\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Where trial `i` of a `--trials` run into `out` is recorded.
pub fn trial_dir(out: &Path, i: usize) -> PathBuf {
    out.join(format!("trial-{i:03}"))
}

/// `swarm run CONFIG --trials N` into a fresh folder named for `test`;
/// the trials' folders, in order.
pub fn run_trials(config_name: &str, test: &str, n: usize) -> Vec<PathBuf> {
    let out = out_dir(test);
    run(config_name, &out, &["--trials", &n.to_string()]);
    (0..n).map(|i| trial_dir(&out, i)).collect()
}

/// Starts `swarm run` in the background.
pub fn spawn(config_name: &str, out: &Path, extra: &[&str]) -> Child {
    let cfg = config(config_name);
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    swarm(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("swarm starts")
}

/// Waits for `cond` to hold, polling; panics with `what` after `timeout`.
pub fn wait_for(what: &str, timeout: Duration, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

pub fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `events.jsonl`, through the record's reader (a torn last line dropped).
pub fn events(dir: &Path) -> Vec<serde_json::Value> {
    RecordDir::new(dir).events().unwrap_or_else(|e| panic!("{e}: {:?}", std::error::Error::source(&e)))
}

/// A record file's rows through the record's reader: `csv(dir, "plans.csv")`.
pub fn csv<T: serde::de::DeserializeOwned>(dir: &Path, file: &str) -> Vec<T> {
    RecordDir::new(dir).csv(file).unwrap_or_else(|e| panic!("{e}"))
}

pub fn estimates(dir: &Path) -> Vec<estimates::Row> {
    csv(dir, "estimates.csv")
}

pub fn topology(dir: &Path) -> Vec<topology::Row> {
    csv(dir, "topology.csv")
}

pub fn robots(dir: &Path) -> Vec<robots::Row> {
    csv(dir, "robots.csv")
}

pub fn truth(dir: &Path) -> Vec<truth::Row> {
    csv(dir, "truth.csv")
}

pub fn measurements(dir: &Path) -> Vec<measurements::Row> {
    csv(dir, "measurements.csv")
}

pub fn plans(dir: &Path) -> Vec<plans::Row> {
    csv(dir, "plans.csv")
}

/// A `.npy` file written by the record: shape and float64 data.
pub fn npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let a = record::npy::parse(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (vec![a.ny, a.nx], a.data)
}

pub fn pid_alive(pid: u32) -> bool {
    // A zombie is dead for our purposes; /proc/<pid>/stat says which.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat.split(") ").nth(1).is_some_and(|rest| rest.starts_with('Z')),
        Err(_) => false,
    }
}

/// Files any iceoryx2 root still holds for run `swarm_id` (hex).
pub fn shm_leftovers(swarm_id: &str) -> Vec<PathBuf> {
    let needle = format!("swarm_{swarm_id}_");
    let mut out = Vec::new();
    for root in ["/dev/shm", "/tmp/iceoryx2"] {
        collect(Path::new(root), &needle, &mut out);
    }
    out
}

fn collect(dir: &Path, needle: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if e.file_name().to_string_lossy().contains(needle) {
            out.push(p);
        } else if p.is_dir() {
            collect(&p, needle, out);
        }
    }
}

pub fn agent_pids(run_json: &serde_json::Value) -> Vec<u32> {
    run_json["agents"]
        .as_array()
        .expect("agents list")
        .iter()
        .map(|a| a["pid"].as_u64().expect("a pid") as u32)
        .collect()
}

/// The last step with rows in estimates.csv (0 if none yet; the reader
/// drops a row the writer is still in the middle of).
pub fn last_step(dir: &Path) -> u32 {
    RecordDir::new(dir).estimates().ok().and_then(|rows| rows.iter().map(|r| r.step).max()).unwrap_or(0)
}

/// The directed links `topology.csv` lists for `step`.
pub fn links_at(topology: &[topology::Row], step: u32) -> std::collections::BTreeSet<(u32, u32)> {
    topology.iter().filter(|r| r.step == step).map(|r| (u32::from(r.from), u32::from(r.to))).collect()
}

/// Held by tests that load both cores (large swarms) and by tests that
/// need the cores on time (the realtime clock), so they never overlap.
pub fn cpu_exclusive() -> std::sync::MutexGuard<'static, ()> {
    static CPU: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A test that panicked while holding it leaves nothing to repair.
    CPU.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
