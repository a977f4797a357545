//! Scenario configs: strict TOML, read in two stages. `raw` mirrors the
//! file and refuses unknown keys; `validate` checks every value and fills
//! in every default, giving a [`Scenario`]. Any problem is a
//! [`ConfigError`] naming the file, the key and the reason, so that
//! `swarm check` can say precisely what is wrong before anything starts.
//! [`load`] also refuses what is not a config file at all (a directory, a
//! FIFO, a device, a file over [`MAX_CONFIG_BYTES`]) before reading it, and
//! a scenario that needs more memory than this machine has ([`memory`]);
//! [`parse`] checks the text alone, the same on every machine.
//!
//! The format is documented by the shipped configs in `configs/`.

mod actions;
mod check;
mod hosts;
mod key;
pub mod memory;
mod motion;
mod network;
mod planning;
mod raw;
mod sensor;
mod supervision;
mod tasks;
mod validate;

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::scenario::Scenario;
pub use motion::DEFAULT_LINEAR_SIGMA;
pub use hosts::MAX_HOSTS;
pub use supervision::{DEFAULT_MAX_RESTARTS, MAX_RESTARTS};
pub use validate::{check_rate, RateError, DEFAULT_STEP_TIMEOUT_MS, MAX_RATE};

/// Largest config file: the shipped ones are at most a few KB, and the
/// scale generator's at 1024 robots about 150 KB, so anything bigger is not
/// a scenario (and `/dev/zero` is never read until memory runs out).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// Largest `field.nx` and `field.ny`: a 2000 x 2000 grid is 32 MB per PDF.
pub const MAX_CELLS_PER_AXIS: u32 = 2000;
/// Largest `run.steps`.
pub const MAX_STEPS: u32 = 1_000_000;
/// Most robots in a scenario (each is a process).
pub const MAX_ROBOTS: usize = 1024;
/// Most targets in a scenario.
pub const MAX_TARGETS: usize = 1024;

/// Values given on the command line (`--seed`, `--steps`, `--rate`),
/// applied before validation so they are checked like the file's own.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    /// Replaces `run.seed`.
    pub seed: Option<u64>,
    /// Replaces `run.steps`. Paths must stay in the field for the new
    /// length; `record.pdf_steps` past it are dropped.
    pub steps: Option<u32>,
    /// Replaces `run.rate`, with the same bounds ([`check_rate`]); it also
    /// gives a realtime clock the rate the file may leave out. The
    /// scenario's `rate`, and so `run.json`'s, is then this one.
    pub rate: Option<f64>,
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
    /// A directory, a FIFO, a device...: refused before it is opened, since
    /// reading one may block or never end.
    #[error("{}: is {what}, not a config file", file.display())]
    NotAFile { file: PathBuf, what: &'static str },
    /// Bigger than [`MAX_CONFIG_BYTES`].
    #[error("{}: is {} bytes; a config file is at most {} bytes", file.display(), memory::count(*bytes), memory::count(MAX_CONFIG_BYTES))]
    TooBig { file: PathBuf, bytes: u64 },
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
            | ConfigError::NotAFile { file, .. }
            | ConfigError::TooBig { file, .. }
            | ConfigError::Parse { file, .. }
            | ConfigError::Invalid { file, .. } => file,
        }
    }

    /// The offending key's full path (`robots[2].sensor.sigma`), if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Io { .. } | ConfigError::NotAFile { .. } | ConfigError::TooBig { .. } => None,
            ConfigError::Parse { key, .. } => key.as_deref(),
            ConfigError::Invalid { key, .. } => Some(key),
        }
    }

    /// The 1-based line of the offending key, if known.
    pub fn line(&self) -> Option<usize> {
        match self {
            ConfigError::Io { .. } | ConfigError::NotAFile { .. } | ConfigError::TooBig { .. } => None,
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

/// Reads and validates the scenario at `path`, and checks that this
/// machine has the memory it needs ([`memory`]). Its name defaults
/// to the file stem.
pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
    load_overridden(path, &Overrides::default())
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
    load_overridden(path, &Overrides { seed, steps, rate: None })
}

/// [`load`] with every command-line override ([`Overrides`]).
pub fn load_overridden(path: &Path, over: &Overrides) -> Result<Scenario, ConfigError> {
    let text = read_config(path)?;
    let scenario = parse_overridden(&text, path, over)?;
    memory::check(&scenario, &memory::available()).map_err(|p| invalid(path, &text, p))?;
    Ok(scenario)
}

/// The file's text, if it is a regular file of at most
/// [`MAX_CONFIG_BYTES`]: looked at before it is opened (opening a FIFO
/// blocks), and read no further than the limit (a file may grow).
fn read_config(path: &Path) -> Result<String, ConfigError> {
    let io = |source| ConfigError::Io { file: path.to_owned(), source };
    let check = |meta: &std::fs::Metadata| -> Result<(), ConfigError> {
        if let Some(what) = not_a_file(&meta.file_type()) {
            return Err(ConfigError::NotAFile { file: path.to_owned(), what });
        }
        if meta.len() > MAX_CONFIG_BYTES {
            return Err(ConfigError::TooBig { file: path.to_owned(), bytes: meta.len() });
        }
        Ok(())
    };
    check(&std::fs::metadata(path).map_err(io)?)?;
    let file = std::fs::File::open(path).map_err(io)?;
    // Again on what was opened: the path may have been replaced meanwhile.
    check(&file.metadata().map_err(io)?)?;
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1).read_to_string(&mut text).map_err(io)?;
    let read = u64::try_from(text.len()).unwrap_or(u64::MAX);
    if read > MAX_CONFIG_BYTES {
        return Err(ConfigError::TooBig { file: path.to_owned(), bytes: read });
    }
    Ok(text)
}

/// What a file that is not a regular one is, in words.
fn not_a_file(t: &std::fs::FileType) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("a directory")
    } else if t.is_fifo() {
        Some("a FIFO (named pipe)")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        Some("not a regular file")
    }
}

/// Validates a scenario given as text; `file` is only named in errors and
/// gives the default name. Unlike [`load`], it does not look at this
/// machine's memory.
pub fn parse(text: &str, file: &Path) -> Result<Scenario, ConfigError> {
    parse_overridden(text, file, &Overrides::default())
}

/// [`parse`] with `--seed` and `--steps`, as [`load_with`].
pub fn parse_with(
    text: &str,
    file: &Path,
    seed: Option<u64>,
    steps: Option<u32>,
) -> Result<Scenario, ConfigError> {
    parse_overridden(text, file, &Overrides { seed, steps, rate: None })
}

/// [`parse`] with every command-line override.
pub fn parse_overridden(text: &str, file: &Path, over: &Overrides) -> Result<Scenario, ConfigError> {
    let raw = read_raw(text, file)?;
    let stem = file.file_stem().and_then(|s| s.to_str());
    validate::scenario(&raw, stem, over).map_err(|p| invalid(file, text, p))
}

fn invalid(file: &Path, text: &str, p: key::Problem) -> ConfigError {
    ConfigError::Invalid {
        file: file.to_owned(),
        key: p.key.to_string(),
        line: p.key.line_in(text),
        reason: p.reason,
    }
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
