//! File descriptors a run needs. iceoryx2 holds about 14 per peer in each
//! process of a full mesh, and the orchestrator one subscriber, listener,
//! publisher and notifier per agent: 64 agents need over 1000 in `swarm`,
//! past the usual soft limit of 1024. Agents inherit the raised limit.

/// Descriptors a process of an `n_agents` swarm may hold, with room for the
/// record's files and the process's own.
pub fn needed(n_agents: usize) -> u64 {
    256 + 24 * n_agents as u64
}

/// Why the limit could not be raised far enough.
#[derive(Debug, thiserror::Error)]
pub enum FdLimitError {
    #[error("cannot read or raise RLIMIT_NOFILE: {0}")]
    Os(#[from] std::io::Error),
    #[error("a swarm of {n_agents} needs {needed} file descriptors; the hard limit allows {allowed} (raise it with `ulimit -Hn`)")]
    TooLow { n_agents: usize, needed: u64, allowed: u64 },
}

/// Raises the soft limit to what `n_agents` need (never lowers it).
/// Returns the soft limit in force afterwards.
pub fn raise_for(n_agents: usize) -> Result<u64, FdLimitError> {
    let needed = needed(n_agents);
    let allowed = rlimit::increase_nofile_limit(needed)?;
    if allowed < needed {
        return Err(FdLimitError::TooLow { n_agents, needed, allowed });
    }
    Ok(allowed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raising_leaves_at_least_what_the_swarm_needs() {
        let (_, hard) = rlimit::Resource::NOFILE.get().unwrap();
        let n = 64;
        match raise_for(n) {
            Ok(soft) => {
                assert!(soft >= needed(n));
                assert_eq!(rlimit::Resource::NOFILE.get().unwrap().0, soft);
            }
            Err(FdLimitError::TooLow { allowed, .. }) => assert_eq!(allowed, hard),
            Err(e) => panic!("{e}"),
        }
    }
}
