//! Captures the git commit the build is made from, for `run.json`'s
//! `commit` (`SWARM_GIT_COMMIT`): `git rev-parse HEAD` (uncommitted changes are not
//! marked: the build script reruns only when HEAD moves), or `unknown` outside a git checkout or
//! without git. A build never fails here.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

fn main() {
    // A value given from outside (a packager building from a tarball) wins.
    println!("cargo:rerun-if-env-changed=SWARM_GIT_COMMIT");
    if let Ok(given) = std::env::var("SWARM_GIT_COMMIT") {
        println!("cargo:rustc-env=SWARM_GIT_COMMIT={given}");
        return;
    }
    let commit = git(&["rev-parse", "HEAD"]).filter(|c| !c.is_empty());
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        // A new commit or checkout moves HEAD or its log.
        for file in ["HEAD", "logs/HEAD"] {
            let path = Path::new(&dir).join(file);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
    println!("cargo:rustc-env=SWARM_GIT_COMMIT={}", commit.as_deref().unwrap_or("unknown"));
}
