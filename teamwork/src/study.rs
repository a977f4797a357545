//! The two studies of chapter 6 over seeded layouts, as the tests and the
//! reports run them.

use serde::{Deserialize, Serialize};

use crate::layout::{scatter, LayoutGen};
use crate::person::PersonModel;
use crate::plan::Solver;
use crate::predict::{Sum, Tour};
use crate::robot::{RobotConfig, RobotKind};
use crate::sim::{run, SimConfig};

/// One robot type's means over the layouts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSummary {
    pub robot: RobotKind,
    pub layouts: usize,
    /// Mean completion time, s.
    pub completion: f64,
    /// Its standard error, s.
    pub completion_se: f64,
    /// Mean one-agent tasks per layout the robot did (not contested).
    pub robot_one_agent: f64,
    pub person_one_agent: f64,
    /// Share of one-agent tasks both competed for.
    pub contested_share: f64,
    /// Mean share of the steps the MAP goal was not the person's.
    pub belief_error: f64,
    pub plans: f64,
    /// Slowest single (re-)plan, microseconds.
    pub worst_solve_us: u64,
    pub mean_solve_us: f64,
}

/// Runs every robot on layouts `0..layouts` of `gen` with the same person
/// (seed = layout seed) for each robot.
pub fn allocation(
    gen: &LayoutGen,
    layouts: u64,
    person: PersonModel,
    solver: Solver,
) -> Vec<RobotSummary> {
    RobotKind::ALL
        .iter()
        .map(|&kind| {
            let mut times = Vec::new();
            let (mut one, mut pone, mut cont, mut total_one, mut err, mut plans) =
                (0, 0, 0, 0, 0.0, 0);
            let (mut worst, mut solve_sum) = (0u64, 0u64);
            for seed in 0..layouts {
                let l = gen.draw(seed);
                let cfg = RobotConfig {
                    solver,
                    ..RobotConfig::new(kind)
                };
                let o = run(&l, person, cfg, seed, &SimConfig::default());
                times.push(o.completion.unwrap_or(f64::NAN));
                one += o.robot_one_agent;
                pone += o.person_one_agent;
                cont += o.contested_one_agent;
                total_one += l.one_agent();
                err += o.belief_error_rate;
                plans += o.changes.len();
                for c in &o.changes {
                    worst = worst.max(c.solve_us);
                    solve_sum += c.solve_us;
                }
            }
            let n = layouts as f64;
            let mean = times.iter().sum::<f64>() / n;
            let var = times.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
            RobotSummary {
                robot: kind,
                layouts: layouts as usize,
                completion: mean,
                completion_se: (var / n).sqrt(),
                robot_one_agent: one as f64 / n,
                person_one_agent: pone as f64 / n,
                contested_share: cont as f64 / total_one.max(1) as f64,
                belief_error: err / n,
                plans: plans as f64 / n,
                worst_solve_us: worst,
                mean_solve_us: solve_sum as f64 / plans.max(1) as f64,
            }
        })
        .collect()
}

/// The t-predictability study's layout `seed`: 5 targets for even seeds, 6
/// for odd, and the robot's start, uniform in a 10 m square, every two
/// points at least 0.5 m apart (the dissertation: "a square domain with
/// five or six targets"; its size and spacing are not given).
pub fn tour(seed: u64) -> Tour {
    use rand::{rngs::StdRng, SeedableRng};
    let mut rng = StdRng::seed_from_u64(seed ^ 0x0006_0003_0002);
    let n = 5 + (seed % 2) as usize;
    let pts = scatter(&mut rng, n + 1, 10.0, 0.5);
    Tour {
        start: pts[0],
        targets: pts[1..].to_vec(),
    }
}

/// Exact against l-best t-predictable planning over layouts `0..layouts`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictSummary {
    pub t: usize,
    pub l: usize,
    pub beta: f64,
    pub layouts: usize,
    /// Layouts where both choose the same sequence.
    pub agree: usize,
    /// The approximation's choice's exact t-predictability over the
    /// optimum's: worst, and mean over the layouts that disagree and over
    /// all.
    pub worst_ratio: f64,
    pub mean_ratio_disagreeing: f64,
    pub mean_ratio_all: f64,
}

pub fn predictability(layouts: u64, t: usize, l: usize, beta: f64) -> PredictSummary {
    let (mut agree, mut worst, mut dis_sum, mut all_sum) = (0, 1.0f64, 0.0, 0.0);
    for seed in 0..layouts {
        let tr = tour(seed);
        let e = tr.plan(t, beta, Sum::Exact);
        let a = tr.plan(t, beta, Sum::LBest(l));
        let r = tr.t_predictability(&a.order, t, beta, Sum::Exact) / e.p;
        all_sum += r;
        if a.order == e.order {
            agree += 1;
        } else {
            worst = worst.min(r);
            dis_sum += r;
        }
    }
    let dis = layouts as usize - agree;
    PredictSummary {
        t,
        l,
        beta,
        layouts: layouts as usize,
        agree,
        worst_ratio: worst,
        mean_ratio_disagreeing: if dis == 0 { 1.0 } else { dis_sum / dis as f64 },
        mean_ratio_all: all_sum / layouts as f64,
    }
}
