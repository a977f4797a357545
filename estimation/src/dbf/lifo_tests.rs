//! Property tests of LIFO over random fixed connected undirected graphs
//! (ALGORITHMS.md sections 1 and 3, lockstep mode): Proposition 1 for the buffer, and the
//! closed form of the LIFO-DBF posterior for static and moving targets.
//!
//! Every expected value is computed here from the graph alone (BFS hop
//! distances) and the pre-drawn pairs, not by replaying the code under test.

use std::collections::VecDeque;
use std::f64::consts::{PI, TAU};

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use protocol::agent_to_agent::{Pair, TargetReading};
use protocol::model::TargetModel;
use protocol::sensor::{Reading, SensorDomain, SensorModel, SensorSpec};
use protocol::{AgentId, GridSpec, Pose, Step, Vec2};

use super::{LifoBuffer, LifoDbf};
use crate::filter::{update, Grid, Observation, Pdf, Predictor};
use crate::sensor::{agent_rng, observe};

/// An undirected simple graph as neighbour lists.
#[derive(Debug, Clone)]
struct Graph {
    adj: Vec<Vec<usize>>,
}

impl Graph {
    fn n(&self) -> usize {
        self.adj.len()
    }

    /// Hop distances from `src` by breadth-first search.
    fn bfs(&self, src: usize) -> Vec<usize> {
        let mut d = vec![usize::MAX; self.n()];
        d[src] = 0;
        let mut queue = VecDeque::from([src]);
        while let Some(u) = queue.pop_front() {
            for &v in &self.adj[u] {
                if d[v] == usize::MAX {
                    d[v] = d[u] + 1;
                    queue.push_back(v);
                }
            }
        }
        d
    }

    fn distances(&self) -> Vec<Vec<usize>> {
        (0..self.n()).map(|i| self.bfs(i)).collect()
    }
}

/// A random connected graph on `min_n..=max_n` vertices: a random spanning
/// tree (each vertex of a shuffled order hangs off an earlier one) plus up
/// to `2n` random extra edges.
fn connected_graph(min_n: usize, max_n: usize) -> impl Strategy<Value = Graph> {
    (min_n..=max_n)
        .prop_flat_map(|n| {
            let parents: Vec<_> = (1..n).map(|i| 0..i).collect();
            let order = Just((0..n).collect::<Vec<usize>>()).prop_shuffle();
            let extra = prop::collection::vec((0..n, 0..n), 0..=2 * n);
            (Just(n), parents, order, extra)
        })
        .prop_map(|(n, parents, order, extra)| {
            let mut adj = vec![Vec::new(); n];
            let mut link = |a: usize, b: usize| {
                if a != b && !adj[a].contains(&b) {
                    adj[a].push(b);
                    adj[b].push(a);
                }
            };
            for (i, &p) in parents.iter().enumerate() {
                link(order[i + 1], order[p]);
            }
            for (a, b) in extra {
                link(a, b);
            }
            Graph { adj }
        })
}

/// Runs `k_max` lockstep steps: at step k every robot receives the CBs its
/// neighbours sent at step k-1, runs `step`, and its CB is what it sends.
/// `check` sees every robot's state after each step.
fn lockstep<S>(
    graph: &Graph,
    robots: &mut [S],
    k_max: Step,
    mut step: impl FnMut(&mut S, usize, Step, &[&[Pair]]) -> Vec<Pair>,
    mut check: impl FnMut(Step, usize, &S),
) {
    let mut sent: Vec<Vec<Pair>> = vec![Vec::new(); graph.n()];
    for k in 1..=k_max {
        let mut next = Vec::with_capacity(graph.n());
        for (i, robot) in robots.iter_mut().enumerate() {
            let received: Vec<&[Pair]> = graph.adj[i].iter().map(|&l| sent[l].as_slice()).collect();
            next.push(step(robot, i, k, &received));
            check(k, i, robot);
        }
        sent = next;
    }
}

fn bare_pair(agent: usize, step: Step) -> Pair {
    Pair { agent: agent as AgentId, step, pose: Pose::default(), readings: Vec::new() }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Proposition 1: at step k the entry of j in i's CB has step
    /// k - d(i, j) when k > d(i, j), and is absent otherwise.
    #[test]
    fn proposition_1(graph in connected_graph(2, 12), k_max in 1u32..=24) {
        let d = graph.distances();
        let mut buffers: Vec<LifoBuffer> = (0..graph.n()).map(|_| LifoBuffer::new(graph.n())).collect();
        let mut failures = Vec::new();
        lockstep(
            &graph,
            &mut buffers,
            k_max,
            |b, i, k, received| {
                for cb in received {
                    b.merge(cb).expect("ids in range");
                }
                b.set_own(bare_pair(i, k)).expect("id in range");
                b.pairs()
            },
            |k, i, b| {
                for (j, &dij) in d[i].iter().enumerate() {
                    let want = (k as usize > dij).then(|| k - dij as u32);
                    let got = b.get(j as AgentId).map(|p| p.step);
                    if got != want {
                        failures.push((k, i, j, got, want));
                    }
                }
            },
        );
        prop_assert!(failures.is_empty(), "(k, i, j, got, want): {:?}", failures);
    }
}

// ---- the filter -------------------------------------------------------

pub(super) const FIELD: f64 = 20.0;

fn grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: FIELD, y_min: 0.0, y_max: FIELD, nx: 24, ny: 24 })
        .expect("valid grid")
}

/// A scenario: one sensor per robot and every robot's pair of every step,
/// drawn up front so the expected posterior can use the same readings.
struct Scenario {
    sensors: Vec<SensorSpec>,
    /// `pairs[j][t - 1]` is robot j's pair of step t.
    pairs: Vec<Vec<Pair>>,
}

/// Robots at random poses each step, range or bearing sensors with random
/// noise, readings of a target moving by `model` from a random start.
fn scenario(n: usize, k_max: Step, seed: u64, model: TargetModel) -> Scenario {
    let mut world = StdRng::seed_from_u64(seed);
    let sensors: Vec<SensorSpec> = (0..n)
        .map(|_| {
            let model = if world.random::<bool>() {
                SensorModel::Range { sigma: 0.5 + 2.5 * world.random::<f64>() }
            } else {
                SensorModel::Bearing { sigma: 0.05 + 0.45 * world.random::<f64>() }
            };
            SensorSpec { model, domain: SensorDomain::default() }
        })
        .collect();
    let mut target =
        Vec2::new(5.0 + 10.0 * world.random::<f64>(), 5.0 + 10.0 * world.random::<f64>());
    let mut truth = Vec::new();
    for _ in 0..k_max {
        truth.push(target);
        let noise = (world.random::<f64>() - 0.5, world.random::<f64>() - 0.5);
        target = Vec2::new(
            target.x + model.drift.x + model.sigma * noise.0,
            target.y + model.drift.y + model.sigma * noise.1,
        );
    }
    let pairs = (0..n)
        .map(|j| {
            let mut rng = agent_rng(seed, j as AgentId);
            (1..=k_max)
                .map(|t| {
                    let pose = Pose {
                        x: FIELD * rng.random::<f64>(),
                        y: FIELD * rng.random::<f64>(),
                        theta: TAU * rng.random::<f64>() - PI,
                    };
                    let reading = observe(&sensors[j], pose, truth[t as usize - 1], &mut rng);
                    Pair {
                        agent: j as AgentId,
                        step: t,
                        pose,
                        readings: vec![TargetReading { target: 0, reading }],
                    }
                })
                .collect()
        })
        .collect();
    Scenario { sensors, pairs }
}

/// Runs one LIFO-DBF per robot in lockstep and returns them after `k_max`.
fn run_lifo(graph: &Graph, sc: &Scenario, model: TargetModel, k_max: Step) -> Vec<LifoDbf> {
    let mut filters: Vec<LifoDbf> = (0..graph.n())
        .map(|i| {
            LifoDbf::new(i as AgentId, grid(), sc.sensors.clone(), vec![model]).expect("valid")
        })
        .collect();
    lockstep(
        graph,
        &mut filters,
        k_max,
        |f, i, k, received| {
            let out = f.step(k, sc.pairs[i][k as usize - 1].clone(), received).expect("valid step");
            assert_eq!(out.rejected_buffers, 0);
            f.outgoing()
        },
        |_, _, _| {},
    );
    filters
}

/// `ln L(z | x)` up to a constant, written out independently of the sensor
/// module: Gaussian in range, Gaussian in the wrapped bearing difference.
pub(super) fn reference_log_likelihood(
    spec: &SensorSpec,
    pose: Pose,
    reading: Reading,
    x: Vec2,
) -> f64 {
    let Reading::Scalar(z) = reading else { panic!("unlimited sensors always detect") };
    let (dx, dy) = (x.x - pose.x, x.y - pose.y);
    match spec.model {
        SensorModel::Range { sigma } => {
            let e = (z - (dx * dx + dy * dy).sqrt()) / sigma;
            -0.5 * e * e - sigma.ln()
        }
        SensorModel::Bearing { sigma } => {
            let raw = z - dy.atan2(dx);
            let e = (raw - TAU * (raw / TAU).round()) / sigma;
            -0.5 * e * e - sigma.ln()
        }
        _ => panic!("scenario uses range and bearing only"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Static target: after K steps robot i's PDF is
    /// prior * prod_j prod_{t <= K - d(i,j)} L(z_j(t)), normalised.
    #[test]
    fn static_posterior_is_the_delayed_product(
        graph in connected_graph(2, 8),
        k_max in 1u32..=12,
        seed in any::<u64>(),
    ) {
        let sc = scenario(graph.n(), k_max, seed, TargetModel::STATIC);
        let filters = run_lifo(&graph, &sc, TargetModel::STATIC, k_max);
        let d = graph.distances();
        let g = grid();
        for (i, f) in filters.iter().enumerate() {
            let log_w: Vec<f64> = g
                .centers()
                .iter()
                .map(|&x| {
                    let mut s = 0.0;
                    for (j, &dij) in d[i].iter().enumerate() {
                        for t in 1..=(k_max as usize).saturating_sub(dij) {
                            let p = &sc.pairs[j][t - 1];
                            s += reference_log_likelihood(&sc.sensors[j], p.pose, p.readings[0].reading, x);
                        }
                    }
                    s
                })
                .collect();
            let max = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let w: Vec<f64> = log_w.iter().map(|l| (l - max).exp()).collect();
            let total: f64 = w.iter().sum();
            let got = f.posterior(0).expect("one target").as_slice();
            let peak = got.iter().copied().fold(0.0, f64::max);
            let worst = got.iter().zip(&w).map(|(p, w)| (p - w / total).abs()).fold(0.0, f64::max);
            // Tolerance: both sides sum at most 8 * 12 log terms of size up
            // to ~(20 m / 0.5 m)^2; their rounding (~1e-13 absolute in the
            // exponent) moves masses by ~1e-13 relative. 1e-9 of the peak
            // catches any missing or doubled reading (each changes masses
            // by O(1) relative) with a wide margin.
            prop_assert!(worst <= 1e-9 * peak, "robot {}: max diff {} vs peak {}", i, worst, peak);
            prop_assert_eq!(f.lost_pairs(), 0);
        }
    }

    /// Moving target: after K steps robot i's PDF is the Bayes filter run
    /// from the prior with, at each time t, the pairs of the robots j with
    /// t <= K - d(i, j). In a fixed connected graph no pair is lost and the
    /// stored PDF is never forced, so LIFO-DBF must do exactly this.
    #[test]
    fn moving_posterior_is_the_delayed_filter(
        graph in connected_graph(2, 6),
        k_max in 1u32..=10,
        seed in any::<u64>(),
    ) {
        let model = TargetModel { drift: Vec2::new(0.4, -0.3), sigma: 0.5 };
        let sc = scenario(graph.n(), k_max, seed, model);
        let filters = run_lifo(&graph, &sc, model, k_max);
        let d = graph.distances();
        let g = grid();
        let predictor = Predictor::new(&g, &model).expect("valid model");
        for (i, f) in filters.iter().enumerate() {
            let mut want = Pdf::uniform(&g);
            for t in 1..=k_max as usize {
                let _ = predictor.predict(&mut want);
                let obs: Vec<Observation<'_>> = (0..graph.n())
                    .filter(|&j| t + d[i][j] <= k_max as usize)
                    .map(|j| {
                        let p = &sc.pairs[j][t - 1];
                        Observation { spec: &sc.sensors[j], pose: p.pose, reading: p.readings[0].reading }
                    })
                    .collect();
                let _ = update(&mut want, &g, &obs);
            }
            // Exact: the same predictions and updates in the same time
            // order, and updates are bit-exact independent of reading order.
            prop_assert_eq!(f.posterior(0), Some(&want), "robot {}", i);
            prop_assert_eq!(f.lost_pairs(), 0);
            let max_d = d[i].iter().copied().max().unwrap_or(0) as u32;
            prop_assert_eq!(f.stored_time(), k_max.saturating_sub(max_d));
        }
    }
}
