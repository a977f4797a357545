//! `swarm list`.

use anyhow::Result;
use orchestrator::registry::{self, RunEntry};
use protocol::control::{Action, ControlReply};
use serde_json::json;

/// List the swarms running on this machine (this user's): id, scenario,
/// step, live agents, start time and run folder, for `swarm ctl` and
/// `swarm logs`.
#[derive(clap::Args)]
pub struct Args {
    /// One JSON object per run, in an array.
    #[arg(long)]
    pub json: bool,
}

/// What the run's control socket says now: (step, steps, live agents, paused).
fn status(entry: &RunEntry) -> Option<(u32, u32, usize, bool)> {
    match orchestrator::control::client::send(&entry.run_dir, Action::Status) {
        Ok(ControlReply::Status(s)) => Some((s.step, s.steps, s.live.len(), s.paused)),
        _ => None,
    }
}

pub fn main(args: &Args) -> Result<()> {
    let runs = registry::running();
    let rows: Vec<_> = runs.iter().map(|e| (e, status(e))).collect();
    if args.json {
        let list: Vec<_> = rows
            .iter()
            .map(|(e, s)| {
                json!({
                    "swarm_id": e.swarm_id,
                    "name": e.name,
                    "run_dir": e.run_dir,
                    "pid": e.pid,
                    "agents": e.agents,
                    "steps": e.steps,
                    "started": e.started,
                    "step": s.map(|s| s.0),
                    "live_agents": s.map(|s| s.2),
                    "paused": s.map(|s| s.3),
                    "live": e.live,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    if rows.is_empty() {
        println!("no swarm is running (registry: {})", registry::dir().display());
        return Ok(());
    }
    println!("{:<16}  {:<20}  {:>11}  {:>6}  {:<19}  RUN DIR", "ID", "SCENARIO", "STEP", "LIVE", "STARTED (UTC)");
    for (e, s) in rows {
        let (step, live) = match s {
            Some((k, n, live, paused)) => (format!("{k}/{n}{}", if paused { " P" } else { "" }), format!("{live}/{}", e.agents)),
            None => ("?".to_owned(), "?".to_owned()),
        };
        let view = e.live.as_ref().map(|u| format!("  (live view: {u})")).unwrap_or_default();
        println!("{:<16}  {:<20}  {:>11}  {:>6}  {:<19}  {}{view}", e.swarm_id, e.name, step, live, utc(e.started), e.run_dir.display());
    }
    Ok(())
}

/// `YYYY-MM-DD HH:MM:SS` of Unix seconds, UTC (days to a civil date:
/// Howard Hinnant's algorithm).
pub fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_dates() {
        assert_eq!(super::utc(0), "1970-01-01 00:00:00");
        assert_eq!(super::utc(951_782_400), "2000-02-29 00:00:00");
        assert_eq!(super::utc(1_797_441_296), "2026-12-16 17:14:56");
    }
}
