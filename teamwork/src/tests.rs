//! Unit tests: the world's rules, makespans, goal inference, the MILP
//! against exhaustive search, the l-best branch and bound.

use crate::exhaustive;
use crate::geom::P2;
use crate::inference::{GoalBelief, InferenceModel};
use crate::layout::{Layout, LayoutGen, Task, TaskKind};
use crate::milp;
use crate::plan::{JointPlan, Problem};
use crate::predict::{Sum, Tour};

fn problem(l: &Layout, first: Option<usize>) -> Problem {
    Problem {
        person: l.person,
        robot: l.robot,
        ids: (0..l.tasks.len()).collect(),
        tasks: l.tasks.clone(),
        speed: l.speed,
        person_first: first,
    }
}

fn task(x: f64, y: f64, kind: TaskKind) -> Task {
    Task {
        at: P2::new(x, y),
        kind,
    }
}

#[test]
fn makespan_waits_at_joint_tasks_and_deadlocks_on_crossed_orders() {
    let l = Layout {
        person: P2::new(0.0, 0.0),
        robot: P2::new(10.0, 0.0),
        tasks: vec![
            task(1.0, 0.0, TaskKind::Joint),
            task(9.0, 0.0, TaskKind::Joint),
            task(0.0, 3.0, TaskKind::One),
        ],
        speed: 1.0,
        side: 10.0,
    };
    let p = problem(&l, None);
    // Both to task 0 (robot arrives at 9), then both to task 1 (8 more).
    let plan = JointPlan {
        person: vec![0, 1, 2],
        robot: vec![0, 1],
    };
    let (h, r) = p.times(&plan).unwrap();
    assert!((r - 17.0).abs() < 1e-9);
    assert!((h - (17.0 + (81.0f64 + 9.0).sqrt())).abs() < 1e-9);
    // Crossed joint orders deadlock; a one-agent task done twice is no plan.
    assert_eq!(
        p.times(&JointPlan {
            person: vec![0, 1, 2],
            robot: vec![1, 0]
        }),
        None
    );
    assert_eq!(
        p.times(&JointPlan {
            person: vec![0, 1, 2],
            robot: vec![0, 1, 2]
        }),
        None
    );
    // The person's first task is enforced.
    let q = problem(&l, Some(2));
    assert_eq!(q.times(&plan), None);
    assert!(q
        .times(&JointPlan {
            person: vec![2, 0, 1],
            robot: vec![0, 1]
        })
        .is_some());
}

/// A rational person walks straight at a task; the belief ends on it.
#[test]
fn posterior_concentrates_on_a_rational_persons_goal() {
    let model = InferenceModel::default();
    let (mut pairs, mut map_right, mut mass) = (0, 0, 0.0);
    for seed in 0..60 {
        let l = LayoutGen::default().draw(seed);
        for g in 0..l.tasks.len() {
            let at: Vec<P2> = l.tasks.iter().map(|t| t.at).collect();
            let mut b = GoalBelief::uniform((0..l.tasks.len()).collect(), at);
            let (mut x, goal) = (l.person, l.tasks[g].at);
            let d0 = x.dist(goal);
            // Walk 90% of the way in 0.1 m steps.
            while x.dist(goal) > 0.1 * d0 + 0.1 {
                let next = x.toward(goal, 0.1);
                b.update(&model, x, next);
                x = next;
            }
            pairs += 1;
            map_right += usize::from(b.map() == Some(g));
            mass += b.probability(g);
        }
    }
    let mean = mass / pairs as f64;
    assert!(
        map_right as f64 >= 0.97 * pairs as f64,
        "MAP right in {map_right}/{pairs}"
    );
    assert!(mean > 0.9, "mean posterior on the true goal {mean}");
}

#[test]
fn posterior_stays_uniform_at_beta_zero() {
    let model = InferenceModel {
        beta: 0.0,
        ..InferenceModel::default()
    };
    let l = LayoutGen::default().draw(3);
    let n = l.tasks.len();
    let mut b = GoalBelief::uniform((0..n).collect(), l.tasks.iter().map(|t| t.at).collect());
    let mut x = l.person;
    for _ in 0..40 {
        let next = x.toward(l.tasks[0].at, 0.1);
        b.update(&model, x, next);
        x = next;
    }
    for p in b.probabilities() {
        assert!((p - 1.0 / n as f64).abs() < 1e-12);
    }
}

/// The MILP's makespan is exhaustive search's on layouts of 2-6 tasks, with
/// and without an inferred first task, and its plan is a feasible
/// allocation with that makespan that starts the person on that task.
#[test]
fn milp_equals_exhaustive_search() {
    let mut cases = 0;
    for n in 2..=6usize {
        for n1 in 0..=n.min(4) {
            let gen = LayoutGen {
                tasks: (n, n),
                one_agent: (n1, n1),
                ..LayoutGen::default()
            };
            let seeds = if n == 6 { 3 } else { 6 };
            for seed in 0..seeds {
                let l = gen.draw(1000 * n as u64 + 100 * n1 as u64 + seed);
                for first in [None, Some(seed as usize % n)] {
                    let p = problem(&l, first);
                    let e = exhaustive::solve(&p).unwrap();
                    let m = milp::solve(&p).unwrap();
                    assert!(
                        (m.makespan - e.makespan).abs() < 1e-6,
                        "n {n} n1 {n1} seed {seed} first {first:?}: MILP {} exhaustive {}",
                        m.makespan,
                        e.makespan
                    );
                    assert_eq!(p.makespan(&m.plan), Some(m.makespan));
                    if let Some(f) = first {
                        assert_eq!(m.plan.person.first(), Some(&f));
                        assert_eq!(e.plan.person.first(), Some(&f));
                    }
                    cases += 1;
                }
            }
        }
    }
    assert!(cases >= 200, "{cases}");
}

/// At 7 tasks too, from list scheduling and (with a first task) from the
/// exhaustive optimum of the problem without it, repaired, as a re-plan
/// starts; and the time-flow formulation on smaller layouts.
#[test]
fn milp_equals_exhaustive_search_at_seven_tasks_and_from_a_repaired_plan() {
    let check = |p: &Problem, m: &crate::plan::Allocation, e: f64, what: &str| {
        assert!(
            (m.makespan - e).abs() < 1e-6,
            "{what}: MILP {} exhaustive {e}",
            m.makespan
        );
        assert_eq!(p.makespan(&m.plan), Some(m.makespan), "{what}");
        if let Some(f) = p.person_first {
            assert_eq!(m.plan.person.first(), Some(&f), "{what}");
        }
    };
    for n1 in 0..=3usize {
        let gen = LayoutGen {
            tasks: (7, 7),
            one_agent: (n1, n1),
            ..LayoutGen::default()
        };
        for seed in 0..2u64 {
            let l = gen.draw(7000 + 100 * n1 as u64 + seed);
            let free = exhaustive::solve(&problem(&l, None)).unwrap();
            for first in [None, Some((seed as usize * 3 + 1) % 7)] {
                let p = problem(&l, first);
                let e = exhaustive::solve(&p).unwrap().makespan;
                let inc = p.repaired(&free.plan);
                assert!(first.is_none() || inc.is_some());
                let m = milp::solve_from(&p, inc.as_ref()).unwrap();
                check(
                    &p,
                    &m,
                    e,
                    &format!("7 tasks, n1 {n1} seed {seed} first {first:?}"),
                );
            }
        }
    }
    let flow = milp::Options {
        time_flow: true,
        ..milp::Options::default()
    };
    for n in 3..=5usize {
        let gen = LayoutGen {
            tasks: (n, n),
            one_agent: (n / 2, n / 2),
            ..LayoutGen::default()
        };
        for seed in 0..4u64 {
            let l = gen.draw(5000 + 10 * n as u64 + seed);
            for first in [None, Some(seed as usize % n)] {
                let p = problem(&l, first);
                let e = exhaustive::solve(&p).unwrap().makespan;
                let (m, _) = milp::solve_with(&p, None, &flow).unwrap();
                check(
                    &p,
                    &m,
                    e,
                    &format!("time flow, n {n} seed {seed} first {first:?}"),
                );
            }
        }
    }
}

/// A repaired plan is an allocation that starts the person on the first
/// task, and changes nothing when the plan already does.
#[test]
fn a_repaired_plan_starts_the_person_on_the_first_task() {
    let mut repaired = 0;
    for seed in 0..60u64 {
        let l = LayoutGen::default().draw(seed);
        let n = l.tasks.len();
        let old = exhaustive::solve(&problem(&l, None)).unwrap().plan;
        for f in 0..n {
            let p = problem(&l, Some(f));
            let r = p.repaired(&old).expect("a repaired plan is an allocation");
            assert!(p.is_allocation(&r));
            assert_eq!(r.person.first(), Some(&f));
            if old.person.first() == Some(&f) {
                assert_eq!(r, old);
            }
            repaired += 1;
        }
        // A plan that misses a task is not repaired into one.
        let mut short = old.clone();
        short.person.pop();
        short
            .robot
            .retain(|j| old.person.last().is_none_or(|l| l != j));
        assert_eq!(problem(&l, None).repaired(&short), None);
    }
    assert!(repaired >= 300);
}

#[test]
fn exhaustive_search_is_at_least_as_good_as_list_scheduling() {
    for seed in 0..50 {
        let l = LayoutGen::default().draw(seed);
        let p = problem(&l, None);
        let g = p.makespan(&crate::heuristic::greedy(&p)).unwrap();
        assert!(exhaustive::solve(&p).unwrap().makespan <= g + 1e-9);
    }
}

#[test]
fn l_best_branch_and_bound_finds_the_cheapest_remainders() {
    use rand::{rngs::StdRng, SeedableRng};
    for seed in 0..40u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let pts = crate::layout::scatter(&mut rng, 7, 10.0, 0.5);
        let tour = Tour {
            start: pts[0],
            targets: pts[1..].to_vec(),
        };
        for prefix in [vec![], vec![2], vec![4, 1]] {
            let mut all = tour.remainder_costs(&prefix);
            all.sort_by(|a, b| a.1.total_cmp(&b.1));
            for l in [1, 2, 5] {
                let lb = tour.l_best(&prefix, l);
                assert_eq!(lb.len(), l);
                for (a, b) in lb.iter().zip(&all) {
                    assert!((a.1 - b.1).abs() < 1e-9);
                }
            }
        }
        // With every remainder kept the approximation is exact.
        let e = tour.plan(1, 6.0, Sum::Exact);
        let a = tour.plan(1, 6.0, Sum::LBest(720));
        assert_eq!(e.order, a.order);
        assert!((e.p - a.p).abs() < 1e-9);
    }
}

#[test]
fn zero_predictability_is_the_shortest_path() {
    for seed in 0..20u64 {
        use rand::{rngs::StdRng, SeedableRng};
        let mut rng = StdRng::seed_from_u64(seed);
        let pts = crate::layout::scatter(&mut rng, 6, 10.0, 0.5);
        let tour = Tour {
            start: pts[0],
            targets: pts[1..].to_vec(),
        };
        let p0 = tour.plan(0, 6.0, Sum::Exact);
        let best = tour
            .remainder_costs(&[])
            .iter()
            .map(|r| r.1)
            .fold(f64::INFINITY, f64::min);
        assert!((tour.cost_from(None, &p0.order) - best).abs() < 1e-9);
    }
}
