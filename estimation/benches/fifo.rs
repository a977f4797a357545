//! What FIFO-DBF costs (ALGORITHMS.md section 4): one filter step as a function of how far
//! the stored PDF lags, merging a CB and updating a TL as the swarm grows,
//! and (printed, not timed) the bytes a CB takes per link per step under a
//! ring-like switching sequence, against Corollary 4.
//!
//! `cargo bench -p agent --bench fifo -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, BatchSize, BenchmarkId, Criterion};

use estimation::dbf::{FifoBuffer, FifoDbf, Incoming, TrackList, DEFAULT_REPLAY_DEPTH};
use estimation::filter::Grid;
use protocol::agent_to_agent::{Pair, Payload, TargetReading, TrackRow};
use protocol::model::{FifoOptions, TargetModel};
use protocol::sensor::{Reading, SensorDomain, SensorModel, SensorSpec};
use protocol::{AgentId, GridSpec, Pose, Step, Vec2};

/// Swarm size of the step benchmark.
const N: usize = 6;
const LAGS: [Step; 4] = [0, 5, 10, 20];
const SWARMS: [usize; 3] = [6, 16, 32];
const MOVING: TargetModel = TargetModel { drift: Vec2::new(0.3, 0.2), sigma: 0.5 };

fn grid(cells: u32) -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0, nx: cells, ny: cells })
        .expect("valid grid")
}

fn sensors(n: usize) -> Vec<SensorSpec> {
    vec![
        SensorSpec { model: SensorModel::Range { sigma: 2.0 }, domain: SensorDomain::default() };
        n
    ]
}

/// Robot `j`'s pair of time `t`: a range reading, with a little
/// deterministic noise, of a target drifting from the centre, taken from a
/// pose on a circle around it.
fn pair(j: usize, t: Step) -> Pair {
    let a = j as f64 * 1.1 + f64::from(t) * 0.05;
    let pose = Pose { x: 50.0 + 30.0 * a.cos(), y: 50.0 + 30.0 * a.sin(), theta: 0.0 };
    let (gx, gy) = (50.0 + 0.3 * f64::from(t), 50.0 + 0.2 * f64::from(t));
    let z = (gx - pose.x).hypot(gy - pose.y) + 0.5 * (f64::from(t) * 0.7 + j as f64).sin();
    let readings = vec![TargetReading { target: 0, reading: Reading::Scalar(z) }];
    Pair { agent: j as AgentId, step: t, pose, readings }
}

/// How robot `N - 1` lags: a straggler whose pairs arrive `lag` steps
/// late (each step completes its oldest missing time, so every step
/// reruns from the stored PDF), or a robot that fell silent `lag` steps ago
/// while the others keep arriving on time.
#[derive(Clone, Copy)]
enum Lag {
    Straggler,
    Silent,
}

/// The pairs robot 0 receives at step `s` when it is to be `lag` behind at
/// step `k`.
fn arrivals(s: Step, k: Step, lag: Step, how: Lag) -> Vec<Pair> {
    let mut cb: Vec<Pair> = (1..N - 1).filter(|_| s > 1).map(|j| pair(j, s - 1)).collect();
    let last = match how {
        Lag::Straggler => s.checked_sub(1 + lag),
        Lag::Silent => (s + lag < k + 1).then(|| s - 1),
    };
    cb.extend(last.filter(|&t| t >= 1).map(|t| pair(N - 1, t)));
    cb
}

/// Robot 0 of `N` on a 100 x 100 grid, run to step `k - 1`, and the step-`k`
/// arrivals after which its stored PDF is `lag` behind `k - 1`.
fn lagging(lag: Step, how: Lag, depth: usize) -> (FifoDbf, Step, Vec<Pair>) {
    let k = lag + 8;
    let mut f = FifoDbf::new(0, grid(100), sensors(N), vec![MOVING], FifoOptions::default(), 1)
        .expect("valid");
    f.set_replay_depth(depth);
    let tl = TrackList::new(N, 1).to_rows();
    for s in 1..k {
        let cb = arrivals(s, k, lag, how);
        f.step(s, pair(0, s), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
    }
    (f, k, arrivals(k, k, lag, how))
}

fn step_vs_lag(c: &mut Criterion) {
    let mut group = c.benchmark_group("fifo_step_100x100_n6");
    group.sample_size(10);
    let tl = TrackList::new(N, 1).to_rows();
    let cases = [
        ("straggler", Lag::Straggler, DEFAULT_REPLAY_DEPTH),
        ("silent_literal", Lag::Silent, 0),
        ("silent_cached", Lag::Silent, DEFAULT_REPLAY_DEPTH),
    ];
    for (name, how, depth) in cases {
        for lag in LAGS {
            let (f, k, cb) = lagging(lag, how, depth);
            let mut probe = f.clone();
            probe.step(k, pair(0, k), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
            assert_eq!(k - 1 - probe.stored_time(), lag, "{name} lag {lag}");
            group.bench_with_input(BenchmarkId::new(name, lag), &lag, |b, _| {
                b.iter_batched(
                    || f.clone(),
                    |mut f| {
                        let received = [Incoming { pairs: &cb, track_list: &tl }];
                        black_box(f.step(k, pair(0, k), &received).expect("runs"))
                    },
                    BatchSize::LargeInput,
                )
            });
        }
    }
    group.finish();
}

/// The 16 robots of `configs/scale16.toml` on a 4 x 4 lattice (range and
/// bearing alternating, the target model the orchestrator derives for its
/// circle), as robot 0 in a corner hears them over the lattice's links: a
/// robot `d` hops away arrives `d` steps late, so every step completes the
/// time 6 steps back and replays from there.
fn swarm16_step(c: &mut Criterion) {
    const N16: usize = 16;
    let model = TargetModel { drift: Vec2::new(0.0, 0.0), sigma: 0.94 };
    let sensors: Vec<SensorSpec> = (0..N16)
        .map(|j| {
            let model = if j % 2 == 0 {
                SensorModel::Range { sigma: 5.0 }
            } else {
                SensorModel::Bearing { sigma: 0.5 }
            };
            SensorSpec { model, domain: SensorDomain::default() }
        })
        .collect();
    let hops = |j: usize| (j % 4 + j / 4) as Step;
    let bearing_pair = |j: usize, t: Step| {
        let mut p = pair(j, t);
        if j % 2 == 1 {
            let (gx, gy) = (50.0 + 0.3 * f64::from(t), 50.0 + 0.2 * f64::from(t));
            let z = (gy - p.pose.y).atan2(gx - p.pose.x) + 0.05 * (f64::from(t) + j as f64).sin();
            p.readings = vec![TargetReading { target: 0, reading: Reading::Scalar(z) }];
        }
        p
    };
    let arrivals = |s: Step| -> Vec<Pair> {
        (1..N16)
            .filter_map(|j| s.checked_sub(hops(j)).filter(|&t| t >= 1).map(|t| bearing_pair(j, t)))
            .collect()
    };
    let k: Step = 20;
    let mut f =
        FifoDbf::new(0, grid(100), sensors, vec![model], FifoOptions::default(), 1).expect("valid");
    let tl = TrackList::new(N16, 1).to_rows();
    for s in 1..k {
        let cb = arrivals(s);
        f.step(s, bearing_pair(0, s), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
    }
    let cb = arrivals(k);
    let mut group = c.benchmark_group("fifo_step_100x100_n16");
    group.sample_size(10);
    group.bench_function("lattice_corner", |b| {
        b.iter_batched(
            || f.clone(),
            |mut f| {
                let received = [Incoming { pairs: &cb, track_list: &tl }];
                black_box(f.step(k, bearing_pair(0, k), &received).expect("runs"))
            },
            BatchSize::LargeInput,
        )
    });
    // The same over ten steps in a row, so that what a filter keeps from
    // one step to the next (replay beliefs, likelihood maps) counts.
    group.bench_function("lattice_corner_10_steps", |b| {
        b.iter_batched(
            || f.clone(),
            |mut f| {
                for s in k..k + 10 {
                    let cb = arrivals(s);
                    let received = [Incoming { pairs: &cb, track_list: &tl }];
                    black_box(f.step(s, bearing_pair(0, s), &received).expect("runs"));
                }
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

/// A CB of `span` times of every robot's pairs (the newest time only the
/// own one), as robot 0 of `n` holds it.
fn held_cb(n: usize, from: Step, span: Step) -> FifoBuffer {
    let mut b = FifoBuffer::new(n);
    let pairs: Vec<Pair> =
        (from..from + span - 1).flat_map(|t| (0..n).map(move |j| pair(j, t))).collect();
    b.merge(&pairs).expect("in range");
    b.insert_own(pair(0, from + span - 1)).expect("in range");
    b
}

fn merge_and_track_list(c: &mut Criterion) {
    let mut group = c.benchmark_group("fifo_exchange");
    for n in SWARMS {
        // A neighbour one step ahead in what it heard: every pair of ours
        // but the oldest time, and the pairs of the newest time.
        let held = held_cb(n, 1, 8);
        let received = held_cb(n, 2, 8).pairs();
        group.bench_with_input(BenchmarkId::new("cb_merge_8_times", n), &n, |b, _| {
            b.iter_batched(
                || held.clone(),
                |mut cb| black_box(cb.merge(&received).expect("in range").len()),
                BatchSize::SmallInput,
            )
        });
        let tl = spread_track_list(n, 0, 10);
        let other = spread_track_list(n, 1, 11).to_rows();
        group.bench_with_input(BenchmarkId::new("tl_merge_own_trim", n), &n, |b, _| {
            b.iter_batched(
                || tl.clone(),
                |mut tl| {
                    tl.merge(&other).expect("fits");
                    tl.set_own(9, &held);
                    black_box(tl.trim_bound(9))
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

/// A TL of robot `own` whose rows sit at times spread below `top`, half
/// their bits set.
fn spread_track_list(n: usize, own: AgentId, top: Step) -> TrackList {
    let rows = (0..n)
        .map(|j| {
            let mut r =
                TrackRow { time: top - (j as Step % 4), has: vec![0; TrackRow::bitmap_len(n)] };
            (0..n).filter(|l| (l + j) % 2 == 0).for_each(|l| r.set(l));
            r
        })
        .collect();
    TrackList::from_rows(own, rows).expect("fits")
}

/// Runs a FIFO swarm of `n` (one static target on a tiny grid: the CB does
/// not depend on the filter) over a ring-like sequence with `T_u = 2`:
/// every step half of the ring's links, both ways, alternating, so the
/// union of any two consecutive steps is the whole ring. Returns the mean
/// encoded payload per link per step and the largest CB, over the second
/// half of the run (after the CBs have filled).
fn ring_run(n: usize) -> (f64, f64, usize) {
    let t_u: Step = 2;
    let k_max = 4 * n as Step * t_u + 10;
    let mut robots: Vec<FifoDbf> = (0..n)
        .map(|i| {
            FifoDbf::new(
                i as AgentId,
                grid(4),
                sensors(n),
                vec![TargetModel::STATIC],
                FifoOptions::default(),
                1,
            )
            .expect("valid")
        })
        .collect();
    let edges = |k: Step| -> Vec<(usize, usize)> {
        (0..n)
            .filter(|i| i % 2 == (k % 2) as usize)
            .flat_map(|i| [(i, (i + 1) % n), ((i + 1) % n, i)])
            .collect()
    };
    let mut sent: Vec<Payload> = Vec::new();
    let (mut bytes, mut pairs, mut links, mut max_cb) = (0usize, 0usize, 0usize, 0usize);
    for k in 1..=k_max {
        let previous = edges(k - 1);
        let mut next = Vec::with_capacity(n);
        for (i, f) in robots.iter_mut().enumerate() {
            let incoming: Vec<Incoming<'_>> = previous
                .iter()
                .filter(|e| e.1 == i && k > 1)
                .filter_map(|e| match &sent[e.0] {
                    Payload::Fifo { pairs, track_list } => Some(Incoming { pairs, track_list }),
                    _ => None,
                })
                .collect();
            f.step(k, pair(i, k), &incoming).expect("runs");
            next.push(f.payload());
        }
        if k > k_max / 2 {
            max_cb = max_cb.max(robots.iter().map(|f| f.buffer().len()).max().unwrap_or(0));
            for &(from, _) in &edges(k) {
                bytes += protocol::codec::encoded_len(&next[from]);
                pairs += next[from].pairs().len();
                links += 1;
            }
        }
        sent = next;
    }
    (bytes as f64 / links as f64, pairs as f64 / links as f64, max_cb)
}

fn print_cb_table() {
    println!("\nCB bytes per link per step, ring-like switching (T_u = 2), trimming on");
    println!(
        "{:>4} {:>12} {:>12} {:>10} {:>16} {:>14}",
        "N", "bytes/link", "pairs/link", "max CB", "2N(N-1)T_u", "2N^2T_u-N+1"
    );
    for n in SWARMS {
        let (bytes, pairs, max_cb) = ring_run(n);
        let cor4 = 2 * n * (n - 1) * 2;
        let proven = 2 * n * n * 2 - n + 1;
        println!("{n:>4} {bytes:>12.0} {pairs:>12.1} {max_cb:>10} {cor4:>16} {proven:>14}");
    }
    println!();
}

criterion_group!(benches, step_vs_lag, swarm16_step, merge_and_track_list);

fn main() {
    print_cb_table();
    benches();
    criterion::Criterion::default().configure_from_args().final_summary();
}
