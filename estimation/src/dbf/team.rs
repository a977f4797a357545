//! The team a DBF is built for, checked the same way for LIFO and FIFO.

use protocol::sensor::SensorSpec;
use protocol::{AgentId, TargetId};

use super::error::BuildError;
use crate::sensor::validate;

/// Checks that robot `own` is one of a team with these sensors, that the
/// team and the targets fit their ids, and that every sensor is usable.
/// Returns the team's size.
pub(crate) fn check_team(own: AgentId, sensors: &[SensorSpec], targets: usize) -> Result<usize, BuildError> {
    let n = sensors.len();
    if n == 0 {
        return Err(BuildError::NoAgents);
    }
    if n > usize::from(AgentId::MAX) {
        return Err(BuildError::TooManyAgents(n));
    }
    if targets > usize::from(TargetId::MAX) + 1 {
        return Err(BuildError::TooManyTargets(targets));
    }
    if usize::from(own) >= n {
        return Err(BuildError::OwnOutOfRange { own, n });
    }
    for (agent, s) in sensors.iter().enumerate() {
        validate(s).map_err(|source| BuildError::Sensor { agent, source })?;
    }
    Ok(n)
}
