//! Times the MILP against exhaustive search on random layouts:
//! `cargo run --release -p teamwork --example alloc_bench [tasks] [layouts]`.
use std::time::Instant;
use teamwork::plan::{allocate, Problem, Solver};
use teamwork::LayoutGen;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let n = args.first().copied().unwrap_or(6);
    let count = args.get(1).copied().unwrap_or(50) as u64;
    let gen = LayoutGen {
        tasks: (n, n),
        one_agent: (n / 2, n / 2),
        ..LayoutGen::default()
    };
    let (mut tm, mut te, mut worst) = (0.0, 0.0, 0.0f64);
    let mut bad = 0;
    for seed in 0..count {
        let l = gen.draw(seed);
        let p = Problem {
            person: l.person,
            robot: l.robot,
            ids: (0..l.tasks.len()).collect(),
            tasks: l.tasks.clone(),
            speed: l.speed,
            person_first: None,
        };
        let t0 = Instant::now();
        let m = allocate(&p, Solver::Milp).unwrap();
        let dm = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let e = allocate(&p, Solver::Exhaustive).unwrap();
        let de = t1.elapsed().as_secs_f64();
        tm += dm;
        te += de;
        worst = worst.max(dm);
        if (m.makespan - e.makespan).abs() > 1e-6 {
            bad += 1;
            eprintln!("seed {seed}: milp {} exhaustive {}", m.makespan, e.makespan);
        }
    }
    println!("{n} tasks, {count} layouts: MILP mean {:.2} ms worst {:.2} ms; exhaustive mean {:.2} ms; {bad} differ", 1e3 * tm / count as f64, 1e3 * worst, 1e3 * te / count as f64);
}
