//! The allocation's solve time at 4-7 tasks (half of them one-agent) on
//! seeded layouts, two cases:
//!
//! * `start`: the first plan, no first task for the person, list
//!   scheduling as the incumbent;
//! * `replan`: a re-plan as the Bayesian robot makes one: the person's
//!   first task is one the optimal plan gives the person later (or the
//!   robot), and the optimal plan, repaired to start with it, is the
//!   incumbent ([`Problem::repaired`]).
//!
//! Each case is timed for the MILP (the solver `allocate` picks for
//! `Solver::Milp`, see [`teamwork::plan::MILP_MAX_TASKS`]), the MILP
//! itself (`milp::solve_from`) and exhaustive search. Criterion gives the
//! mean over the layouts; since it reports no maximum, the mean and worst
//! of one timed pass over the layouts are printed first.
//!
//! `cargo bench -p teamwork --bench allocation -- --warm-up-time 1 --measurement-time 3`
//! `ALLOC_TASKS=4,5` limits the sizes, `ALLOC_LAYOUTS=n` sets the layouts
//! per size (default 10).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, BenchmarkId, Criterion, SamplingMode};
use teamwork::milp;
use teamwork::plan::{allocate_from, JointPlan, Problem, Solver};
use teamwork::LayoutGen;

fn env_list(name: &str, default: &[usize]) -> Vec<usize> {
    match std::env::var(name) {
        Ok(v) => v.split(',').filter_map(|x| x.trim().parse().ok()).collect(),
        Err(_) => default.to_vec(),
    }
}

/// `(problem, incumbent)` per layout of `n` tasks, for `case`.
fn cases(n: usize, case: &str) -> Vec<(Problem, Option<JointPlan>)> {
    let layouts = env_list("ALLOC_LAYOUTS", &[10])[0] as u64;
    let gen = LayoutGen {
        tasks: (n, n),
        one_agent: (n / 2, n / 2),
        ..LayoutGen::default()
    };
    (0..layouts)
        .map(|seed| {
            let l = gen.draw(seed);
            let mut p = Problem {
                person: l.person,
                robot: l.robot,
                ids: (0..n).collect(),
                tasks: l.tasks.clone(),
                speed: l.speed,
                person_first: None,
            };
            if case == "start" {
                return (p, None);
            }
            let best = teamwork::exhaustive::solve(&p).expect("a layout has a plan");
            // A deviation: the person heads for a task the plan does not
            // give it first (cycling through them by seed).
            let other: Vec<usize> = (0..n)
                .filter(|&j| best.plan.person.first() != Some(&j))
                .collect();
            p.person_first = Some(other[seed as usize % other.len()]);
            let inc = p.repaired(&best.plan);
            (p, inc)
        })
        .collect()
}

type Solve = fn(&Problem, Option<&JointPlan>) -> f64;

fn solvers() -> [(&'static str, Solve); 3] {
    [
        ("allocate_milp", |p, i| {
            allocate_from(p, Solver::Milp, i).expect("solves").makespan
        }),
        ("milp", |p, i| {
            milp::solve_from(p, i).expect("solves").makespan
        }),
        ("exhaustive", |p, i| {
            allocate_from(p, Solver::Exhaustive, i)
                .expect("solves")
                .makespan
        }),
    ]
}

fn bench(c: &mut Criterion) {
    for case in ["start", "replan"] {
        let mut g = c.benchmark_group(format!("allocation_{case}"));
        g.sampling_mode(SamplingMode::Flat).sample_size(10);
        for n in env_list("ALLOC_TASKS", &[4, 5, 6, 7]) {
            let set = cases(n, case);
            for (name, solve) in solvers() {
                let times: Vec<f64> = set
                    .iter()
                    .map(|(p, inc)| {
                        let t0 = Instant::now();
                        black_box(solve(p, inc.as_ref()));
                        t0.elapsed().as_secs_f64() * 1e3
                    })
                    .collect();
                let mean = times.iter().sum::<f64>() / times.len() as f64;
                let worst = times.iter().copied().fold(0.0, f64::max);
                println!("allocation {case} {name} {n} tasks: mean {mean:.2} ms, worst {worst:.2} ms ({} layouts)", set.len());
                g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                    // One iteration solves every layout once: criterion's
                    // time is the mean over the layouts.
                    b.iter_custom(|iters| {
                        let mut total = Duration::ZERO;
                        for _ in 0..iters {
                            for (p, inc) in &set {
                                let t0 = Instant::now();
                                black_box(solve(p, inc.as_ref()));
                                total += t0.elapsed();
                            }
                        }
                        total / set.len() as u32
                    })
                });
            }
        }
        g.finish();
    }
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
