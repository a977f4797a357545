//! A CSV file of the record, written a step at a time and read back.
//!
//! Rows collect in memory and reach the file in one `write_all` per step,
//! so what a crash leaves is whole steps; only a kill inside that one write
//! can tear its tail, and the reader drops a last line without its newline.
//! Fields are never quoted (no field holds a comma: RECORD.md), so the
//! writer's bytes are exactly the fields joined by commas.

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::{at, ReadError, RecordError};

/// One CSV file being written, its rows of type `T`.
pub(crate) struct CsvFile<T> {
    path: PathBuf,
    file: File,
    /// Bytes on disk: a failed write (a full disk) is cut back to here, so
    /// the file never ends in a torn row.
    written: u64,
    pending: csv::Writer<Vec<u8>>,
    row: PhantomData<fn(&T)>,
}

/// The csv crate set to write what the record always has: no quoting,
/// `\n` line ends, the header written by hand (so an empty file has one).
fn writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .quote_style(csv::QuoteStyle::Never)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new())
}

impl<T: Serialize> CsvFile<T> {
    /// Creates `dir/name` with `header` as its first line, on disk at once.
    pub(crate) fn create(dir: &Path, name: &str, header: &str) -> Result<Self, RecordError> {
        let path = dir.join(name);
        let mut file = crate::folder::create_new(&path).map_err(at(&path))?;
        let head = format!("{header}\n");
        file.write_all(head.as_bytes()).map_err(at(&path))?;
        Ok(Self { path, file, written: head.len() as u64, pending: writer(), row: PhantomData })
    }

    /// Adds a row to the step being collected.
    pub(crate) fn row(&mut self, row: &T) -> Result<(), RecordError> {
        self.pending.serialize(row).map_err(|e| RecordError { path: self.path.clone(), source: e.into() })
    }

    /// Writes the rows collected since the last flush in one write.
    pub(crate) fn flush(&mut self) -> Result<(), RecordError> {
        // `into_inner` flushes the csv writer's own buffer into the bytes.
        let pending = std::mem::replace(&mut self.pending, writer());
        let bytes = pending.into_inner().map_err(|e| RecordError { path: self.path.clone(), source: e.into_error() })?;
        if bytes.is_empty() {
            return Ok(());
        }
        if let Err(e) = self.file.write_all(&bytes) {
            // Shrinking needs no space; if even that fails the reader still
            // drops a last line without its newline.
            let _ = self.file.set_len(self.written).and_then(|()| self.file.seek(SeekFrom::Start(self.written)));
            return Err(RecordError { path: self.path.clone(), source: e });
        }
        self.written += bytes.len() as u64;
        Ok(())
    }
}

/// A whole file at once (`aggregate.csv`, tests): `header`, then one line
/// per row, formatted as [`CsvFile`] formats them.
pub fn to_bytes<T: Serialize>(header: &str, rows: &[T]) -> Result<Vec<u8>, csv::Error> {
    let mut w = writer();
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    let mut out = format!("{header}\n").into_bytes();
    out.extend_from_slice(w.get_ref());
    Ok(out)
}

/// Reads the header-first CSV at `path` into rows, columns matched to the
/// fields of `T` by header name (in any order; other columns ignored).
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_owned(), source })?;
    parse(path, &bytes)
}

/// [`read`] of bytes already read; `path` names them in errors.
pub fn parse<T: DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<Vec<T>, ReadError> {
    // A run killed mid-write can leave a last line cut short: drop it.
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(&bytes[..0], |i| &bytes[..=i]);
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(whole);
    let header = reader.headers().map_err(|e| csv_error(path, &[], &e))?.clone();
    let header: Vec<String> = header.iter().map(str::to_owned).collect();
    reader.deserialize().map(|row| row.map_err(|e| csv_error(path, &header, &e))).collect()
}

/// A csv error as the file, line and column a person can look up.
fn csv_error(path: &Path, header: &[String], e: &csv::Error) -> ReadError {
    let line = e.position().map_or(0, |p| usize::try_from(p.line()).unwrap_or(usize::MAX));
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => {
            format!("{len} fields, the header has {expected_len}")
        }
        csv::ErrorKind::Deserialize { err, .. } => {
            let column = err.field().and_then(|i| header.get(usize::try_from(i).ok()?));
            match column {
                Some(c) => format!("column {c}: {}", err.kind()),
                None => err.kind().to_string(),
            }
        }
        _ => e.to_string(),
    };
    ReadError::Csv { path: path.to_owned(), line, message }
}

/// For the row types' tests: `rows` written under `header` read back the
/// same, and `header` is the row type's own field names, in order.
#[cfg(test)]
pub(crate) fn assert_round_trip<T>(header: &str, rows: &[T])
where
    T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let bytes = to_bytes(header, rows).unwrap();
    let back: Vec<T> = parse(Path::new("test.csv"), &bytes).unwrap();
    assert_eq!(back, rows);
    let mut named = csv::WriterBuilder::new().has_headers(true).from_writer(Vec::new());
    named.serialize(&rows[0]).unwrap();
    let named = String::from_utf8(named.into_inner().unwrap()).unwrap();
    assert_eq!(named.lines().next(), Some(header), "the header is not the row type's fields");
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Link {
        step: u32,
        from: u16,
        to: u16,
    }

    fn rows(text: &str) -> Result<Vec<Link>, ReadError> {
        parse(Path::new("topology.csv"), text.as_bytes())
    }

    #[test]
    fn columns_are_found_by_name_in_any_order() {
        let got = rows("to,extra,step,from\n1,x,3,0\n").unwrap();
        assert_eq!(got, [Link { step: 3, from: 0, to: 1 }]);
    }

    #[test]
    fn a_bad_field_names_file_line_and_column() {
        let err = rows("step,from,to\n1,0,1\n2,zero,1\n").unwrap_err();
        assert!(err.to_string().starts_with("topology.csv:3: column from: "), "{err}");
        assert!(matches!(err, ReadError::Csv { line: 3, .. }));
    }

    #[test]
    fn a_short_row_is_an_error() {
        let err = rows("step,from,to\n1,0\n").unwrap_err();
        assert!(matches!(err, ReadError::Csv { line: 2, .. }), "{err}");
        assert!(err.to_string().ends_with("2 fields, the header has 3"), "{err}");
    }

    #[test]
    fn a_missing_column_is_named() {
        let err = rows("step,from\n1,0\n").unwrap_err();
        assert!(err.to_string().contains("`to`"), "{err}");
    }

    #[test]
    fn a_last_line_cut_short_is_dropped() {
        // A run killed mid-write: the last row has no newline.
        assert_eq!(rows("step,from,to\n1,0,1\n2,1").unwrap().len(), 1);
        assert_eq!(rows("").unwrap(), []);
    }
}
