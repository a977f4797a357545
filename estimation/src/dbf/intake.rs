//! A pair as the filters consume it: readings indexed by target, each
//! checked against the sending robot's sensor model once, when the pair
//! first arrives, rather than every time a moving target re-fuses it.

use protocol::agent_to_agent::Pair;
use protocol::sensor::{Reading, SensorSpec};
use protocol::{AgentId, Pose, Step, TargetId};

use crate::filter::Observation;
use crate::sensor::fits;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fusable {
    pub(crate) agent: AgentId,
    pub(crate) step: Step,
    pub(crate) pose: Pose,
    /// Slot `t` holds the reading of target `t`, if the pair had one.
    readings: Vec<Option<Reading>>,
}

impl Fusable {
    /// Takes the readings of `pair` that `spec` (the sender's sensor) can
    /// have produced, one per target. Returns the pair and how many
    /// readings were refused: unknown target, wrong shape for the model,
    /// or a second reading of the same target (a sensor reads each target
    /// once per step; the first one stands).
    pub(crate) fn from_pair(pair: &Pair, spec: &SensorSpec, n_targets: usize) -> (Fusable, u64) {
        let mut readings = vec![None; n_targets];
        let mut refused = 0;
        for r in &pair.readings {
            match readings.get_mut(usize::from(r.target)) {
                Some(slot @ None) if fits(spec, &r.reading) => *slot = Some(r.reading),
                _ => refused += 1,
            }
        }
        let f = Fusable { agent: pair.agent, step: pair.step, pose: pair.pose, readings };
        (f, refused)
    }

    /// This pair's reading of `target`, ready for [`update`](crate::filter::update).
    pub(crate) fn observation<'a>(
        &self,
        target: TargetId,
        spec: &'a SensorSpec,
    ) -> Option<Observation<'a>> {
        let reading = (*self.readings.get(usize::from(target))?)?;
        Some(Observation { spec, pose: self.pose, reading })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::agent_to_agent::TargetReading;
    use protocol::sensor::{SensorDomain, SensorModel};
    use protocol::Vec2;

    #[test]
    fn keeps_fitting_readings_per_target() {
        let spec = SensorSpec {
            model: SensorModel::Range { sigma: 1.0 },
            domain: SensorDomain::default(),
        };
        let readings = vec![
            TargetReading { target: 1, reading: Reading::Scalar(2.0) },
            TargetReading { target: 0, reading: Reading::Planar(Vec2::new(1.0, 1.0)) }, // wrong shape
            TargetReading { target: 1, reading: Reading::Scalar(9.0) },                 // duplicate
            TargetReading { target: 7, reading: Reading::Miss }, // no such target
            TargetReading { target: 2, reading: Reading::Miss },
        ];
        let pair = Pair { agent: 3, step: 5, pose: Pose::default(), readings };
        let (f, refused) = Fusable::from_pair(&pair, &spec, 3);
        assert_eq!(refused, 3);
        assert!(f.observation(0, &spec).is_none());
        assert_eq!(f.observation(1, &spec).map(|o| o.reading), Some(Reading::Scalar(2.0)));
        assert_eq!(f.observation(2, &spec).map(|o| o.reading), Some(Reading::Miss));
        assert!(f.observation(9, &spec).is_none());
    }
}
