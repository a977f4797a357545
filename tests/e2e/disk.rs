//! A record folder that fills up mid-run: the run stops cleanly (agents
//! told, nothing left in shared memory), says why and exits non-zero, and
//! the record holds whole steps only and is marked incomplete.

use std::path::Path;
use std::process::Command;

use crate::common::*;

/// A tmpfs of `kib` KiB at `dir`, or `None` where mounting is refused
/// (not root, or no mount namespace to play in).
fn small_tmpfs(dir: &Path, kib: u32) -> Option<Mount> {
    std::fs::create_dir_all(dir).ok()?;
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={kib}k,mode=0700"), "tmpfs", dir.to_str()?])
        .status()
        .ok()?
        .success();
    ok.then(|| Mount(dir.to_owned()))
}

/// Unmounts on drop, whatever the test did.
struct Mount(std::path::PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_stops_the_run_cleanly_and_marks_the_record() {
    let mnt = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e").join("full-disk");
    let _ = Command::new("umount").arg(&mnt).status();
    let Some(_mount) = small_tmpfs(&mnt, 320) else {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    let out = mnt.join("run");
    let cfg = config("ring6-static-bearing.toml");
    // PDFs at every step fill 320 KiB within a few steps.
    let steps: Vec<String> = (1..=50).map(|k| k.to_string()).collect();
    let patched = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e").join("full-disk.toml");
    let text = std::fs::read_to_string(&cfg).unwrap().replace("pdf_steps = [1, 5, 10, 50]", &format!("pdf_steps = [{}]", steps.join(", ")));
    assert!(text.contains("pdf_steps = [1, 2,"), "the shipped config's pdf_steps line moved");
    std::fs::write(&patched, text).unwrap();
    let output = swarm(&["run", patched.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "a full disk is an error: {stderr}");
    assert!(stderr.contains("No space left"), "the reason is given: {stderr}");

    // Marked incomplete where it could be, with the reason.
    let summary = json(&out.join("summary.json"));
    assert!(summary["record_incomplete"].as_str().is_some_and(|r| r.contains("No space")), "{summary}");
    assert_eq!(summary["stopped_early"], true);
    assert!(summary["steps_completed"].as_u64().unwrap() < 50);
    let events = events(&out);
    assert!(events.iter().any(|e| e["event"] == "record_incomplete"), "events.jsonl says so");

    // Whole steps only, no temp file, nothing left in shared memory.
    for f in ["truth.csv", "robots.csv", "topology.csv", "measurements.csv", "estimates.csv", "events.jsonl"] {
        let bytes = std::fs::read(out.join(f)).unwrap();
        assert!(bytes.is_empty() || bytes.ends_with(b"\n"), "{f} ends in a torn row");
    }
    let temps: Vec<_> = walk(&out).into_iter().filter(|p| p.to_string_lossy().ends_with(".tmp")).collect();
    assert!(temps.is_empty(), "temp files left: {temps:?}");
    let id = json(&out.join("run.json"))["swarm_id"].as_str().unwrap().to_owned();
    assert!(shm_leftovers(&id).is_empty(), "shared memory left: {:?}", shm_leftovers(&id));
    for pid in agent_pids(&json(&out.join("run.json"))) {
        assert!(!pid_alive(pid), "agent {pid} still alive");
    }
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}
