//! The saboteur's command line on its own. (Declaring this test also makes
//! cargo build the binary that the end-to-end fault tests run.)

use std::process::Command;

fn saboteur(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_swarm-saboteur")).args(args).output().expect("the saboteur starts")
}

#[test]
fn a_mode_is_required() {
    let out = saboteur(&[]);
    assert_eq!(out.status.code(), Some(2), "clap's usage error");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--crash-at"));
}

#[test]
fn forge_needs_a_step() {
    let out = saboteur(&["--forge", "nan"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--at"));
}

#[test]
fn a_mode_without_a_spec_on_stdin_is_refused_like_the_agent() {
    let out = Command::new(env!("CARGO_BIN_EXE_swarm-saboteur"))
        .args(["--crash-at", "3"])
        .stdin(std::process::Stdio::null())
        .output()
        .expect("the saboteur starts");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("agent spec"));
}
