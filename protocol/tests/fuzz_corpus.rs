//! Replays the fuzzer's corpus and every crash it ever found
//! (`fuzz/corpus/decode/`, `fuzz/regressions/decode/`) through every
//! message decoder: each input gives Ok or Err, never a panic, and what
//! decodes encodes to bytes that decode again.

use std::path::{Path, PathBuf};

use protocol::agent_to_agent::AgentMessage;
use protocol::agent_to_orchestrator::Upward;
use protocol::control::{ControlReply, ControlRequest};
use protocol::orchestrator_to_agent::{AgentSpec, Command};
use protocol::{decode, encode, Message};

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

/// Ok(true) if `bytes` decode as `T` and survive a re-encode.
fn decodes_stably<T: Message>(bytes: &[u8], file: &Path) -> bool {
    let Ok(m) = decode::<T>(bytes) else { return false };
    let once = encode(&m);
    let again = decode::<T>(&once)
        .unwrap_or_else(|e| panic!("{}: re-encoded message does not decode: {e}", file.display()));
    assert_eq!(encode(&again), once, "{}: re-encoding is not stable", file.display());
    true
}

/// How many of the six decoders accept `bytes`.
fn replay(file: &Path) -> usize {
    let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    [
        decodes_stably::<AgentMessage>(&bytes, file),
        decodes_stably::<Command>(&bytes, file),
        decodes_stably::<Upward>(&bytes, file),
        decodes_stably::<AgentSpec>(&bytes, file),
        decodes_stably::<ControlRequest>(&bytes, file),
        decodes_stably::<ControlReply>(&bytes, file),
    ]
    .into_iter()
    .filter(|ok| *ok)
    .count()
}

#[test]
fn decode_corpus_replays_without_panic() {
    let files = inputs("corpus/decode");
    assert!(files.len() >= 10, "the committed corpus is missing: {} files", files.len());
    let accepted = files.iter().filter(|f| replay(f) > 0).count();
    // The corpus must reach the message bodies, not only the version check.
    assert!(accepted >= 3, "only {accepted} of {} corpus inputs decode as any message", files.len());
}

#[test]
fn decode_crash_reproducers_replay_without_panic() {
    for file in inputs("regressions/decode") {
        replay(&file);
    }
}
