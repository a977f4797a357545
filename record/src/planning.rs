//! The writer of the planned robots' and obstacles' files (RECORD.md):
//! `obstacles.csv`, `plans.csv` and `plan_paths.csv`. Created only for a
//! scenario with planned robots or obstacles; flushed with each step.

use std::path::Path;

use protocol::planning::PlanReport;
use protocol::Vec2;

use crate::csv_file::CsvFile;
use crate::{obstacles, plan_paths, plans, RecordError};

pub use crate::plans::HEADER as PLANS_HEADER;

pub struct PlanRecord {
    obstacles: CsvFile<obstacles::Row>,
    plans: CsvFile<plans::Row>,
    paths: CsvFile<plan_paths::Row>,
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

impl PlanRow<'_> {
    /// The `plans.csv` row.
    pub fn row(&self) -> plans::Row {
        let p = self.plan;
        let k = p.kalman.as_ref();
        plans::Row {
            step: self.step,
            agent: self.agent,
            planner: self.planner.to_owned(),
            next_x: p.next.x,
            next_y: p.next.y,
            next_theta: p.next.theta,
            speed: p.speed,
            input1: p.input[0],
            input2: p.input[1],
            objective: p.objective,
            iterations: p.iterations,
            solve_us: p.solve_us,
            fallback: p.fallback.as_deref().map(plans::one_field),
            fallbacks: p.fallbacks,
            clearance: self.clearance,
            detected: self.detected,
            kalman_x: k.map(|k| k.mean.x),
            kalman_y: k.map(|k| k.mean.y),
            tr_p: k.map(|k| k.cov[0] + k.cov[3]),
            pnd: p.pnd,
            components: p.components,
            localised: p.localised,
        }
    }

    /// The `plan_paths.csv` rows: the planned positions, `i` from 1.
    pub fn paths(&self) -> impl Iterator<Item = plan_paths::Row> + '_ {
        self.plan.planned.iter().enumerate().map(|(i, q)| plan_paths::Row {
            step: self.step,
            agent: self.agent,
            i: i + 1,
            x: q.x,
            y: q.y,
        })
    }
}

impl PlanRecord {
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        Ok(Self {
            obstacles: CsvFile::create(dir, "obstacles.csv", obstacles::HEADER)?,
            plans: CsvFile::create(dir, "plans.csv", plans::HEADER)?,
            paths: CsvFile::create(dir, "plan_paths.csv", plan_paths::HEADER)?,
        })
    }

    pub fn obstacle(&mut self, step: u32, obstacle: usize, p: Vec2) -> Result<(), RecordError> {
        self.obstacles.row(&obstacles::Row { step, obstacle, x: p.x, y: p.y })
    }

    pub fn plan(&mut self, row: &PlanRow<'_>) -> Result<(), RecordError> {
        self.plans.row(&row.row())?;
        for path in row.paths() {
            self.paths.row(&path)?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.obstacles.flush()?;
        self.plans.flush()?;
        self.paths.flush()
    }
}
