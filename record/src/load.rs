//! A whole record read at once, as `swarm report` uses it: every file's
//! rows, the PDF index, and the planning part when there is one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::read::{PdfIndex, ReadError, RecordDir};
use crate::run_info::{ObstacleInfo, PlanningInfo, SensorInfo};
use crate::summary::PlanAgentSummary;
use crate::{estimates, plan_paths, plans, robots, topology, truth, RunInfo, Summary, CF};

/// A whole run record, loaded.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub dir: PathBuf,
    pub run: RunInfo,
    /// `None` when the run died before writing it.
    pub summary: Option<Summary>,
    pub truth: Vec<truth::Row>,
    pub robots: Vec<robots::Row>,
    pub topology: Vec<topology::Row>,
    pub estimates: Vec<estimates::Row>,
    pub events: Vec<serde_json::Value>,
    pub pdfs: PdfIndex,
    /// The planning files, when the run had planned robots or obstacles.
    pub plans: Option<Plans>,
}

/// The planning part of one record: `plans.csv`, `plan_paths.csv`,
/// `obstacles.csv`, the robots' poses, and what `run.json` and
/// `summary.json` say of the planner, the obstacles and the sensors.
#[derive(Debug, Clone, Default)]
pub struct Plans {
    pub planning: Option<PlanningInfo>,
    pub obstacles: Vec<ObstacleInfo>,
    /// Per agent id.
    pub sensors: BTreeMap<u16, SensorInfo>,
    pub rows: Vec<plans::Row>,
    /// (step, agent) -> the planned positions for steps k+1..k+H.
    pub paths: BTreeMap<(u32, u16), Vec<(f64, f64)>>,
    /// (step, obstacle) -> centre.
    pub obstacle_at: BTreeMap<(u32, usize), (f64, f64)>,
    pub poses: Vec<robots::Row>,
    /// `summary.json`'s `planning.agents`, when the run wrote them.
    pub summary: Option<Vec<PlanAgentSummary>>,
}

impl Plans {
    /// The planned robots, in id order.
    pub fn agents(&self) -> Vec<u16> {
        let mut a: Vec<u16> = self.rows.iter().map(|r| r.agent).collect();
        a.sort_unstable();
        a.dedup();
        a
    }

    /// The first and last step with a plan, if any.
    pub fn step_range(&self) -> Option<(u32, u32)> {
        let lo = self.rows.iter().map(|r| r.step).min()?;
        let hi = self.rows.iter().map(|r| r.step).max()?;
        Some((lo, hi))
    }
}

impl Loaded {
    /// Loads the record in `dir`. A missing `summary.json` is allowed (a
    /// run cut short by a crash); so are missing planning files for a run
    /// without `plans.csv`; every other file is required.
    pub fn load(dir: &Path) -> Result<Loaded, ReadError> {
        let r = RecordDir::new(dir);
        let run = r.run()?;
        let summary = r.summary()?;
        let robots = r.robots()?;
        let plans = match r.plans()? {
            None => None,
            Some(rows) => Some(plans_of(&r, &run, summary.as_ref(), rows, &robots)?),
        };
        Ok(Loaded {
            dir: dir.to_owned(),
            truth: r.truth()?,
            topology: r.topology()?,
            estimates: r.estimates()?,
            events: r.events()?,
            pdfs: r.pdfs()?,
            robots,
            plans,
            summary,
            run,
        })
    }

    /// The agent ids of the run, in order.
    pub fn agent_ids(&self) -> Vec<u16> {
        self.run.agents.iter().map(|a| a.id).collect()
    }

    /// The estimators that wrote rows, in the scenario's order (CF not
    /// included); names the scenario did not list follow, sorted.
    pub fn estimators(&self) -> Vec<String> {
        let mut names: Vec<String> = self.run.estimators.clone();
        let mut extra: Vec<&String> = self.estimates.iter().map(|e| &e.estimator).filter(|n| n.as_str() != CF).collect();
        extra.sort();
        extra.dedup();
        for n in extra {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
        names
    }

    /// The last step with any estimate (0 for an empty record).
    pub fn last_step(&self) -> u32 {
        self.estimates.iter().map(|e| e.step).max().unwrap_or(0)
    }

    /// The number of targets of the run.
    pub fn n_targets(&self) -> usize {
        self.run.targets.len()
    }
}

fn plans_of(
    r: &RecordDir,
    run: &RunInfo,
    summary: Option<&Summary>,
    rows: Vec<plans::Row>,
    robots: &[robots::Row],
) -> Result<Plans, ReadError> {
    // (step, agent) -> its rows, sorted by i below.
    let mut paths: BTreeMap<(u32, u16), Vec<plan_paths::Row>> = BTreeMap::new();
    for p in r.plan_paths()? {
        paths.entry((p.step, p.agent)).or_default().push(p);
    }
    let paths = paths
        .into_iter()
        .map(|(k, mut v)| {
            v.sort_by_key(|p| p.i);
            (k, v.into_iter().map(|p| (p.x, p.y)).collect())
        })
        .collect();
    let obstacle_at = r.obstacles()?.into_iter().map(|o| ((o.step, o.obstacle), (o.x, o.y))).collect();
    Ok(Plans {
        planning: run.planning.clone(),
        obstacles: run.obstacles.clone(),
        sensors: run.agents.iter().map(|a| (a.id, a.sensor.clone())).collect(),
        rows,
        paths,
        obstacle_at,
        poses: robots.to_vec(),
        summary: summary.and_then(|s| s.planning.as_ref()).map(|p| p.agents.clone()),
    })
}
