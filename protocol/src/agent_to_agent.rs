//! What robots send each other at the end of a step: one message per step on
//! the sender's own service, carrying one payload per estimator it runs.

use serde::{Deserialize, Serialize};

use crate::model::EstimatorKind;
use crate::sensor::Reading;
use crate::{AgentId, Header, Pose, Step, TargetId};

/// A state-measurement pair: where robot `agent` was at step `step` and what
/// it read of each target then.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    pub agent: AgentId,
    pub step: Step,
    pub pose: Pose,
    pub readings: Vec<TargetReading>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetReading {
    pub target: TargetId,
    pub reading: Reading,
}

/// One row of a track list (ALGORITHMS.md section 4): as far as the sender knows,
/// robot `j` (the row's index) holds or has fused every robot's pairs of all
/// times before `time`, and of `time` the pairs of the robots whose bit is
/// set in `has` (bit `l % 8` of byte `l / 8` for robot `l`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrackRow {
    pub time: Step,
    pub has: Vec<u8>,
}

impl TrackRow {
    /// Bytes of the bitmap for a swarm of `n` robots.
    pub fn bitmap_len(n: usize) -> usize {
        n.div_ceil(8)
    }

    pub fn has(&self, robot: usize) -> bool {
        self.has.get(robot / 8).is_some_and(|b| b & (1 << (robot % 8)) != 0)
    }

    pub fn set(&mut self, robot: usize) {
        if let Some(b) = self.has.get_mut(robot / 8) {
            *b |= 1 << (robot % 8);
        }
    }
}

/// The communication buffer of one estimator.
///
/// The particle-filter estimators exchange exactly what their grid twins
/// do, under a variant of their own: an agent running both keeps two
/// buffers, and each payload must reach the estimator that sent it. Variant
/// order is the wire format: new variants go at the end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Payload {
    /// LIFO: at most one pair per robot, the latest the sender knows.
    Lifo(Vec<Pair>),
    /// FIFO: every pair the sender holds, and its track list (one row per
    /// robot, indexed by agent id).
    Fifo { pairs: Vec<Pair>, track_list: Vec<TrackRow> },
    /// LIFO-PF: the same buffer as [`Payload::Lifo`].
    LifoPf(Vec<Pair>),
    /// FIFO-PF: the same buffer and track list as [`Payload::Fifo`].
    FifoPf { pairs: Vec<Pair>, track_list: Vec<TrackRow> },
    /// CbDF: the sender's PDF of every target (row-major `(ny, nx)`), in
    /// round `round` (1-based) of the consensus of `header.step`.
    Cbdf { round: u32, pdfs: Vec<Vec<f64>> },
}

impl Payload {
    pub fn kind(&self) -> EstimatorKind {
        match self {
            Payload::Lifo(_) => EstimatorKind::Lifo,
            Payload::Fifo { .. } => EstimatorKind::Fifo,
            Payload::LifoPf(_) => EstimatorKind::LifoPf,
            Payload::FifoPf { .. } => EstimatorKind::FifoPf,
            Payload::Cbdf { .. } => EstimatorKind::Cbdf,
        }
    }

    pub fn pairs(&self) -> &[Pair] {
        match self {
            Payload::Lifo(pairs)
            | Payload::Fifo { pairs, .. }
            | Payload::LifoPf(pairs)
            | Payload::FifoPf { pairs, .. } => pairs,
            Payload::Cbdf { .. } => &[],
        }
    }

    /// The consensus round a payload belongs to; `None` for the buffers,
    /// which are sent once per step.
    pub fn round(&self) -> Option<u32> {
        match self {
            Payload::Cbdf { round, .. } => Some(*round),
            _ => None,
        }
    }

    /// The track list of a FIFO payload (either filter), `None` for LIFO.
    pub fn track_list(&self) -> Option<&[TrackRow]> {
        match self {
            Payload::Fifo { track_list, .. } | Payload::FifoPf { track_list, .. } => {
                Some(track_list)
            }
            Payload::Lifo(_) | Payload::LifoPf(_) | Payload::Cbdf { .. } => None,
        }
    }
}

/// One robot's message of one step (`header.step` is the step at whose end
/// it was sent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentMessage {
    pub header: Header,
    pub payloads: Vec<Payload>,
    /// The sender's own readings of people this step (chapter 5, issue 15
    /// item 4): raw readings, never estimates, which would count a reading
    /// twice once fused again (ALGORITHMS.md, "Sharing what robots see of
    /// a person"). Empty for robots that sense no person.
    pub people: Vec<crate::people::PersonPair>,
}

impl crate::Message for AgentMessage {}
