//! Room kept back on the record's disk: a run that fills its disk frees it
//! to write why it stopped (the last event and `summary.json`), then goes.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A record's last words are a few kilobytes; this leaves room for them.
const RESERVE_BYTES: usize = 64 * 1024;

/// A file of zeros that is removed when a write fails, or with the record.
#[derive(Debug)]
pub(crate) struct Reserve {
    /// `None` when it could not be made: nothing of ours to remove.
    path: Option<PathBuf>,
}

impl Reserve {
    /// Writes the reserve in `dir`. A disk too full for it is not an error
    /// here: the first real write will say so.
    pub(crate) fn create(dir: &Path) -> Self {
        let path = dir.join(".reserve");
        // `create_new` (O_EXCL) never follows a link planted in its place.
        let made = fs::OpenOptions::new().write(true).create_new(true).open(&path);
        match made.and_then(|mut f| f.write_all(&vec![0u8; RESERVE_BYTES])) {
            Ok(()) => Self { path: Some(path) },
            Err(_) => Self { path: None },
        }
    }

    /// Gives the room back, once a write has failed.
    pub(crate) fn release(&self) {
        if let Some(path) = &self.path {
            let _ = fs::remove_file(path);
        }
    }
}

impl Drop for Reserve {
    fn drop(&mut self) {
        self.release();
    }
}
