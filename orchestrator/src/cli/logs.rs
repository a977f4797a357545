//! `swarm logs RUN_DIR [AGENT] [-f]`.

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{bail, Context, Result};

/// Print the agents' logs of a run (`logs/agent-<i>.log`, or `host.log`
/// with `--transport memory`): one agent's, or every agent's with each
/// line prefixed by its file's name. With -f, keep printing what is
/// written until the run ends.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder given to `swarm run --out`.
    pub run_dir: PathBuf,
    /// Only this agent's log.
    pub agent: Option<u16>,
    /// Follow: print lines as they are written, until the run ends.
    #[arg(short, long)]
    pub follow: bool,
}

/// How often a followed log is read again.
const POLL: Duration = Duration::from_millis(200);

/// One log being read: where it is, how far it has been read, and the
/// part of a line not yet ended.
struct Tail {
    path: PathBuf,
    label: Option<String>,
    offset: u64,
    partial: Vec<u8>,
}

impl Tail {
    fn new(path: PathBuf, label: Option<String>) -> Self {
        Tail { path, label, offset: 0, partial: Vec::new() }
    }

    /// Prints the complete lines written since the last call (all of it
    /// with `flush`). A file that shrank (a restarted agent's new file)
    /// is read from its start.
    fn pump(&mut self, out: &mut impl Write, flush: bool) -> std::io::Result<()> {
        let Ok(mut file) = std::fs::File::open(&self.path) else { return Ok(()) };
        let len = file.metadata()?.len();
        if len < self.offset {
            self.offset = 0;
            self.partial.clear();
        }
        file.seek(SeekFrom::Start(self.offset))?;
        let mut bytes = Vec::new();
        file.take(len - self.offset).read_to_end(&mut bytes)?;
        self.offset += bytes.len() as u64;
        self.partial.extend_from_slice(&bytes);
        let cut = if flush { self.partial.len() } else { self.partial.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1) };
        let ready: Vec<u8> = self.partial.drain(..cut).collect();
        for line in ready.split_inclusive(|b| *b == b'\n') {
            if let Some(label) = &self.label {
                write!(out, "{label} | ")?;
            }
            out.write_all(line)?;
            if !line.ends_with(b"\n") {
                out.write_all(b"\n")?;
            }
        }
        out.flush()
    }
}

/// The agents' logs of `run_dir`, agent-0 first (numerically), host.log last.
fn log_files(run_dir: &Path) -> Result<Vec<(u32, PathBuf)>> {
    let dir = run_dir.join("logs");
    let read = std::fs::read_dir(&dir).with_context(|| format!("no logs in {}", run_dir.display()))?;
    let mut files: Vec<(u32, PathBuf)> = read
        .flatten()
        .filter_map(|f| {
            let name = f.file_name().to_string_lossy().into_owned();
            let rank = match name.strip_prefix("agent-").and_then(|n| n.strip_suffix(".log")) {
                Some(i) => i.parse().ok()?,
                None if name == "host.log" => u32::MAX,
                None => return None,
            };
            Some((rank, f.path()))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// Whether a run still writes into `run_dir`: its `.lock` names a live pid.
pub fn run_alive(run_dir: &Path) -> bool {
    std::fs::read_to_string(run_dir.join(".lock"))
        .ok()
        .and_then(|t| t.trim().parse::<u32>().ok())
        .is_some_and(orchestrator::registry::pid_alive)
}

pub fn main(args: &Args) -> Result<()> {
    let mut tails = match args.agent {
        Some(a) => {
            let file = args.run_dir.join("logs").join(format!("agent-{a}.log"));
            let host = args.run_dir.join("logs").join("host.log");
            if !file.exists() && host.exists() {
                // One process ran every robot: its lines name the robot.
                vec![Tail::new(host, None)]
            } else if !file.exists() && !args.follow {
                bail!("no log of agent {a} in {}", args.run_dir.display());
            } else {
                vec![Tail::new(file, None)]
            }
        }
        None => log_files(&args.run_dir)?
            .into_iter()
            .map(|(_, p)| {
                let label = p.file_stem().map(|s| s.to_string_lossy().into_owned());
                Tail::new(p, label)
            })
            .collect(),
    };
    let mut out = std::io::stdout().lock();
    for t in &mut tails {
        t.pump(&mut out, !args.follow)?;
    }
    if !args.follow {
        return Ok(());
    }
    loop {
        let alive = run_alive(&args.run_dir);
        if args.agent.is_none() {
            // Logs that appear later (agents spawned after the first read).
            for (_, p) in log_files(&args.run_dir)? {
                if !tails.iter().any(|t| t.path == p) {
                    let label = p.file_stem().map(|s| s.to_string_lossy().into_owned());
                    tails.push(Tail::new(p, label));
                }
            }
        }
        for t in &mut tails {
            t.pump(&mut out, !alive)?;
        }
        if !alive {
            return Ok(());
        }
        std::thread::sleep(POLL);
    }
}
