//! The adaptive-allocation study over seeded layouts:
//! `cargo run --release -p teamwork --example study [layouts] [solver]`.
use std::time::Instant;
use teamwork::plan::Solver;
use teamwork::robot::{RobotConfig, RobotKind};
use teamwork::sim::{run, SimConfig};
use teamwork::{LayoutGen, PersonModel};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(100);
    let solver = if std::env::args().nth(2).as_deref() == Some("milp") {
        Solver::Milp
    } else {
        Solver::Exhaustive
    };
    let gen = LayoutGen::default();
    for kind in RobotKind::ALL {
        let t0 = Instant::now();
        let mut personc = 0;
        let (mut t, mut one, mut both, mut err, mut changes) = (0.0, 0, 0, 0.0, 0);
        for seed in 0..n {
            let l = gen.draw(seed);
            let o = run(
                &l,
                person(
                    std::env::var("BC")
                        .map(|v| v.parse().unwrap())
                        .unwrap_or(1.0),
                ),
                RobotConfig {
                    solver,
                    ..RobotConfig::new(kind)
                },
                seed,
                &SimConfig::default(),
            );
            t += o.completion.unwrap();
            one += o.robot_one_agent;
            both += o.contested_one_agent;
            personc += o.person_one_agent;
            err += o.belief_error_rate;
            changes += o.changes.len();
        }
        println!("{:20} completion {:.3} s, robot one-agent {:.3}, person {:.3}, both {:.3}, belief err {:.2}, plans {:.1} ({:.1} s)", kind.name(), t / n as f64, one as f64 / n as f64, personc as f64 / n as f64, both as f64 / n as f64, err / n as f64, changes as f64 / n as f64, t0.elapsed().as_secs_f64());
    }
}

fn person(b: f64) -> PersonModel {
    let choice = if std::env::var("DIST").is_ok() {
        teamwork::person::Choice::Distance { beta: b }
    } else {
        teamwork::person::Choice::Team { beta: b }
    };
    PersonModel {
        choice,
        ..PersonModel::default()
    }
}
