use std::collections::BTreeMap;
use std::fs;
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};

use super::*;
use crate::planning::PlanRecord;
use crate::Record;

/// A fresh folder of this test process, `name` in it not yet made.
fn scratch(name: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("record-folder-tests-{}", std::process::id()));
    let dir = root.join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&root).unwrap();
    dir
}

/// Every file under `dir` (links as `-> target`), by relative path.
fn contents(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_owned();
            let meta = fs::symlink_metadata(&p).unwrap();
            if meta.file_type().is_symlink() {
                let target = fs::read_link(&p).unwrap();
                out.insert(rel, format!("-> {}", target.display()).into_bytes());
            } else if meta.is_dir() {
                out.insert(rel, b"/".to_vec());
                walk(root, &p, out);
            } else {
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A small finished record: run.json, a CSV, a PDF folder, a log.
fn old_record(dir: &Path) {
    fs::create_dir_all(dir.join("pdf/lifo")).unwrap();
    fs::create_dir_all(dir.join("logs")).unwrap();
    fs::write(dir.join("run.json"), "{\"steps\": 50}\n").unwrap();
    fs::write(dir.join("truth.csv"), "step,target,x,y\n50,0,1,2\n").unwrap();
    fs::write(dir.join("pdf/lifo/a0_t0_k50.npy"), b"old").unwrap();
    fs::write(dir.join("logs/agent-0.log"), b"old log").unwrap();
    fs::write(dir.join(".summary.json.tmp"), b"half").unwrap();
}

#[test]
fn a_missing_folder_is_made_and_an_empty_one_used() {
    let dir = scratch("missing").join("a/b");
    let folder = Folder::claim(&dir, Existing::Refuse).unwrap();
    assert!(dir.is_dir());
    assert_eq!(fs::read_to_string(dir.join(LOCK_FILE)).unwrap(), format!("{}\n", std::process::id()));
    drop(folder);
    assert!(!dir.join(LOCK_FILE).exists(), "the lock file outlived the folder");
    // Empty again (the lock file gone): used again.
    drop(Folder::claim(&dir, Existing::Refuse).unwrap());
    // A trailing slash is the same folder.
    let slashed = PathBuf::from(format!("{}/", dir.display()));
    assert_eq!(Folder::claim(&slashed, Existing::Refuse).unwrap().path(), dir);
}

#[test]
fn a_record_is_refused_and_left_as_it_was() {
    let dir = scratch("refused");
    old_record(&dir);
    let before = contents(&dir);
    let err = Folder::claim(&dir, Existing::Refuse).unwrap_err();
    assert!(matches!(err, FolderError::NotEmpty(_)), "{err:?}");
    let text = err.to_string();
    assert!(text.contains(&dir.display().to_string()) && text.contains("--replace"), "{text}");
    assert_eq!(contents(&dir), before, "a refused folder changed");
}

#[test]
fn replace_deletes_the_old_record_first() {
    let dir = scratch("replaced");
    old_record(&dir);
    let folder = Folder::claim(&dir, Existing::Replace).unwrap();
    let left: Vec<_> = contents(&dir).into_keys().collect();
    assert_eq!(left, [PathBuf::from(LOCK_FILE)], "only the new lock is left");
    drop(folder);
    // A --trials folder is a record too.
    fs::create_dir_all(dir.join("trial-000/pdf")).unwrap();
    fs::write(dir.join("aggregate.csv"), "x\n").unwrap();
    drop(Folder::claim(&dir, Existing::Replace).unwrap());
    assert!(contents(&dir).is_empty());
}

#[test]
fn a_folder_that_is_no_record_is_never_deleted() {
    let dir = scratch("not-a-record");
    fs::create_dir_all(dir.join("trial-1")).unwrap();
    fs::write(dir.join("thesis.tex"), "keep me").unwrap();
    // run.json as a folder, not the file a record has.
    fs::create_dir_all(dir.join("run.json")).unwrap();
    let before = contents(&dir);
    for existing in [Existing::Replace, Existing::Refuse] {
        let err = Folder::claim(&dir, existing).unwrap_err();
        assert!(matches!(err, FolderError::NotARecord(_)), "{err:?}");
        assert!(err.to_string().contains("--replace deletes only a record"), "{err}");
        assert_eq!(contents(&dir), before);
    }
}

#[test]
fn a_link_as_the_folder_is_refused() {
    let target = scratch("link-target");
    fs::create_dir_all(&target).unwrap();
    let link = scratch("link");
    symlink(&target, &link).unwrap();
    for path in [link.clone(), PathBuf::from(format!("{}/", link.display()))] {
        for existing in [Existing::Refuse, Existing::Replace] {
            let err = Folder::claim(&path, existing).unwrap_err();
            assert!(matches!(err, FolderError::Symlink(_)), "{}: {err:?}", path.display());
        }
    }
    assert!(contents(&target).is_empty(), "written through the link");
    let file = scratch("a-file");
    fs::write(&file, "x").unwrap();
    assert!(matches!(Folder::claim(&file, Existing::Replace), Err(FolderError::NotAFolder(_))));
}

#[test]
fn replacing_removes_links_not_what_they_point_to() {
    let outside = scratch("outside");
    fs::create_dir_all(&outside).unwrap();
    fs::write(outside.join("precious.csv"), "precious").unwrap();
    let before = contents(&outside);
    let dir = scratch("with-links");
    old_record(&dir);
    symlink(outside.join("precious.csv"), dir.join("estimates.csv")).unwrap();
    symlink(&outside, dir.join("pdf/cf")).unwrap();
    symlink(&outside, dir.join("report")).unwrap();
    drop(Folder::claim(&dir, Existing::Replace).unwrap());
    assert!(contents(&dir).is_empty());
    assert_eq!(contents(&outside), before, "a link was followed");
}

#[test]
fn a_second_claim_is_refused_while_the_first_holds_the_lock() {
    let dir = scratch("locked");
    let first = Folder::claim(&dir, Existing::Refuse).unwrap();
    for existing in [Existing::Refuse, Existing::Replace] {
        let err = Folder::claim(&dir, existing).unwrap_err();
        let pid = std::process::id();
        assert!(matches!(err, FolderError::InUse { pid: Some(p), .. } if p == pid), "{err:?}");
        assert_eq!(err.to_string(), format!("{} is in use by another run (pid {pid})", dir.display()));
    }
    // The refused claims did not take the lock file away from the first.
    assert!(dir.join(LOCK_FILE).is_file());
    drop(first);
    drop(Folder::claim(&dir, Existing::Refuse).unwrap());
}

#[test]
fn a_lock_left_by_a_dead_process_does_not_block() {
    let dir = scratch("dead-holder");
    fs::create_dir_all(&dir).unwrap();
    // What a run killed with -9 leaves: the file with its pid, no lock.
    fs::write(dir.join(LOCK_FILE), "999999\n").unwrap();
    drop(Folder::claim(&dir, Existing::Refuse).unwrap());
    // Another process holding it (flock(1), `-o`: flock itself holds it,
    // not the `cat` it runs) blocks, until it is killed.
    let Ok(mut holder) = std::process::Command::new("flock")
        .arg("-o")
        .arg(dir.join(LOCK_FILE))
        .arg("cat")
        .stdin(std::process::Stdio::piped())
        .spawn()
    else {
        return; // no util-linux here: the stale file above is the test
    };
    let held = (0..200).any(|_| {
        std::thread::sleep(std::time::Duration::from_millis(10));
        matches!(Folder::claim(&dir, Existing::Refuse), Err(FolderError::InUse { .. }))
    });
    holder.kill().unwrap();
    holder.wait().unwrap();
    drop(holder.stdin.take()); // and `cat` ends
    assert!(held, "flock(1) never held the lock");
    drop(Folder::claim(&dir, Existing::Refuse).unwrap());
}

#[test]
fn a_planted_lock_link_is_refused() {
    let outside = scratch("lock-target");
    fs::write(&outside, "precious").unwrap();
    let dir = scratch("lock-link");
    fs::create_dir_all(&dir).unwrap();
    symlink(&outside, dir.join(LOCK_FILE)).unwrap();
    let err = Folder::claim(&dir, Existing::Replace).unwrap_err();
    assert!(matches!(err, FolderError::Symlink(ref p) if p.ends_with(LOCK_FILE)), "{err:?}");
    assert_eq!(fs::read_to_string(&outside).unwrap(), "precious");
}

#[test]
fn links_planted_after_the_claim_are_never_written_through() {
    let outside = scratch("planted-target");
    fs::create_dir_all(&outside).unwrap();
    fs::write(outside.join("file"), "precious").unwrap();
    let before = contents(&outside);
    let dir = scratch("planted");
    let record = Record::create(&dir, Existing::Refuse).unwrap();
    assert!(dir.join("pdf").is_dir() && dir.join("logs").is_dir());
    let value = serde_json::json!({ "a": 1 });

    // The file written aside: the write fails.
    symlink(outside.join("file"), dir.join(".summary.json.tmp")).unwrap();
    assert!(record.write_json("summary.json", &value).is_err());
    fs::remove_file(dir.join(".summary.json.tmp")).unwrap();
    // The file itself: the link is replaced, its target untouched.
    symlink(outside.join("file"), dir.join("summary.json")).unwrap();
    record.write_json("summary.json", &value).unwrap();
    assert!(fs::symlink_metadata(dir.join("summary.json")).unwrap().is_file());
    // An estimator's PDF folder: not entered.
    symlink(&outside, dir.join("pdf/lifo")).unwrap();
    let grid = protocol::GridSpec { x_min: 0.0, x_max: 1.0, y_min: 0.0, y_max: 1.0, nx: 1, ny: 1 };
    assert!(record.pdf("lifo", 0, 0, 1, &grid, &[1.0]).is_err());
    record.pdf("cf", -1, 0, 1, &grid, &[1.0]).unwrap();
    // A file created in place (the planning CSVs come after the claim).
    symlink(outside.join("file"), dir.join("plans.csv")).unwrap();
    assert!(PlanRecord::create(&dir).is_err());
    // Nor is a name that is a path.
    assert!(record.pdf("../escape", 0, 0, 1, &grid, &[1.0]).is_err());

    assert_eq!(contents(&outside), before, "written through a link");
    drop(record);
    assert!(!dir.join(LOCK_FILE).exists());
}

#[test]
fn a_record_being_written_cannot_be_replaced() {
    let dir = scratch("busy");
    let record = Record::create(&dir, Existing::Refuse).unwrap();
    let err = Record::create(&dir, Existing::Replace).err().unwrap();
    assert!(matches!(err, FolderError::InUse { .. }), "{err:?}");
    assert!(dir.join("truth.csv").is_file());
    drop(record);
    // Finished, it is a record: refused, then replaced.
    assert!(matches!(Record::create(&dir, Existing::Refuse).err(), Some(FolderError::NotEmpty(_))));
    drop(Record::create(&dir, Existing::Replace).unwrap());
}
