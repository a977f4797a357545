//! The scenario loader on arbitrary text: Ok or a ConfigError, never a
//! panic (the same function `swarm check` and `swarm run` call).
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = orchestrator::config::parse(text, Path::new("fuzz.toml"));
});
