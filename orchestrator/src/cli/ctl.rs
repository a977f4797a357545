//! `swarm ctl RUN_DIR COMMAND...`.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Subcommand;
use protocol::control::{Action, ControlReply};
use protocol::AgentId;

/// Steer a running swarm: links, partitions, loss, agents, the clock.
#[derive(clap::Args)]
pub struct Args {
    /// The run folder given to `swarm run --out`.
    pub run_dir: PathBuf,
    #[command(subcommand)]
    pub command: CtlCommand,
}

#[derive(Subcommand)]
pub enum CtlCommand {
    /// Take the link A-B down (both ways unless --oneway: only A -> B).
    LinkDown { a: AgentId, b: AgentId, #[arg(long)] oneway: bool },
    /// Bring the link A-B up (both ways unless --oneway).
    LinkUp { a: AgentId, b: AgentId, #[arg(long)] oneway: bool },
    /// Take every link to and from agent A down.
    Isolate { agent: AgentId },
    /// Keep only links inside each group, e.g. `partition 0,1,2 3,4,5`.
    Partition {
        #[arg(required = true, num_args = 1..)]
        groups: Vec<String>,
    },
    /// Undo every link-down, isolation and partition (loss stays).
    Heal,
    /// Drop messages with probability P, on every link or on A-B only.
    Loss { p: f64, a: Option<AgentId>, b: Option<AgentId>, #[arg(long)] oneway: bool },
    /// SIGKILL agent A's process.
    Kill { agent: AgentId },
    /// Start agent A again after it died or was killed.
    Restart { agent: AgentId },
    /// Hold the clock before the next step.
    Pause,
    /// Let the clock go on.
    Resume,
    /// Print the step, the live agents and the links up.
    Status {
        /// Print them again whenever the step changes, until the run ends.
        #[arg(long)]
        watch: bool,
        /// With --watch: how often to ask, in seconds.
        #[arg(long, default_value_t = 0.5, requires = "watch")]
        interval: f64,
    },
}

fn parse_group(text: &str) -> Result<Vec<AgentId>> {
    text.split(',')
        .map(|id| id.trim().parse::<AgentId>().map_err(|_| anyhow::anyhow!("{id:?} in group {text:?} is not an agent id")))
        .collect()
}

fn action(command: &CtlCommand) -> Result<Action> {
    Ok(match command {
        CtlCommand::LinkDown { a, b, oneway } => Action::LinkDown { a: *a, b: *b, oneway: *oneway },
        CtlCommand::LinkUp { a, b, oneway } => Action::LinkUp { a: *a, b: *b, oneway: *oneway },
        CtlCommand::Isolate { agent } => Action::Isolate { agent: *agent },
        CtlCommand::Partition { groups } => {
            Action::Partition { groups: groups.iter().map(|g| parse_group(g)).collect::<Result<_>>()? }
        }
        CtlCommand::Heal => Action::Heal,
        CtlCommand::Loss { p, a, b, oneway } => {
            let link = match (a, b) {
                (Some(a), Some(b)) => Some((*a, *b)),
                (None, None) => None,
                _ => bail!("loss takes both ends of a link, or none for every link"),
            };
            Action::Loss { p: *p, link, oneway: *oneway }
        }
        CtlCommand::Kill { agent } => Action::Kill { agent: *agent },
        CtlCommand::Restart { agent } => Action::Restart { agent: *agent },
        CtlCommand::Pause => Action::Pause,
        CtlCommand::Resume => Action::Resume,
        CtlCommand::Status { .. } => Action::Status,
    })
}

fn print_status(s: &protocol::control::Status) {
    let links: Vec<String> = s.links_up.iter().map(|(a, b)| format!("{a}->{b}")).collect();
    println!("step {}/{}{}", s.step, s.steps, if s.paused { " (paused)" } else { "" });
    println!("live agents: {:?}", s.live);
    println!("links up ({}): {}", links.len(), links.join(" "));
}

/// `status --watch`: a status whenever it changes, until the run ends
/// (its socket goes away), then exit 0.
fn watch(run_dir: &std::path::Path, interval: f64) -> Result<()> {
    let interval = std::time::Duration::from_secs_f64(interval.clamp(0.05, 3600.0));
    let mut last = None;
    loop {
        match orchestrator::control::client::send(run_dir, Action::Status) {
            Ok(ControlReply::Status(s)) => {
                if last.as_ref() != Some(&s) {
                    print_status(&s);
                    println!();
                    use std::io::Write;
                    let _ = std::io::stdout().flush();
                    last = Some(s);
                }
            }
            Ok(other) => bail!("status: unexpected reply {other:?}"),
            Err(e) if last.is_none() => return Err(e.into()),
            Err(_) => {
                println!("the run has ended");
                return Ok(());
            }
        }
        std::thread::sleep(interval);
    }
}

pub fn main(args: &Args) -> Result<()> {
    if let CtlCommand::Status { watch: true, interval } = args.command {
        return watch(&args.run_dir, interval);
    }
    let action = action(&args.command)?;
    let name = action.name();
    match orchestrator::control::client::send(&args.run_dir, action)? {
        ControlReply::Accepted { effective_step } => {
            println!("{name}: accepted, takes effect at step {effective_step}");
            Ok(())
        }
        ControlReply::Refused { reason } => bail!("{name} refused: {reason}"),
        ControlReply::Status(s) => {
            print_status(&s);
            Ok(())
        }
    }
}
