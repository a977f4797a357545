//! The record of planned robots and obstacles (additions to RECORD.md):
//! `obstacles.csv`, `plans.csv` and `plan_paths.csv`. Created only for a
//! scenario with planned robots or obstacles; flushed with each step.

use std::path::Path;

use protocol::planning::PlanReport;
use protocol::Vec2;

use super::{Csv, RecordError};

pub const PLANS_HEADER: &str = "step,agent,planner,next_x,next_y,next_theta,speed,input1,input2,objective,iterations,solve_us,fallback,fallbacks,clearance,detected,kalman_x,kalman_y,tr_p,pnd,components,localised";

pub struct PlanRecord {
    obstacles: Csv,
    plans: Csv,
    paths: Csv,
}

/// One planned robot's step, as the orchestrator saw it.
pub struct PlanRow<'a> {
    pub step: u32,
    pub agent: u16,
    pub planner: &'a str,
    pub plan: &'a PlanReport,
    /// Distance from the robot to the nearest obstacle boundary at this
    /// step (true geometry); `None` without obstacles.
    pub clearance: Option<f64>,
    /// The robot's sensor detected the (first) target at this step.
    pub detected: bool,
}

impl PlanRecord {
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        Ok(Self {
            obstacles: Csv::create(dir, "obstacles.csv", Some("step,obstacle,x,y"))?,
            plans: Csv::create(dir, "plans.csv", Some(PLANS_HEADER))?,
            paths: Csv::create(dir, "plan_paths.csv", Some("step,agent,i,x,y"))?,
        })
    }

    pub fn obstacle(&mut self, step: u32, obstacle: usize, p: Vec2) -> Result<(), RecordError> {
        self.obstacles.row(format_args!("{step},{obstacle},{},{}", p.x, p.y))
    }

    pub fn plan(&mut self, row: &PlanRow<'_>) -> Result<(), RecordError> {
        let p = row.plan;
        let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        let (kx, ky, tr) = match p.kalman {
            Some(k) => (Some(k.mean.x), Some(k.mean.y), Some(k.cov[0] + k.cov[3])),
            None => (None, None, None),
        };
        self.plans.row(format_args!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            row.step,
            row.agent,
            row.planner,
            p.next.x,
            p.next.y,
            p.next.theta,
            p.speed,
            p.input[0],
            p.input[1],
            p.objective,
            p.iterations,
            p.solve_us,
            // A reason is a short phrase; keep it one CSV field.
            p.fallback.as_deref().unwrap_or("").replace([',', '\n', '"'], " "),
            p.fallbacks,
            opt(row.clearance),
            u8::from(row.detected),
            opt(kx),
            opt(ky),
            opt(tr),
            opt(p.pnd),
            p.components,
            u8::from(p.localised),
        ))?;
        for (i, q) in p.planned.iter().enumerate() {
            self.paths.row(format_args!("{},{},{},{},{}", row.step, row.agent, i + 1, q.x, q.y))?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<(), RecordError> {
        for csv in [&mut self.obstacles, &mut self.plans, &mut self.paths] {
            csv.flush()?;
        }
        Ok(())
    }
}
