//! The scenario's communication network: which graph, and how it gives the
//! links of each step.

use protocol::{AgentId, Pose, Step, Vec2};
use serde::Serialize;

use super::{topology, LinkSet};

/// The network a scenario names (`[network]` in the config). Every variant
/// has been checked against the team size by the config loader, so
/// [`Network::links_at`] does not fail for the scenario's robots.
///
/// Serialises as in `run.json`: `{"topology": "ring"}`,
/// `{"topology": "star", "hub": 0}`, ...
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "topology", rename_all = "snake_case")]
pub enum Network {
    /// Each robot linked to the previous and the next (section 3.3.5).
    Ring,
    /// A path `0 - 1 - ... - n-1`.
    Line,
    /// Every robot linked to `hub` only.
    Star { hub: AgentId },
    /// Everyone linked to everyone.
    Complete,
    /// Robots laid out row by row, `cols` to a row, linked to their
    /// grid neighbours.
    Grid { cols: u16 },
    /// Robots closer than `radius` metres are linked; recomputed every step
    /// from where the robots are.
    RandomGeometric { radius: f64 },
    /// The listed links, `[from, to]`; both directions unless `directed`.
    Explicit { links: Vec<[AgentId; 2]>, directed: bool },
}

impl Network {
    /// The name used in configs (`topology = "..."`).
    pub fn name(&self) -> &'static str {
        match self {
            Network::Ring => "ring",
            Network::Line => "line",
            Network::Star { .. } => "star",
            Network::Complete => "complete",
            Network::Grid { .. } => "grid",
            Network::RandomGeometric { .. } => "random_geometric",
            Network::Explicit { .. } => "explicit",
        }
    }

    /// Whether the links are the same at every step, whatever the robots do.
    pub fn is_fixed(&self) -> bool {
        !matches!(self, Network::RandomGeometric { .. })
    }

    /// The links up during `step`, for robots at `robots[i]` (robot `i`).
    /// Fixed graphs ignore the poses (and the step); they use only how
    /// many robots there are.
    ///
    /// # Panics
    /// If the network names a robot outside `robots` (impossible for a
    /// validated scenario's own team).
    pub fn links_at(&self, _step: Step, robots: &[Pose]) -> LinkSet {
        let n = robots.len();
        match self {
            Network::Ring => topology::ring(n),
            Network::Line => topology::line(n),
            Network::Star { hub } => topology::star(n, *hub),
            Network::Complete => topology::complete(n),
            Network::Grid { cols } => topology::grid(n, usize::from(*cols)),
            Network::RandomGeometric { radius } => {
                let positions: Vec<Vec2> = robots.iter().map(Pose::position).collect();
                topology::random_geometric(*radius, &positions)
            }
            Network::Explicit { links, directed } => topology::explicit(n, links, *directed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(points: &[(f64, f64)]) -> Vec<Pose> {
        points.iter().map(|&(x, y)| Pose { x, y, theta: 0.0 }).collect()
    }

    #[test]
    fn fixed_networks_ignore_positions() {
        let a = at(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]);
        let b = at(&[(90.0, 9.0), (0.0, 50.0), (3.0, 3.0), (70.0, 70.0)]);
        for net in [
            Network::Ring,
            Network::Line,
            Network::Star { hub: 1 },
            Network::Complete,
            Network::Grid { cols: 2 },
            Network::Explicit { links: vec![[0, 3]], directed: true },
        ] {
            assert!(net.is_fixed());
            assert_eq!(net.links_at(1, &a), net.links_at(40, &b), "{}", net.name());
        }
        assert_eq!(Network::Ring.links_at(1, &a), topology::ring(4));
    }

    #[test]
    fn random_geometric_follows_robots() {
        let net = Network::RandomGeometric { radius: 10.0 };
        assert!(!net.is_fixed());
        let near = at(&[(0.0, 0.0), (5.0, 0.0), (50.0, 0.0)]);
        let far = at(&[(0.0, 0.0), (20.0, 0.0), (25.0, 0.0)]);
        assert_eq!(net.links_at(1, &near).edges(), vec![(0, 1), (1, 0)]);
        assert_eq!(net.links_at(2, &far).edges(), vec![(1, 2), (2, 1)]);
    }

    #[test]
    fn serialises_with_topology_tag() {
        let json = |n: &Network| serde_json::to_value(n).unwrap();
        assert_eq!(json(&Network::Ring), serde_json::json!({"topology": "ring"}));
        assert_eq!(
            json(&Network::RandomGeometric { radius: 40.0 }),
            serde_json::json!({"topology": "random_geometric", "radius": 40.0})
        );
        assert_eq!(
            json(&Network::Explicit { links: vec![[0, 1]], directed: false }),
            serde_json::json!({"topology": "explicit", "links": [[0, 1]], "directed": false})
        );
    }
}
