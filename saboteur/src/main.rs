//! `swarm-saboteur`: the normal agent, misbehaving on purpose from a chosen
//! step, for the tests of what a broken robot can do to a swarm. Run it
//! for a robot with `program = ".../swarm-saboteur"` and `args = [...]` in
//! the robot's `[[robots]]` table. Not for real swarms.

mod wire;

use clap::{ArgGroup, Parser, ValueEnum};

/// The normal agent, except from step `K` on it breaks in one way.
#[derive(Parser, Debug)]
#[command(version, group(ArgGroup::new("mode").required(true).args(["crash_at", "crash_after", "hang_at", "flood_at", "garbage_at", "forge"])))]
struct Cli {
    /// Abort (SIGABRT) on receiving tick K, before sending anything of it.
    #[arg(long, value_name = "K")]
    crash_at: Option<u32>,
    /// Abort on the first tick at or after K: a restarted process crashes
    /// again at once.
    #[arg(long, value_name = "K")]
    crash_after: Option<u32>,
    /// Stop on tick K: never report or send again (still alive).
    #[arg(long, value_name = "K")]
    hang_at: Option<u32>,
    /// From step K, send each step's message `--copies` extra times.
    #[arg(long, value_name = "K")]
    flood_at: Option<u32>,
    /// Extra copies per step when flooding.
    #[arg(long, default_value_t = 200)]
    copies: u32,
    /// From step K, send bytes that are no message instead of the message.
    #[arg(long, value_name = "K")]
    garbage_at: Option<u32>,
    /// From step `--at`, send a well-formed but wrong message instead.
    #[arg(long, requires = "at")]
    forge: Option<Forgery>,
    #[arg(long, value_name = "K")]
    at: Option<u32>,
}

/// What a forged message gets wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Forgery {
    /// Another swarm's id in the header.
    ForeignSwarm,
    /// Another robot's id as the sender.
    WrongSender,
    /// A step two ahead of the real one.
    FutureStep,
    /// A consensus PDF of one cell more than the grid.
    WrongGrid,
    /// NaN in every pair's pose.
    Nan,
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let mode = match (&cli, cli.forge) {
        (Cli { crash_at: Some(k), .. }, _) => wire::Mode::CrashAt(*k),
        (Cli { crash_after: Some(k), .. }, _) => wire::Mode::CrashAfter(*k),
        (Cli { hang_at: Some(k), .. }, _) => wire::Mode::HangAt(*k),
        (Cli { flood_at: Some(k), copies, .. }, _) => wire::Mode::Flood { from: *k, copies: *copies },
        (Cli { garbage_at: Some(k), .. }, _) => wire::Mode::Garbage(*k),
        (Cli { at: Some(k), .. }, Some(forgery)) => wire::Mode::Forge { from: *k, forgery },
        // clap requires one mode, and `--at` with `--forge`.
        _ => return std::process::ExitCode::from(2),
    };
    agent::process::main_with(|spec, ports| wire::Saboteur::new(spec, ports, mode))
}
