//! `--out` is a folder the run claims (RECORD.md, "The folder"): a folder
//! that holds a record is refused and left byte for byte as it was unless
//! `--replace` is given, which deletes that record first (never a folder
//! that is no record); a second run into a folder being written is refused
//! at once; and no file is written through a symbolic link.

use std::collections::{BTreeMap, BTreeSet};
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use crate::common::{config, out_dir, run, spawn, swarm, truth};

const CONFIG: &str = "ring6-static-bearing.toml";
/// A config whose positions can be randomised, for `--trials`.
const TRIALS_CONFIG: &str = "ring6-static-hetero.toml";

/// `swarm run CONFIG --out OUT EXTRA...`, whatever its exit status.
fn try_run(config_name: &str, out: &Path, extra: &[&str]) -> Output {
    let cfg = config(config_name);
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    swarm(&args).output().expect("swarm starts")
}

/// Asserts the run was refused (exit 1, not a usage error) and returns
/// its standard error.
fn refused(output: &Output) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "not refused: {}\nstderr:\n{stderr}", output.status);
    stderr
}

/// Every entry under `dir` with its bytes (a folder as `/`, a link as
/// `-> target`), by path relative to `dir`.
fn contents(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_owned();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.file_type().is_symlink() {
                out.insert(rel, format!("-> {}", std::fs::read_link(&p).unwrap().display()).into_bytes());
            } else if meta.is_dir() {
                out.insert(rel, b"/".to_vec());
                walk(root, &p, out);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn names(dir: &Path) -> BTreeSet<PathBuf> {
    contents(dir).into_keys().collect()
}

#[test]
fn a_folder_holding_a_record_is_refused_and_left_as_it_was() {
    let out = out_dir("folder_refused");
    run(CONFIG, &out, &["--steps", "10"]);
    let before = contents(&out);
    for extra in [&["--steps", "5"][..], &["--steps", "5", "--seed", "3"]] {
        let stderr = refused(&try_run(CONFIG, &out, extra));
        assert!(stderr.contains(&out.display().to_string()), "the folder is not named: {stderr}");
        assert!(stderr.contains("--replace"), "no word on replacing it: {stderr}");
    }
    // A --trials run is refused the same way.
    refused(&try_run(TRIALS_CONFIG, &out, &["--trials", "2", "--steps", "5"]));
    assert!(contents(&out) == before, "the first record changed");
}

#[test]
fn replace_leaves_nothing_of_the_old_record() {
    let out = out_dir("folder_replaced");
    run(CONFIG, &out, &["--steps", "50"]);
    assert!(out.join("pdf/lifo/a0_t0_k50.npy").is_file());
    // What `swarm report` would have added, and a crashed write's leftover.
    std::fs::create_dir_all(out.join("report")).unwrap();
    std::fs::write(out.join("report/pdf_a0_k50.svg"), "<svg/>").unwrap();
    std::fs::write(out.join(".summary.json.tmp"), "{").unwrap();

    run(CONFIG, &out, &["--steps", "20", "--replace"]);
    let fresh = out_dir("folder_replaced_fresh");
    run(CONFIG, &fresh, &["--steps", "20"]);
    assert_eq!(names(&out), names(&fresh), "the replaced folder is not what a fresh run leaves");
    assert!(!out.join("pdf/lifo/a0_t0_k50.npy").exists() && !out.join("report").exists());
    assert_eq!(truth(&out).iter().map(|r| r.step).max(), Some(20));
    for file in ["truth.csv", "robots.csv", "topology.csv", "measurements.csv"] {
        let (a, b) = (std::fs::read(out.join(file)).unwrap(), std::fs::read(fresh.join(file)).unwrap());
        assert!(a == b, "{file} differs from a fresh run's");
    }
}

#[test]
fn replace_refuses_a_folder_that_is_no_record() {
    let out = out_dir("folder_not_a_record");
    std::fs::create_dir_all(out.join("chapter")).unwrap();
    std::fs::write(out.join("thesis.tex"), "keep me").unwrap();
    std::fs::write(out.join("chapter/one.tex"), "and me").unwrap();
    let before = contents(&out);
    for extra in [&["--steps", "5", "--replace"][..], &["--steps", "5"]] {
        let stderr = refused(&try_run(CONFIG, &out, extra));
        assert!(stderr.contains(&out.display().to_string()) && stderr.contains("not a run record"), "{stderr}");
    }
    refused(&try_run(TRIALS_CONFIG, &out, &["--trials", "1", "--steps", "5", "--replace"]));
    assert!(contents(&out) == before, "a folder that is no record changed");
}

#[test]
fn replace_works_on_trials_folders_as_a_whole() {
    let out = out_dir("folder_trials");
    run(TRIALS_CONFIG, &out, &["--trials", "2", "--steps", "5"]);
    let before = contents(&out);
    let stderr = refused(&try_run(TRIALS_CONFIG, &out, &["--trials", "1", "--steps", "5"]));
    assert!(stderr.contains(&out.display().to_string()) && stderr.contains("--replace"), "{stderr}");
    refused(&try_run(CONFIG, &out, &["--steps", "5"]));
    assert!(contents(&out) == before, "the trials changed");

    run(TRIALS_CONFIG, &out, &["--trials", "1", "--steps", "5", "--replace"]);
    assert!(out.join("trial-000/run.json").is_file() && out.join("aggregate.json").is_file());
    assert!(!out.join("trial-001").exists(), "a trial of the old run is left");
    // And a single run replaces the trials.
    run(CONFIG, &out, &["--steps", "5", "--replace"]);
    assert!(out.join("run.json").is_file() && !out.join("trial-000").exists() && !out.join("aggregate.csv").exists());
}

#[test]
fn of_two_runs_started_at_once_into_one_folder_one_is_refused_at_once() {
    let out = out_dir("folder_two_at_once");
    std::fs::create_dir_all(&out).unwrap();
    let started = Instant::now();
    // Paced, so the one that runs is still running when the other ends.
    let extra = ["--steps", "30", "--rate", "15"];
    let mut children = [spawn(CONFIG, &out, &extra), spawn(CONFIG, &out, &extra)];
    let pids = [children[0].id(), children[1].id()];
    let mut ended = [None, None];
    while ended.iter().any(Option::is_none) {
        assert!(started.elapsed() < Duration::from_secs(60), "the runs did not end");
        for (child, end) in children.iter_mut().zip(&mut ended) {
            if end.is_none() && child.try_wait().unwrap().is_some() {
                *end = Some(started.elapsed());
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let outputs: Vec<Output> = children.into_iter().map(|c| c.wait_with_output().unwrap()).collect();
    let ok: Vec<usize> = (0..2).filter(|&i| outputs[i].status.success()).collect();
    assert_eq!(ok.len(), 1, "not exactly one run succeeded: {:?}", outputs.iter().map(|o| o.status).collect::<Vec<_>>());
    let (winner, loser) = (ok[0], 1 - ok[0]);
    let stderr = refused(&outputs[loser]);
    let want = format!("{} is in use by another run (pid {})", out.display(), pids[winner]);
    assert!(stderr.contains(&want), "{stderr}\nwanted: {want}");
    let (won, lost) = (ended[winner].unwrap(), ended[loser].unwrap());
    assert!(lost + Duration::from_millis(500) < won, "refused at {lost:?}, the run ended at {won:?}: not at once");

    // The record is the winner's alone: whole steps, no NUL bytes.
    let bytes = std::fs::read(out.join("truth.csv")).unwrap();
    assert!(!bytes.contains(&0), "NUL bytes in truth.csv");
    let steps: Vec<u32> = truth(&out).iter().map(|r| r.step).collect();
    assert_eq!(steps, (1..=30).collect::<Vec<_>>());
    assert!(!out.join(".lock").exists(), "the lock file outlived the run");
}

#[test]
fn symbolic_links_are_refused_or_replaced_never_followed() {
    let base = out_dir("folder_links");
    std::fs::create_dir_all(&base).unwrap();
    let target_dir = base.join("elsewhere");
    std::fs::create_dir_all(&target_dir).unwrap();
    let target = base.join("precious.csv");
    std::fs::write(&target, "precious\n").unwrap();

    // The folder itself a link (to an empty folder): refused, with a
    // trailing slash too.
    let link = base.join("link");
    symlink(&target_dir, &link).unwrap();
    for out in [link.clone(), PathBuf::from(format!("{}/", link.display()))] {
        let stderr = refused(&try_run(CONFIG, &out, &["--steps", "5"]));
        assert!(stderr.contains("symbolic link"), "{stderr}");
    }
    assert!(names(&target_dir).is_empty(), "written through the folder's link");

    // A link planted in an otherwise empty folder: refused, with
    // --replace too (a link is no record).
    let planted = base.join("planted");
    std::fs::create_dir_all(&planted).unwrap();
    symlink(&target, planted.join("truth.csv")).unwrap();
    for extra in [&["--steps", "5"][..], &["--steps", "5", "--replace"]] {
        refused(&try_run(CONFIG, &planted, extra));
    }
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious\n");

    // Links in a record that is replaced: the links go, their targets stay.
    let record = base.join("record");
    run(CONFIG, &record, &["--steps", "5"]);
    std::fs::remove_file(record.join("estimates.csv")).unwrap();
    symlink(&target, record.join("estimates.csv")).unwrap();
    symlink(&target_dir, record.join("pdf/planted")).unwrap();
    std::fs::remove_file(record.join("logs/agent-0.log")).unwrap();
    symlink(&target, record.join("logs/agent-0.log")).unwrap();
    run(CONFIG, &record, &["--steps", "5", "--replace"]);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious\n");
    assert!(names(&target_dir).is_empty(), "written through a planted link");
    for file in ["estimates.csv", "logs/agent-0.log"] {
        assert!(std::fs::symlink_metadata(record.join(file)).unwrap().is_file(), "{file} is still a link");
    }
}
