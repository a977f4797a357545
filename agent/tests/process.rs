//! The `agent` binary on its own: what it does with a spec it cannot use.
//! (Declaring this test also makes cargo build the binary that `swarm`
//! spawns during the end-to-end tests.)

use std::io::Write;
use std::process::{Command, Stdio};

fn run_with_stdin(bytes: &[u8]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_agent"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the agent binary starts");
    child.stdin.take().expect("stdin is piped").write_all(bytes).expect("stdin accepts the bytes");
    child.wait_with_output().expect("the agent exits")
}

#[test]
fn garbage_spec_is_refused_with_a_reason() {
    let out = run_with_stdin(b"\x01\xff\xff\xff not a spec");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("decoding the agent spec"), "stderr: {stderr}");
}

#[test]
fn empty_stdin_is_refused() {
    let out = run_with_stdin(b"");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("agent spec"));
}
