//! Replays the config fuzzer's corpus and every crash it ever found
//! (`fuzz/corpus/config/`, `fuzz/regressions/config/`) through the loader:
//! each input is a scenario or a `ConfigError`, never a panic.

use std::path::{Path, PathBuf};

use orchestrator::config;

fn inputs(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz").join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep"))
        .collect();
    files.sort();
    files
}

/// Ok(true) for a valid scenario; errors must name the file they were given.
fn replay(file: &Path) -> bool {
    let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    // The fuzz target skips what is not UTF-8, as reading a config does.
    let Ok(text) = std::str::from_utf8(&bytes) else { return false };
    match config::parse(text, Path::new("fuzz.toml")) {
        Ok(_) => true,
        Err(e) => {
            assert_eq!(e.file(), Path::new("fuzz.toml"), "{}: error names another file", file.display());
            false
        }
    }
}

#[test]
fn config_corpus_replays_without_panic() {
    let files = inputs("corpus/config");
    assert!(files.len() >= 10, "the committed corpus is missing: {} files", files.len());
    let valid = files.iter().filter(|f| replay(f)).count();
    assert!(valid >= 1, "no corpus input is a valid scenario: the corpus never reaches validation");
    assert!(valid < files.len(), "every corpus input is valid: the corpus never reaches an error");
}

#[test]
fn config_crash_reproducers_replay_without_panic() {
    for file in inputs("regressions/config") {
        replay(&file);
    }
}
