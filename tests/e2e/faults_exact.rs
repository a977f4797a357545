//! Faults the user injects happen exactly as recorded (lockstep clock):
//! a kill takes effect at its step (the killed robot reports no step from
//! it on), a restarted robot reports every step from the one it was
//! restarted for, the same seed gives the same record, and the same kills
//! and restarts given live with `swarm ctl` give the same estimates as
//! when scheduled in the config.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

use crate::common::*;

const STEPS: u32 = 50;

/// Six robots on a complete graph, FIFO; `actions` appended as TOML.
fn config(test: &str, seed: u64, actions: &str) -> PathBuf {
    let mut text = format!(
        "name = \"exact\"\n[run]\nsteps = {STEPS}\nseed = {seed}\n\
         [field]\nx = [0.0, 100.0]\ny = [0.0, 100.0]\nnx = 100\nny = 100\n\
         [network]\ntopology = \"complete\"\n[estimation]\nestimators = [\"fifo\"]\n\
         [[targets]]\nmotion = {{ kind = \"static\", at = [62.0, 38.0] }}\n"
    );
    for (i, (x, y)) in [(12.0, 15.0), (50.0, 8.0), (90.0, 20.0), (88.0, 80.0), (45.0, 92.0), (8.0, 70.0)].iter().enumerate() {
        let sensor = if i % 2 == 0 { "kind = \"bearing\", sigma = 0.5" } else { "kind = \"range\", sigma = 5.0" };
        text.push_str(&format!("[[robots]]\nsensor = {{ {sensor} }}\nmotion = {{ kind = \"static\", at = [{x}, {y}] }}\n"));
    }
    text.push_str(actions);
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("e2e").join(format!("{test}.toml"));
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, text).unwrap();
    path
}

fn scheduled(kill2: u32, restart2: u32, kill4: u32) -> String {
    format!(
        "[[actions]]\nat = {kill2}\ndo = \"kill\"\nagent = 2\n\
         [[actions]]\nat = {restart2}\ndo = \"restart\"\nagent = 2\n\
         [[actions]]\nat = {kill4}\ndo = \"kill\"\nagent = 4\n"
    )
}

fn run_to_end(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    swarm(&args).output().unwrap()
}

/// The steps agent `a` has estimates for.
fn reported(out: &Path, a: i64) -> BTreeSet<u32> {
    estimates(out).iter().filter(|r| r.agent == a).map(|r| r.step).collect()
}

fn bytes(out: &Path, file: &str) -> Vec<u8> {
    std::fs::read(out.join(file)).unwrap_or_else(|e| panic!("{}: {e}", out.join(file).display()))
}

fn ctl(dir: &Path, args: &[&str]) -> String {
    let mut all = vec!["ctl", dir.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = swarm(&all).output().unwrap();
    assert!(out.status.success(), "ctl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The step the run is at, from `ctl status`.
fn status_step(dir: &Path) -> u32 {
    let text = ctl(dir, &["status"]);
    text.split(|c: char| !c.is_ascii_digit()).find(|s| !s.is_empty()).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("no step in {text:?}"))
}

/// Pauses the run once it is at `at` or later, sends `args`, resumes;
/// returns the step the command took effect at.
fn at_step(dir: &Path, at: u32, args: &[&str]) -> u32 {
    wait_for(&format!("step {at}"), Duration::from_secs(60), || last_step(dir) >= at);
    ctl(dir, &["pause"]);
    // A pause waits for the step in progress to end; status then names it.
    std::thread::sleep(Duration::from_millis(300));
    let step = status_step(dir);
    let reply = ctl(dir, args);
    let effective: u32 = reply.trim().rsplit(' ').next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("{reply:?}"));
    assert_eq!(effective, step + 1, "a command takes effect at the next step: {reply}");
    ctl(dir, &["resume"]);
    effective
}

#[test]
fn scheduled_kills_and_restarts_are_exact_and_deterministic() {
    for seed in [1u64, 2, 3] {
        let cfg = config(&format!("exact-{seed}"), seed, &scheduled(15, 25, 45));
        let (a, b) = (out_dir(&format!("exact-{seed}-a")), out_dir(&format!("exact-{seed}-b")));
        for out in [&a, &b] {
            let output = run_to_end(&cfg, out, &[]);
            assert!(output.status.code().is_some(), "{}", String::from_utf8_lossy(&output.stderr));
            let two = reported(out, 2);
            let expected: BTreeSet<u32> = (1..15).chain(25..=STEPS).collect();
            assert_eq!(two, expected, "seed {seed}: agent 2 reports every step but 15-24");
            assert_eq!(reported(out, 4), (1..45).collect(), "seed {seed}: agent 4 reports up to 44");
            let events = events(out);
            let kill_of = |agent: u64| events.iter().find(|e| e["event"] == "control" && e["action"] == "kill" && e["detail"]["Kill"]["agent"] == agent).map(|e| e["step"].clone());
            assert_eq!(kill_of(2), Some(15.into()));
            assert_eq!(kill_of(4), Some(45.into()));
            assert!(events.iter().any(|e| e["event"] == "agent_exit" && e["agent"] == 4 && e["step"] == 45 && e["signal"] == 9));
            // Robot 4 is gone for good from step 45: told so in the tick,
            // FIFO stops waiting for its pairs, so the stored PDFs keep up
            // and the buffers stay trimmed (they froze at 44 before).
            for r in estimates(out).iter().filter(|r| r.step == STEPS) {
                assert!(r.stored_lag <= 3, "seed {seed}: agent {} stored PDF {} steps behind", r.agent, r.stored_lag);
                assert!(r.cb_pairs <= 6 * 4, "seed {seed}: agent {} holds {} pairs", r.agent, r.cb_pairs);
            }
        }
        for file in ["estimates.csv", "measurements.csv", "topology.csv", "truth.csv"] {
            assert!(bytes(&a, file) == bytes(&b, file), "seed {seed}: {file} differs between two runs");
        }
    }
}

#[test]
fn live_kills_and_restarts_equal_the_scheduled_ones() {
    let seed = 5;
    let live = out_dir("exact-live");
    let cfg = config("exact-live", seed, "");
    let child = swarm(&["run", cfg.to_str().unwrap(), "--out", live.to_str().unwrap(), "--rate", "20"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let kill2 = at_step(&live, 10, &["kill", "2"]);
    let restart2 = at_step(&live, kill2 + 8, &["restart", "2"]);
    let kill4 = at_step(&live, restart2 + 8, &["kill", "4"]);
    let output = child.wait_with_output().unwrap();
    assert!(output.status.code().is_some(), "{}", String::from_utf8_lossy(&output.stderr));
    let two: BTreeSet<u32> = (1..kill2).chain(restart2..=STEPS).collect();
    assert_eq!(reported(&live, 2), two, "agent 2: killed at {kill2}, back at {restart2}");
    assert_eq!(reported(&live, 4), (1..kill4).collect());

    let sched = out_dir("exact-scheduled");
    let cfg = config("exact-scheduled", seed, &scheduled(kill2, restart2, kill4));
    run_to_end(&cfg, &sched, &[]);
    for file in ["estimates.csv", "measurements.csv", "topology.csv"] {
        assert!(bytes(&live, file) == bytes(&sched, file), "{file}: live and scheduled differ");
    }
}
