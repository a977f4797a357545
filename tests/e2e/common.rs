//! Helpers shared by the end-to-end tests: running `swarm`, reading the
//! record back.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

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

pub fn events(dir: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    complete_lines(&text)
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("events.jsonl line {l:?}: {e}")))
        .collect()
}

/// The lines of a record file that end in their newline: a file cut by a
/// kill inside its last write may end in a torn line, which is skipped
/// (as `orchestrator/src/report/read.rs` does); the leftovers test checks
/// that none occurs in practice.
pub fn complete_lines(text: &str) -> impl Iterator<Item = &str> {
    text.split_inclusive('\n').filter(|l| l.ends_with('\n')).map(|l| l.trim_end_matches(['\n', '\r']))
}

/// A CSV of the record: header and rows as strings. Our CSVs never quote.
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut lines = complete_lines(&text);
        let header: Vec<String> = lines.next().expect("a header row").split(',').map(str::to_owned).collect();
        let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_owned).collect()).collect();
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), header.len(), "{} row {}: {r:?}", path.display(), i + 2);
        }
        Csv { header, rows }
    }

    pub fn col(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Rows as maps from column name to value.
    pub fn records(&self) -> Vec<BTreeMap<&str, &str>> {
        self.rows
            .iter()
            .map(|r| self.header.iter().map(String::as_str).zip(r.iter().map(String::as_str)).collect())
            .collect()
    }
}

/// A `.npy` file written by the record: shape and float64 data.
pub fn npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let shape_text = header.split("'shape': (").nth(1).unwrap().split(')').next().unwrap();
    let shape: Vec<usize> = shape_text.split(',').filter_map(|s| s.trim().parse().ok()).collect();
    let data: Vec<f64> = bytes[10 + hlen..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len(), shape.iter().product::<usize>());
    (shape, data)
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

/// The last step with rows in estimates.csv (0 if none yet).
pub fn last_step(dir: &Path) -> u32 {
    let Ok(text) = std::fs::read_to_string(dir.join("estimates.csv")) else { return 0 };
    text.lines()
        .skip(1)
        .filter(|l| l.ends_with(|c: char| c.is_ascii_digit()))
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .max()
        .unwrap_or(0)
}

/// The directed links `topology.csv` lists for `step`.
pub fn links_at(topology: &Csv, step: u32) -> std::collections::BTreeSet<(u32, u32)> {
    topology
        .records()
        .iter()
        .filter(|r| r["step"] == step.to_string())
        .map(|r| (r["from"].parse().unwrap(), r["to"].parse().unwrap()))
        .collect()
}

/// Held by tests that load both cores (large swarms) and by tests that
/// need the cores on time (the realtime clock), so they never overlap.
pub fn cpu_exclusive() -> std::sync::MutexGuard<'static, ()> {
    static CPU: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A test that panicked while holding it leaves nothing to repair.
    CPU.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
