//! Scenario configs: strict TOML, read in two stages. `raw` mirrors the
//! file and refuses unknown keys; `validate` checks every value and fills
//! in every default, giving a [`Scenario`]. Any problem is a
//! [`ConfigError`] naming the file, the key and the reason, so that
//! `swarm check` can say precisely what is wrong before anything starts.
//!
//! The format is documented by the shipped configs in `configs/`.

mod actions;
mod check;
mod key;
mod motion;
mod network;
mod planning;
mod raw;
mod sensor;
mod supervision;
mod validate;

use std::path::{Path, PathBuf};

use crate::scenario::Scenario;
pub use motion::DEFAULT_LINEAR_SIGMA;
pub use supervision::{DEFAULT_MAX_RESTARTS, MAX_RESTARTS};
pub use validate::{DEFAULT_STEP_TIMEOUT_MS, MAX_RATE};

/// Largest `field.nx` and `field.ny`: a 2000 x 2000 grid is 32 MB per PDF.
pub const MAX_CELLS_PER_AXIS: u32 = 2000;
/// Largest `run.steps`.
pub const MAX_STEPS: u32 = 1_000_000;
/// Most robots in a scenario (each is a process).
pub const MAX_ROBOTS: usize = 1024;
/// Most targets in a scenario.
pub const MAX_TARGETS: usize = 1024;

/// Values given on the command line (`--seed`, `--steps`), applied before
/// validation so they are checked like the file's own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Overrides {
    /// Replaces `run.seed`.
    pub(crate) seed: Option<u64>,
    /// Replaces `run.steps`. Paths must stay in the field for the new
    /// length; `record.pdf_steps` past it are dropped.
    pub(crate) steps: Option<u32>,
}

/// Why a config was refused. Every message starts with the file (and the
/// line, where known), then the key, then the reason:
/// `configs/x.toml:12: robots[2].sensor.sigma: must be a finite number > 0, got -1`.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Not a scenario's shape: a TOML syntax error, an unknown key, a
    /// missing key or a value of the wrong type. `key` is `None` only for
    /// syntax errors.
    #[error("{}: {}{reason}", located(file, *line), key.as_deref().map(|k| format!("{k}: ")).unwrap_or_default())]
    Parse { file: PathBuf, key: Option<String>, line: Option<usize>, reason: String },
    /// Well-formed but impossible: a value out of range, an unknown name, a
    /// link to a robot that does not exist, a path leaving the field.
    #[error("{}: {key}: {reason}", located(file, *line))]
    Invalid { file: PathBuf, key: String, line: Option<usize>, reason: String },
}

impl ConfigError {
    /// The config file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            ConfigError::Io { file, .. }
            | ConfigError::Parse { file, .. }
            | ConfigError::Invalid { file, .. } => file,
        }
    }

    /// The offending key's full path (`robots[2].sensor.sigma`), if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Io { .. } => None,
            ConfigError::Parse { key, .. } => key.as_deref(),
            ConfigError::Invalid { key, .. } => Some(key),
        }
    }

    /// The 1-based line of the offending key, if known.
    pub fn line(&self) -> Option<usize> {
        match self {
            ConfigError::Io { .. } => None,
            ConfigError::Parse { line, .. } | ConfigError::Invalid { line, .. } => *line,
        }
    }
}

fn located(file: &Path, line: Option<usize>) -> String {
    match line {
        Some(l) => format!("{}:{l}", file.display()),
        None => file.display().to_string(),
    }
}

/// Reads and validates the scenario at `path`. Its name defaults to the
/// file stem.
pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
    load_with(path, None, None)
}

/// [`load`] with the command line's `--seed` and `--steps`, which replace
/// `run.seed` and `run.steps` before validation: paths must stay inside the
/// field for the new number of steps, and `record.pdf_steps` past it are
/// dropped (so a short trial run needs no edit of the file).
pub fn load_with(
    path: &Path,
    seed: Option<u64>,
    steps: Option<u32>,
) -> Result<Scenario, ConfigError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigError::Io { file: path.to_owned(), source })?;
    parse_with(&text, path, seed, steps)
}

/// Validates a scenario given as text; `file` is only named in errors and
/// gives the default name.
pub fn parse(text: &str, file: &Path) -> Result<Scenario, ConfigError> {
    parse_with(text, file, None, None)
}

/// [`parse`] with overrides, as [`load_with`].
pub fn parse_with(
    text: &str,
    file: &Path,
    seed: Option<u64>,
    steps: Option<u32>,
) -> Result<Scenario, ConfigError> {
    let raw = read_raw(text, file)?;
    let stem = file.file_stem().and_then(|s| s.to_str());
    validate::scenario(&raw, stem, &Overrides { seed, steps }).map_err(|p| ConfigError::Invalid {
        file: file.to_owned(),
        key: p.key.to_string(),
        line: p.key.line_in(text),
        reason: p.reason,
    })
}

/// Stage one: TOML into `RawConfig`, with the key path of any
/// error (serde_path_to_error tracks it through nested tables and arrays).
fn read_raw(text: &str, file: &Path) -> Result<raw::RawConfig, ConfigError> {
    let parse_error = |key: Option<String>, e: &toml::de::Error| ConfigError::Parse {
        file: file.to_owned(),
        key,
        line: e.span().map(|s| key::line_of(text, s.start)),
        reason: e.message().to_owned(),
    };
    let de = toml::Deserializer::parse(text).map_err(|e| {
        // A syntax error has no key path; show what it is about.
        let mut err = parse_error(None, &e);
        if let (ConfigError::Parse { reason, .. }, Some(span)) = (&mut err, e.span()) {
            let snippet = text.get(span).unwrap_or("").trim();
            if !snippet.is_empty() && !snippet.contains('\n') && snippet.len() <= 60 {
                *reason = format!("{reason}: `{snippet}`");
            }
        }
        err
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let inner = e.inner();
        // serde reports a missing key at its table; name the key itself.
        let key = match missing_field(inner.message()) {
            Some(name) if path.is_empty() => name.to_owned(),
            Some(name) => format!("{path}.{name}"),
            None => path,
        };
        let mut err = parse_error(Some(key), inner);
        if let ConfigError::Parse { reason, .. } = &mut err {
            *reason = plain_words(reason);
        }
        err
    })
}

/// serde's messages speak Rust; say the same in TOML words.
fn plain_words(message: &str) -> String {
    if missing_field(message).is_some() {
        return "is required but missing".to_owned();
    }
    if message.contains("untagged enum RawPrior") {
        return "expected \"uniform\" or { mixture = [{ weight, mean, cov }, ...] }".to_owned();
    }
    if message.contains("untagged enum RawComponents") {
        return "expected a number of components or \"auto\"".to_owned();
    }
    if message.contains("untagged enum RawGraphs") {
        return "expected a preset name in quotes (\"fig3.12\") or a list of graphs, \
                each a list of [from, to] links"
            .to_owned();
    }
    let mut m = message.replacen("unknown field", "unknown key", 1);
    for (rust, toml) in [
        ("expected i64", "expected an integer"),
        ("expected u64", "expected a non-negative integer"),
        ("expected f64", "expected a number"),
        ("expected a string", "expected a string (in quotes)"),
    ] {
        if m.ends_with(rust) {
            m.truncate(m.len() - rust.len());
            m.push_str(toml);
        }
    }
    m
}

/// The key name in serde's "missing field" message.
fn missing_field(message: &str) -> Option<&str> {
    message.strip_prefix("missing field `")?.split('`').next()
}

#[cfg(test)]
mod tests;
