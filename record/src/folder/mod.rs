//! The folder a record is written into (RECORD.md, "The folder").
//!
//! A run claims its folder before it writes anything: the folder is made if
//! missing, a link in its place is refused, an exclusive lock is taken on
//! `.lock` in it (so a second run into it stops at once), and only then is
//! it looked into: empty, it is used; holding a record, it is refused
//! unless the caller asked to replace that record, which is then deleted
//! first; holding anything else, it is refused either way. Two runs once
//! wrote into one folder (interleaved CSVs, NUL bytes) and a rerun kept the
//! old run's PDFs beside its own; a planted link redirected a write.
//!
//! Every file of the record is then created new (`O_EXCL`) and never
//! through a link (`O_NOFOLLOW`): [`create_new`] for files written in
//! place, the folder's descriptor for those written aside and renamed.

mod fd;
#[cfg(test)]
mod tests;

use std::ffi::{OsStr, OsString};
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::{FileExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::time::Duration;

pub(crate) use fd::Dir;
use fd::Kind;

use crate::error::RecordError;

/// The lock file every run holds in its folder while it writes there.
pub const LOCK_FILE: &str = ".lock";

/// What to do with a folder that already holds something.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (the default: a record is never overwritten silently).
    Refuse,
    /// Delete the record it holds, then write there (`--replace`); a
    /// folder that holds no record is still refused.
    Replace,
}

impl Existing {
    /// `Replace` if `replace`, else `Refuse`.
    pub fn replace_if(replace: bool) -> Self {
        if replace {
            Self::Replace
        } else {
            Self::Refuse
        }
    }
}

/// Why a run's folder could not be claimed, or its record not started.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The folder (or its lock file) is a symbolic link.
    #[error("{} is a symbolic link; the record is never written through one: name a real folder", .0.display())]
    Symlink(PathBuf),
    /// Something other than a folder has the name.
    #[error("{} exists and is not a folder", .0.display())]
    NotAFolder(PathBuf),
    /// The folder holds a previous record and replacing was not asked for.
    #[error("{} holds a previous run's record; pass --replace to replace it, or choose another --out", .0.display())]
    NotEmpty(PathBuf),
    /// The folder holds something that is no record: not the run's to
    /// write beside, nor to delete even if replacing was asked for.
    #[error(
        "{} is not empty and is not a run record (no run.json, events.jsonl or trial-NNN/ in it): \
         --replace deletes only a record; choose another --out",
        .0.display()
    )]
    NotARecord(PathBuf),
    /// Another run holds the folder's lock.
    #[error("{} is in use by another run ({})", .path.display(), pid_text(.pid))]
    InUse { path: PathBuf, pid: Option<u32> },
    /// A system call on the folder failed.
    #[error("cannot set up the record folder {}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// One of the record's files could not be created in it.
    #[error(transparent)]
    File(#[from] RecordError),
}

fn pid_text(pid: &Option<u32>) -> String {
    pid.map_or_else(|| "pid unknown".to_owned(), |p| format!("pid {p}"))
}

fn io_at(path: &Path) -> impl FnOnce(io::Error) -> FolderError + '_ {
    move |source| FolderError::Io { path: path.to_owned(), source }
}

/// A claimed folder: locked by this process until dropped.
#[derive(Debug)]
pub struct Folder {
    path: PathBuf,
    dir: Dir,
    lock: File,
}

impl Folder {
    /// Claims `path` for a run (module docs): made if missing, locked,
    /// and empty, or emptied of the record it held if `existing` says
    /// [`Existing::Replace`].
    pub fn claim(path: &Path, existing: Existing) -> Result<Self, FolderError> {
        // A trailing slash would make the kernel follow a link in the last
        // component: work on the path without one.
        let path: PathBuf = path.components().collect();
        make_if_missing(&path)?;
        let dir = Dir::open(&path).map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => FolderError::Symlink(path.clone()),
            Some(libc::ENOTDIR) => FolderError::NotAFolder(path.clone()),
            _ => FolderError::Io { path: path.clone(), source: e },
        })?;
        let lock = take_lock(&dir, &path)?;
        // From here on, dropping the folder (a refusal included) removes
        // the lock file again: a refused folder is left as it was.
        let folder = Self { path, dir, lock };
        let held: Vec<_> = folder.dir.entries().map_err(io_at(&folder.path))?;
        let held: Vec<_> = held.into_iter().filter(|(name, _)| name != LOCK_FILE).collect();
        if held.is_empty() {
            return Ok(folder);
        }
        if !looks_like_record(&held) {
            return Err(FolderError::NotARecord(folder.path.clone()));
        }
        if existing == Existing::Refuse {
            return Err(FolderError::NotEmpty(folder.path.clone()));
        }
        for (name, kind) in held {
            remove_tree(&folder.dir, &name, kind).map_err(io_at(&folder.path.join(&name)))?;
        }
        Ok(folder)
    }

    /// The folder, as claimed (without a trailing slash).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The open folder, for writes relative to it.
    pub(crate) fn dir(&self) -> &Dir {
        &self.dir
    }

    /// The folder `name` inside this one, made by this run if missing and
    /// never a link.
    pub(crate) fn make_dir(&self, name: &str) -> Result<Dir, FolderError> {
        self.dir.make_dir(OsStr::new(name)).map_err(io_at(&self.path.join(name)))
    }
}

impl Drop for Folder {
    fn drop(&mut self) {
        // Removed while still held, and only if it is still ours: a run
        // that opened it meanwhile checks, once it has the lock, that the
        // name still leads to the file it locked (`take_lock`).
        if self.dir.is(OsStr::new(LOCK_FILE), &self.lock).unwrap_or(false) {
            let _ = self.dir.remove(OsStr::new(LOCK_FILE), false);
        }
    }
}

/// Makes `path` (and its parents) if missing; refuses a link or a file.
fn make_if_missing(path: &Path) -> Result<(), FolderError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => Err(FolderError::Symlink(path.to_owned())),
        Ok(m) if !m.is_dir() => Err(FolderError::NotAFolder(path.to_owned())),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            // The parents are the caller's to choose, links included (a
            // /tmp that is one); only the folder itself must be real.
            if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                std::fs::create_dir_all(parent).map_err(io_at(parent))?;
            }
            match std::fs::create_dir(path) {
                // Made by another run at the same moment: the lock decides.
                Err(e) if e.kind() != io::ErrorKind::AlreadyExists => Err(io_at(path)(e)),
                _ => Ok(()),
            }
        }
        Err(e) => Err(io_at(path)(e)),
    }
}

/// Takes the folder's lock and writes this process's pid into it.
fn take_lock(dir: &Dir, path: &Path) -> Result<File, FolderError> {
    let name = OsStr::new(LOCK_FILE);
    let lock_path = path.join(LOCK_FILE);
    // A run ending removes its lock file while holding it; one that opened
    // the file just before then locks a file no longer in the folder, so
    // it checks and tries again. A few tries are plenty: each needs a run
    // to end in between.
    for _ in 0..8 {
        let file = dir.open_lock(name).map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => FolderError::Symlink(lock_path.clone()),
            _ => FolderError::Io { path: lock_path.clone(), source: e },
        })?;
        if !fd::try_lock(&file).map_err(io_at(&lock_path))? {
            return Err(FolderError::InUse { path: path.to_owned(), pid: holder(&file) });
        }
        if dir.is(name, &file).map_err(io_at(&lock_path))? {
            let pid = format!("{}\n", std::process::id());
            file.set_len(0).and_then(|()| file.write_all_at(pid.as_bytes(), 0)).map_err(io_at(&lock_path))?;
            return Ok(file);
        }
    }
    Err(FolderError::Io { path: lock_path, source: io::Error::other("the lock file kept being replaced") })
}

/// The pid the holder wrote into the lock file; it writes it just after
/// taking the lock, so an empty file is given a moment.
fn holder(file: &File) -> Option<u32> {
    for _ in 0..20 {
        let mut buf = [0u8; 32];
        if let Ok(n) = file.read_at(&mut buf, 0) {
            let text = String::from_utf8_lossy(&buf[..n]);
            if let Ok(pid) = text.trim().parse() {
                return Some(pid);
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

/// A record (RECORD.md) holds `run.json` or `events.jsonl` (both written
/// first, `events.jsonl` even by a run that failed at once), and a
/// `--trials` folder `trial-NNN/` folders.
fn looks_like_record(held: &[(OsString, Kind)]) -> bool {
    held.iter().any(|(name, kind)| match kind {
        Kind::File => name == "run.json" || name == "events.jsonl",
        Kind::Dir => is_trial_dir_name(name),
        _ => false,
    })
}

/// `trial-` and three digits (`trials::trial_dir_name` in the orchestrator).
fn is_trial_dir_name(name: &OsStr) -> bool {
    let name = name.as_encoded_bytes();
    name.len() == 9 && name.starts_with(b"trial-") && name[6..].iter().all(u8::is_ascii_digit)
}

/// Removes `name` from `dir`, a folder with everything in it; a link is
/// removed itself, never followed (a folder swapped for one meanwhile is
/// not entered: `open_dir` refuses it).
fn remove_tree(dir: &Dir, name: &OsStr, kind: Kind) -> io::Result<()> {
    if kind != Kind::Dir {
        return dir.remove(name, false);
    }
    let inner = dir.open_dir(name)?;
    for (n, k) in inner.entries()? {
        remove_tree(&inner, &n, k)?;
    }
    drop(inner);
    dir.remove(name, true)
}

/// Creates `path` for writing: a new file only (`O_EXCL`), and never
/// through a link (`O_NOFOLLOW`; `O_EXCL` alone refuses one too). For the
/// files of a record written in place, in a folder this run claimed.
pub fn create_new(path: &Path) -> io::Result<File> {
    OpenOptions::new().write(true).create_new(true).custom_flags(libc::O_NOFOLLOW).open(path)
}

/// [`create_new`], then `bytes` written to it.
pub fn write_new(path: &Path, bytes: &[u8]) -> io::Result<()> {
    create_new(path)?.write_all(bytes)
}
