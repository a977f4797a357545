//! The chapter-6 studies as markdown (the tables in docs/TEAMWORK.md):
//! `cargo run --release -p teamwork --example study [layouts] [milp layouts]`.
use teamwork::plan::Solver;
use teamwork::study::{allocation, predictability};
use teamwork::{LayoutGen, PersonModel};

fn main() {
    let n: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let m: u64 = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(40);
    println!("### Completion time and one-agent tasks, {n} layouts (exhaustive allocation)\n");
    println!("| robot | completion [s] (se) | robot one-agent | person one-agent | contested | belief error | plans |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let s = allocation(&LayoutGen::default(), n, PersonModel::default(), Solver::Exhaustive);
    for r in &s {
        println!(
            "| {} | {:.2} ({:.2}) | {:.2} | {:.2} | {:.1}% | {:.1}% | {:.1} |",
            r.robot.name(), r.completion, r.completion_se, r.robot_one_agent, r.person_one_agent,
            100.0 * r.contested_share, 100.0 * r.belief_error, r.plans
        );
    }
    println!();
    println!("### The same with the MILP (microlp), {m} layouts\n");
    println!("| robot | completion [s] | plans | solve mean [ms] | solve worst [ms] |");
    println!("|---|---:|---:|---:|---:|");
    for r in &allocation(&LayoutGen::default(), m, PersonModel::default(), Solver::Milp) {
        println!("| {} | {:.2} | {:.1} | {:.1} | {:.1} |", r.robot.name(), r.completion, r.plans, r.mean_solve_us / 1e3, r.worst_solve_us as f64 / 1e3);
    }
    println!();
    println!("### t-predictability: l = 2 against exact, 270 layouts\n");
    println!("| beta [1/m] | t | agree | worst ratio | mean ratio (disagreeing) | mean ratio (all) |");
    println!("|---:|---:|---:|---:|---:|---:|");
    for beta in [3.0, 5.0, 7.0, 10.0] {
        for t in [1, 2] {
            let p = predictability(270, t, 2, beta);
            println!(
                "| {beta} | {t} | {}/270 | {:.1}% | {:.1}% | {:.2}% |",
                p.agree, 100.0 * p.worst_ratio, 100.0 * p.mean_ratio_disagreeing, 100.0 * p.mean_ratio_all
            );
        }
    }
}
