//! Prints layout `seed` of the default generator as a `[tasks]` table, and
//! how each robot does on it with the default person:
//! `cargo run --release -p teamwork --example layout [seed]`.
use teamwork::robot::{RobotConfig, RobotKind};
use teamwork::sim::{run, SimConfig};
use teamwork::{LayoutGen, PersonModel, TaskKind};

fn main() {
    let seed: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(0);
    let l = LayoutGen::default().draw(seed);
    let pt = |p: teamwork::P2| format!("[{:.3}, {:.3}]", p.x, p.y);
    let list = |k: TaskKind| l.tasks.iter().filter(|t| t.kind == k).map(|t| pt(t.at)).collect::<Vec<_>>().join(", ");
    println!("# robot motion = {{ kind = \"static\", at = {} }}", pt(l.robot));
    println!("person = {}\none_agent = [{}]\njoint = [{}]", pt(l.person), list(TaskKind::One), list(TaskKind::Joint));
    for kind in RobotKind::ALL {
        let o = run(&l, PersonModel::default(), RobotConfig::new(kind), seed, &SimConfig::default());
        println!("# {:20} {:?} s, robot one-agent {}, plans {}", kind.name(), o.completion, o.robot_one_agent, o.changes.len());
    }
}
