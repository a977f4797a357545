//! The record's errors, one per kind of operation: writing it, reading it
//! back, and parsing a PDF file.

use std::path::{Path, PathBuf};

/// Why the record could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct RecordError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

pub(crate) fn at(path: &Path) -> impl FnOnce(std::io::Error) -> RecordError + '_ {
    move |source| RecordError { path: path.to_owned(), source }
}

/// Why a record could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be opened or read.
    #[error("reading {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A JSON file (`run.json`, `summary.json`) is malformed or lacks a key
    /// the record must have.
    #[error("{path}: not the JSON the record should hold")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// A line of `events.jsonl` is not JSON.
    #[error("{path}:{line}: not a JSON object")]
    JsonLine {
        path: PathBuf,
        line: usize,
        #[source]
        source: serde_json::Error,
    },
    /// A CSV row is short, lacks a column, or a field does not parse.
    #[error("{path}:{line}: {message}")]
    Csv { path: PathBuf, line: usize, message: String },
    /// A PDF file is not a float64 C-order `.npy` of the grid's shape.
    #[error("{path}: not the PDF the record should hold")]
    Npy {
        path: PathBuf,
        #[source]
        source: NpyError,
    },
    /// The folder holds neither `run.json` nor `trial-*/` records.
    #[error("{0}: not a run record (no run.json) and no trial-*/ records in it")]
    NotARecord(PathBuf),
}

pub(crate) fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> ReadError + '_ {
    move |source| ReadError::Io { path: path.to_owned(), source }
}

/// Why bytes are not the `.npy` of a 2-D float64 array.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NpyError {
    #[error("not a .npy file (no \\x93NUMPY magic)")]
    Magic,
    #[error("unknown .npy version {0}")]
    Version(u8),
    #[error("truncated or non-text header")]
    Header,
    #[error("not little-endian float64: {0}")]
    Dtype(String),
    #[error("not C order: {0}")]
    Order(String),
    #[error("bad shape: {0}")]
    Shape(String),
    #[error("{got} data bytes for shape ({ny}, {nx}), expected {}", ny * nx * 8)]
    Length { got: usize, ny: usize, nx: usize },
    #[error("shape ({ny}, {nx}), the grid is ({want_ny}, {want_nx})")]
    NotTheGrid { ny: usize, nx: usize, want_ny: usize, want_nx: usize },
}
