//! What each switch of the MILP formulation is worth: root LP gap, nodes and time
//! against exhaustive search: `cargo run --release -p teamwork --example milp_options [tasks] [one-agent]`.
use std::time::Instant;
use teamwork::milp::{solve_with, Options};
use teamwork::plan::{allocate, Problem, Solver};
use teamwork::LayoutGen;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(6);
    let variants = [
        ("default", Options::default()),
        (
            "time flow",
            Options {
                time_flow: true,
                ..Options::default()
            },
        ),
        (
            "time flow, no x",
            Options {
                time_flow: true,
                assignment_vars: false,
                ..Options::default()
            },
        ),
        (
            "no subtour",
            Options {
                subtour_cuts: false,
                ..Options::default()
            },
        ),
        (
            "no arc bounds",
            Options {
                arc_bounds: false,
                ..Options::default()
            },
        ),
        (
            "none",
            Options {
                subtour_cuts: false,
                arc_bounds: false,
                ..Options::default()
            },
        ),
        (
            "no x",
            Options {
                assignment_vars: false,
                ..Options::default()
            },
        ),
        (
            "x+subtour",
            Options {
                subtour_cuts: true,
                ..Options::default()
            },
        ),
        (
            "x+bounds",
            Options {
                arc_bounds: true,
                ..Options::default()
            },
        ),
        (
            "x+both",
            Options {
                arc_bounds: true,
                subtour_cuts: true,
                ..Options::default()
            },
        ),
    ];
    let n1: usize = std::env::args()
        .nth(2)
        .map(|a| a.parse().unwrap())
        .unwrap_or(n / 2);
    let gen = LayoutGen {
        tasks: (n, n),
        one_agent: (n1, n1),
        ..LayoutGen::default()
    };
    for (name, o) in variants {
        let (mut gap, mut nodes, mut time) = (0.0, 0, 0.0);
        let k = 10;
        for seed in 0..k {
            let l = gen.draw(seed);
            let p = Problem {
                person: l.person,
                robot: l.robot,
                ids: (0..l.tasks.len()).collect(),
                tasks: l.tasks.clone(),
                speed: l.speed,
                person_first: None,
            };
            let e = allocate(&p, Solver::Exhaustive).unwrap();
            let (_, r) = solve_with(&p, None, &Options { relax: true, ..o }).unwrap();
            gap += 1.0 - r.objective / e.makespan;
            let t0 = Instant::now();
            let (_, s) = solve_with(&p, None, &o).unwrap();
            time += t0.elapsed().as_secs_f64();
            nodes += s.nodes;
        }
        println!(
            "{name}: root gap {:.1}%, nodes {}, {:.1} ms",
            gap * 100.0 / k as f64,
            nodes / k,
            time * 1e3 / k as f64
        );
    }
}
