//! `events.jsonl`: one JSON object per line, `step` and `event` (its kind)
//! plus the fields of its kind (RECORD.md lists them). Each line reaches
//! the file in one write, as soon as it is recorded.

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{at, ReadError, RecordError};

/// `events.jsonl` being written.
pub(crate) struct EventFile {
    path: PathBuf,
    file: File,
    /// Bytes on disk, to cut a torn line back to.
    written: u64,
}

/// The line of one event: `{"step", "event"}` and the fields of `fields`
/// (an object; anything else adds nothing).
pub fn line(step: u32, kind: &str, fields: Value) -> Value {
    let mut object = serde_json::json!({ "step": step, "event": kind });
    if let (Some(o), Value::Object(extra)) = (object.as_object_mut(), fields) {
        o.extend(extra);
    }
    object
}

impl EventFile {
    pub(crate) fn create(dir: &Path) -> Result<Self, RecordError> {
        let path = dir.join("events.jsonl");
        let file = crate::folder::create_new(&path).map_err(at(&path))?;
        Ok(Self { path, file, written: 0 })
    }

    /// Events are rare and matter most when something is going wrong, so
    /// each is written at once.
    pub(crate) fn write(&mut self, event: &Value) -> Result<(), RecordError> {
        let line = format!("{event}\n");
        if let Err(e) = self.file.write_all(line.as_bytes()) {
            // A torn line is cut off again (shrinking needs no space).
            let _ = self.file.set_len(self.written).and_then(|()| self.file.seek(SeekFrom::Start(self.written)));
            return Err(RecordError { path: self.path.clone(), source: e });
        }
        self.written += line.len() as u64;
        Ok(())
    }
}

/// Reads `events.jsonl`; a last line cut short by a kill is dropped, blank
/// lines are skipped.
pub fn read(path: &Path) -> Result<Vec<Value>, ReadError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReadError::Io { path: path.to_owned(), source })?;
    parse(path, &text)
}

fn parse(path: &Path, text: &str) -> Result<Vec<Value>, ReadError> {
    text.split_inclusive('\n')
        .filter(|l| l.ends_with('\n'))
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| ReadError::JsonLine { path: path.to_owned(), line: i + 1, source })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn lines_read_back_and_a_torn_one_is_dropped() {
        let a = line(0, "agent_start", json!({ "agent": 1, "pid": 42 }));
        assert_eq!(a.to_string(), r#"{"agent":1,"event":"agent_start","pid":42,"step":0}"#);
        let text = format!("{a}\n\n{}\n{{\"step\":", line(3, "stop_requested", Value::Null));
        let got = parse(Path::new("events.jsonl"), &text).unwrap();
        assert_eq!(got, [a, json!({ "step": 3, "event": "stop_requested" })]);
        let err = parse(Path::new("events.jsonl"), "{}\nnope\n").unwrap_err();
        assert!(matches!(err, ReadError::JsonLine { line: 2, .. }), "{err}");
    }
}
