//! The scenario's communication network: a [`Topology`] that gives the base
//! links of each step, and optional random loss on top of it.

use protocol::{AgentId, Pose, Step, Vec2};
use serde::Serialize;

use super::loss::RandomLoss;
use super::schedule::Schedule;
use super::switching::Switching;
use super::{topology, LinkSet};

/// The graph a scenario names (`[network] topology = ...`). Every variant
/// has been checked against the team size by the config loader, so
/// [`Network::links_at`] does not fail for the scenario's robots.
///
/// Serialises as in `run.json`: `{"topology": "ring"}`,
/// `{"topology": "star", "hub": 0}`, ...
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "topology", rename_all = "snake_case")]
pub enum Topology {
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
    /// A seeded random sequence over a set of graphs (section 3.4.6).
    Switching(Switching),
    /// Link sets given step by step.
    Schedule(Schedule),
}

impl Topology {
    /// The name used in configs (`topology = "..."`).
    pub fn name(&self) -> &'static str {
        match self {
            Topology::Ring => "ring",
            Topology::Line => "line",
            Topology::Star { .. } => "star",
            Topology::Complete => "complete",
            Topology::Grid { .. } => "grid",
            Topology::RandomGeometric { .. } => "random_geometric",
            Topology::Explicit { .. } => "explicit",
            Topology::Switching(_) => "switching",
            Topology::Schedule(_) => "schedule",
        }
    }

    /// Whether the links are the same at every step, whatever the robots do.
    pub fn is_fixed(&self) -> bool {
        !matches!(
            self,
            Topology::RandomGeometric { .. } | Topology::Switching(_) | Topology::Schedule(_)
        )
    }

    /// Every link this topology can ever have over `n` robots (for a
    /// switching topology or a schedule, the union of its link sets);
    /// `None` for `random_geometric`, where any pair may come into range.
    pub fn possible_links(&self, n: usize) -> Option<LinkSet> {
        match self {
            Topology::RandomGeometric { .. } => None,
            Topology::Switching(s) => Some(s.union(n)),
            Topology::Schedule(s) => {
                let mut all = LinkSet::new(n);
                for &[a, b] in s.schedule.iter().flat_map(|e| &e.links) {
                    all.add(a, b);
                }
                Some(all)
            }
            fixed => Some(fixed.links_at(1, &vec![Pose::default(); n])),
        }
    }

    /// The links up during `step`, for robots at `robots[i]` (robot `i`).
    /// Only `random_geometric` looks at the poses; the others use only how
    /// many robots there are (and switching and schedules the step).
    ///
    /// # Panics
    /// If the topology names a robot outside `robots` (impossible for a
    /// validated scenario's own team).
    pub fn links_at(&self, step: Step, robots: &[Pose]) -> LinkSet {
        let n = robots.len();
        match self {
            Topology::Ring => topology::ring(n),
            Topology::Line => topology::line(n),
            Topology::Star { hub } => topology::star(n, *hub),
            Topology::Complete => topology::complete(n),
            Topology::Grid { cols } => topology::grid(n, usize::from(*cols)),
            Topology::RandomGeometric { radius } => {
                let positions: Vec<Vec2> = robots.iter().map(Pose::position).collect();
                topology::random_geometric(*radius, &positions)
            }
            Topology::Explicit { links, directed } => topology::explicit(n, links, *directed),
            Topology::Switching(s) => s.links_at(step, n),
            Topology::Schedule(s) => s.links_at(step, n),
        }
    }
}

/// The scenario's network (`[network]`): the base topology, then random
/// loss if the config sets `loss`. What the control plane does to links
/// (`links::control`) comes on top of this, in the clock.
///
/// Serialises as its topology with `"loss": {"p", "seed"}` added when set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Network {
    #[serde(flatten)]
    pub topology: Topology,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss: Option<RandomLoss>,
}

impl From<Topology> for Network {
    /// The topology without loss.
    fn from(topology: Topology) -> Self {
        Self { topology, loss: None }
    }
}

impl Network {
    /// The topology's name (`topology = "..."`).
    pub fn name(&self) -> &'static str {
        self.topology.name()
    }

    /// Whether the links are the same at every step: a fixed topology and
    /// no loss.
    pub fn is_fixed(&self) -> bool {
        self.topology.is_fixed() && self.loss.is_none_or(|l| l.p == 0.0)
    }

    /// The links up during `step` for robots at `robots[i]`: the
    /// topology's, less those lost at this step. A pure function of the
    /// step and the poses.
    ///
    /// # Panics
    /// As [`Topology::links_at`].
    pub fn links_at(&self, step: Step, robots: &[Pose]) -> LinkSet {
        let mut links = self.topology.links_at(step, robots);
        if let Some(loss) = &self.loss {
            loss.apply(&mut links, step);
        }
        links
    }

    /// The links of steps `1..=steps` for robots that follow `poses(step)`:
    /// the sequence [`super::fjsc`] checks.
    pub fn sequence(&self, steps: Step, mut poses: impl FnMut(Step) -> Vec<Pose>) -> Vec<LinkSet> {
        (1..=steps).map(|k| self.links_at(k, &poses(k))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::links::switching::{fig3_12, Order};
    use serde_json::json;

    fn at(points: &[(f64, f64)]) -> Vec<Pose> {
        points.iter().map(|&(x, y)| Pose { x, y, theta: 0.0 }).collect()
    }

    #[test]
    fn fixed_networks_ignore_positions() {
        let a = at(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]);
        let b = at(&[(90.0, 9.0), (0.0, 50.0), (3.0, 3.0), (70.0, 70.0)]);
        for t in [
            Topology::Ring,
            Topology::Line,
            Topology::Star { hub: 1 },
            Topology::Complete,
            Topology::Grid { cols: 2 },
            Topology::Explicit { links: vec![[0, 3]], directed: true },
        ] {
            let net = Network::from(t);
            assert!(net.is_fixed());
            assert_eq!(net.links_at(1, &a), net.links_at(40, &b), "{}", net.name());
        }
        assert_eq!(Network::from(Topology::Ring).links_at(1, &a), topology::ring(4));
    }

    #[test]
    fn random_geometric_follows_robots() {
        let net = Network::from(Topology::RandomGeometric { radius: 10.0 });
        assert!(!net.is_fixed());
        let near = at(&[(0.0, 0.0), (5.0, 0.0), (50.0, 0.0)]);
        let far = at(&[(0.0, 0.0), (20.0, 0.0), (25.0, 0.0)]);
        assert_eq!(net.links_at(1, &near).edges(), vec![(0, 1), (1, 0)]);
        assert_eq!(net.links_at(2, &far).edges(), vec![(1, 2), (2, 1)]);
    }

    #[test]
    fn loss_thins_any_topology() {
        let robots = at(&[(0.0, 0.0); 8]);
        let net =
            Network { topology: Topology::Complete, loss: Some(RandomLoss { p: 0.5, seed: 3 }) };
        assert!(!net.is_fixed());
        let seq = net.sequence(20, |_| robots.clone());
        assert!(seq.iter().all(|l| l.edges().iter().all(|&(a, b)| a != b)));
        assert!(seq.windows(2).any(|w| w[0] != w[1]), "loss changes from step to step");
        assert_eq!(seq, net.sequence(20, |_| robots.clone()), "and is the same every time");
        let total: usize = seq.iter().map(LinkSet::len).sum();
        // 20 * 56 links kept with probability 1/2: sd ~ 17.
        assert!((480..=640).contains(&total), "{total}");
    }

    #[test]
    fn serialises_with_topology_tag() {
        let json = |n: Network| serde_json::to_value(n).unwrap();
        assert_eq!(json(Topology::Ring.into()), json!({"topology": "ring"}));
        assert_eq!(
            json(Topology::RandomGeometric { radius: 40.0 }.into()),
            json!({"topology": "random_geometric", "radius": 40.0})
        );
        assert_eq!(
            json(Topology::Explicit { links: vec![[0, 1]], directed: false }.into()),
            json!({"topology": "explicit", "links": [[0, 1]], "directed": false})
        );
        let switching = Switching {
            preset: Some("fig3.12".into()),
            graphs: fig3_12(),
            dwell: 2,
            order: Order::Shuffled,
            seed: 9,
        };
        let v = json(Network {
            topology: Topology::Switching(switching),
            loss: Some(RandomLoss { p: 0.25, seed: 4 }),
        });
        assert_eq!(v["topology"], "switching");
        assert_eq!(v["preset"], "fig3.12");
        assert_eq!(v["graphs"][2], json!([[3, 4], [0, 2]]));
        assert_eq!(
            (v["dwell"].clone(), v["order"].clone(), v["seed"].clone()),
            (json!(2), json!("shuffled"), json!(9))
        );
        assert_eq!(v["loss"], json!({"p": 0.25, "seed": 4}));
        let schedule = Schedule {
            schedule: vec![super::super::schedule::ScheduleEntry { from: 1, links: vec![[0, 1]] }],
        };
        assert_eq!(
            json(Topology::Schedule(schedule).into()),
            json!({"topology": "schedule", "schedule": [{"from": 1, "links": [[0, 1]]}]})
        );
    }
}
