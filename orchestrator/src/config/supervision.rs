//! `[supervision]` and the robots' `program` overrides: how the
//! scenario's processes are run and restarted.

use super::check::{self, Checked};
use super::key::Key;
use super::raw::{RawRobot, RawSupervision};
use crate::supervise::{AgentProgram, RestartPolicy, Supervision};

/// Most restarts per robot: past this a crashing agent is a crash loop.
pub const MAX_RESTARTS: i64 = 100;
/// `max_restarts` when `restart = "on-failure"` does not say.
pub const DEFAULT_MAX_RESTARTS: u32 = 3;

pub(crate) fn supervision(
    key: &Key,
    raw: Option<&RawSupervision>,
    robots_key: &Key,
    robots: &[RawRobot],
) -> Checked<Supervision> {
    let restart = match raw {
        None => RestartPolicy::Never,
        Some(s) => restart(key, s)?,
    };
    let programs = robots
        .iter()
        .enumerate()
        .map(|(i, r)| program(&robots_key.index(i), r))
        .collect::<Checked<Vec<_>>>()?;
    Ok(Supervision { restart, programs, hosts: Default::default() })
}

fn restart(key: &Key, raw: &RawSupervision) -> Checked<RestartPolicy> {
    let limit_key = key.field("max_restarts");
    match (raw.restart.as_deref(), raw.max_restarts) {
        (None | Some("never"), None) => Ok(RestartPolicy::Never),
        (None | Some("never"), Some(_)) => {
            Err(limit_key.problem("is only taken with restart = \"on-failure\""))
        }
        (Some("on-failure"), limit) => {
            let limit = match limit {
                Some(l) => check::int_in(&limit_key, l, 1, MAX_RESTARTS)?,
                None => i64::from(DEFAULT_MAX_RESTARTS),
            };
            Ok(RestartPolicy::OnFailure { limit: u32::try_from(limit).unwrap_or(DEFAULT_MAX_RESTARTS) })
        }
        (Some(other), _) => {
            Err(check::unknown(&key.field("restart"), "restart policy", other, &["never", "on-failure"]))
        }
    }
}

fn program(key: &Key, robot: &RawRobot) -> Checked<Option<AgentProgram>> {
    match (&robot.program, &robot.args) {
        (None, None) => Ok(None),
        (None, Some(_)) => Err(key.field("args").problem("is only taken with program")),
        (Some(path), args) => {
            if path.trim().is_empty() {
                return Err(key.field("program").problem("must be a path to an executable, got \"\""));
            }
            Ok(Some(AgentProgram { path: path.into(), args: args.clone().unwrap_or_default() }))
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::supervise::{AgentProgram, RestartPolicy};

    const TEAM: &str = r#"
[run]
steps = 10
[field]
x = [0.0, 10.0]
y = [0.0, 10.0]
nx = 10
ny = 10
[network]
topology = "ring"
[[targets]]
motion = { kind = "static", at = [5.0, 5.0] }
[[robots]]
sensor = { kind = "range", sigma = 1.0 }
motion = { kind = "static", at = [1.0, 1.0] }
[[robots]]
sensor = { kind = "range", sigma = 1.0 }
motion = { kind = "static", at = [9.0, 9.0] }
program = "/opt/other-agent"
args = ["--fast"]
"#;

    fn parse(extra: &str) -> Result<crate::scenario::Scenario, super::super::ConfigError> {
        super::super::parse(&format!("{TEAM}{extra}"), Path::new("t.toml"))
    }

    #[test]
    fn the_policy_defaults_to_never_and_on_failure_to_three_restarts() {
        assert_eq!(parse("").unwrap().supervision.restart, RestartPolicy::Never);
        let s = parse("[supervision]\nrestart = \"on-failure\"\n").unwrap();
        assert_eq!(s.supervision.restart, RestartPolicy::OnFailure { limit: super::DEFAULT_MAX_RESTARTS });
        let s = parse("[supervision]\nrestart = \"on-failure\"\nmax_restarts = 7\n").unwrap();
        assert_eq!(s.supervision.restart, RestartPolicy::OnFailure { limit: 7 });
    }

    #[test]
    fn a_robot_may_run_another_program() {
        let s = parse("").unwrap();
        let other = AgentProgram { path: "/opt/other-agent".into(), args: vec!["--fast".into()] };
        assert_eq!(s.supervision.programs, vec![None, Some(other.clone())]);
        let normal = AgentProgram { path: "/bin/agent".into(), args: vec![] };
        assert_eq!(s.supervision.program(0, &normal), normal);
        assert_eq!(s.supervision.program(1, &normal), other);
        assert_eq!(s.record_json()["agents"][1]["program"]["path"], "/opt/other-agent");
    }

    #[test]
    fn bad_policies_are_refused_naming_the_key() {
        for (extra, key) in [
            ("[supervision]\nrestart = \"always\"\n", "supervision.restart"),
            ("[supervision]\nmax_restarts = 2\n", "supervision.max_restarts"),
            ("[supervision]\nrestart = \"on-failure\"\nmax_restarts = 0\n", "supervision.max_restarts"),
            ("[supervision]\nrestart = \"on-failure\"\nmax_restarts = 101\n", "supervision.max_restarts"),
            ("[supervision]\nretries = 2\n", "supervision"),
        ] {
            let e = parse(extra).unwrap_err();
            assert!(e.key().is_some_and(|k| k.starts_with(key)), "{extra}: {e}");
        }
    }
}
