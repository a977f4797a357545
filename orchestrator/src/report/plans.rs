//! The planning part of a record, when it has one: `plans.csv`,
//! `plan_paths.csv`, `obstacles.csv`, the robots' headings, and what
//! `run.json` says of the planner, the obstacles and the sensors. Read only
//! when `plans.csv` exists, so a record without planned robots is read
//! exactly as before.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::read::{read_csv, ReadError};

/// `run.json`'s `planning`, the fields the report uses.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct PlanningInfo {
    #[serde(default)]
    pub planner: String,
    #[serde(default)]
    pub safe_distance: Option<f64>,
}

/// One entry of `run.json`'s `obstacles`.
#[derive(Debug, Clone, Deserialize)]
pub struct ObstacleInfo {
    pub id: usize,
    pub shape: String,
    #[serde(default)]
    pub radius: Option<f64>,
    #[serde(default)]
    pub size: Option<[f64; 2]>,
    #[serde(default)]
    pub motion: serde_json::Value,
}

impl ObstacleInfo {
    /// A static obstacle is drawn once; a moving one at each chosen step.
    pub fn moving(&self) -> bool {
        self.motion.get("kind").and_then(|k| k.as_str()) != Some("static")
    }

    /// Its outline, centred at the origin.
    pub fn outline(&self) -> Option<Outline> {
        match (self.shape.as_str(), self.radius, self.size) {
            ("circle", Some(r), _) => Some(Outline::Circle(r)),
            ("rectangle", _, Some([w, h])) => Some(Outline::Rectangle(w, h)),
            _ => None,
        }
    }
}

/// An obstacle's shape: a circle of a radius, or an axis-aligned
/// rectangle of (width, height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outline {
    Circle(f64),
    Rectangle(f64, f64),
}

/// A robot's sensor, the fields that give its sensing domain.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct SensorInfo {
    #[serde(default)]
    pub kind: String,
    #[serde(default)]
    pub max_range: Option<f64>,
    #[serde(default)]
    pub fov: Option<f64>,
    #[serde(default)]
    pub det_cov: Option<[f64; 4]>,
}

/// Where a sensor sees, relative to the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Domain {
    /// Range and full angle about the heading.
    Sector { range: f64, fov: f64 },
    /// A radius about the robot.
    Disc(f64),
}

impl SensorInfo {
    /// A sector for a sensor with a range and a field of view, a disc for
    /// one with a range only, and for a binary sensor the disc of
    /// 2 standard deviations of its detection kernel; None for an
    /// unlimited sensor.
    pub fn domain(&self) -> Option<Domain> {
        match (self.max_range, self.fov, self.det_cov) {
            (Some(range), Some(fov), _) => Some(Domain::Sector { range, fov }),
            (Some(range), None, _) => Some(Domain::Disc(range)),
            (None, _, Some(c)) if self.kind == "binary" && c[0] > 0.0 => Some(Domain::Disc(2.0 * c[0].sqrt())),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
struct AgentSensor {
    id: u16,
    #[serde(default)]
    sensor: SensorInfo,
}

#[derive(Debug, Clone, Deserialize)]
struct PlanRun {
    #[serde(default)]
    planning: Option<PlanningInfo>,
    #[serde(default)]
    obstacles: Vec<ObstacleInfo>,
    #[serde(default)]
    agents: Vec<AgentSensor>,
}

/// One entry of `summary.json`'s `planning.agents`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct PlanAgentSummary {
    pub agent: u16,
    #[serde(default)]
    pub first_detection: Option<u32>,
    #[serde(default)]
    pub localised_at: Option<u32>,
    #[serde(default)]
    pub in_view_after_detection: Option<f64>,
    #[serde(default)]
    pub min_clearance: Option<f64>,
    #[serde(default)]
    pub solve_us_median: Option<u32>,
    #[serde(default)]
    pub solve_us_p99: Option<u32>,
    #[serde(default)]
    pub fallbacks: u32,
    #[serde(default)]
    pub final_error: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
struct PlanningSummary {
    #[serde(default)]
    agents: Vec<PlanAgentSummary>,
}

#[derive(Debug, Clone, Default, Deserialize)]
struct SummaryPlanning {
    #[serde(default)]
    planning: Option<PlanningSummary>,
}

/// A row of `plans.csv`, the columns the report uses.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRow {
    pub step: u32,
    pub agent: u16,
    pub planner: String,
    pub solve_us: u32,
    /// Fallbacks so far.
    pub fallbacks: u32,
    pub clearance: Option<f64>,
    pub detected: bool,
    pub tr_p: Option<f64>,
    pub localised: bool,
}

/// A row of `robots.csv` with the heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub step: u32,
    pub agent: u16,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// The planning part of one record.
#[derive(Debug, Clone, Default)]
pub struct Plans {
    pub planning: Option<PlanningInfo>,
    pub obstacles: Vec<ObstacleInfo>,
    /// Per agent id.
    pub sensors: BTreeMap<u16, SensorInfo>,
    pub rows: Vec<PlanRow>,
    /// (step, agent) -> the planned positions for steps k+1..k+H.
    pub paths: BTreeMap<(u32, u16), Vec<(f64, f64)>>,
    /// (step, obstacle) -> centre.
    pub obstacle_at: BTreeMap<(u32, usize), (f64, f64)>,
    pub poses: Vec<Pose>,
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

/// A planned position `i` steps ahead: (i, x, y).
type PathPoint = (u32, f64, f64);

fn optional(v: &str) -> Result<Option<f64>, String> {
    if v.is_empty() {
        Ok(None)
    } else {
        v.parse().map(Some).map_err(|_| format!("`{v}` is not a number or empty"))
    }
}

fn flag(v: u8) -> Result<bool, String> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(format!("{v} is not 0 or 1")),
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ReadError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReadError::Io { path: path.to_owned(), source })?;
    serde_json::from_str(&text).map_err(|source| ReadError::Json { path: path.to_owned(), source })
}

/// The planning part of the record in `dir`; None without `plans.csv`.
pub fn load(dir: &Path) -> Result<Option<Plans>, ReadError> {
    let plans_csv = dir.join("plans.csv");
    if !plans_csv.exists() {
        return Ok(None);
    }
    let run: PlanRun = read_json(&dir.join("run.json"))?;
    let summary_path = dir.join("summary.json");
    let summary = if summary_path.exists() {
        read_json::<SummaryPlanning>(&summary_path)?.planning.map(|p| p.agents)
    } else {
        None
    };
    let rows = read_csv(
        &plans_csv,
        &["step", "agent", "planner", "solve_us", "fallbacks", "clearance", "detected", "tr_p", "localised"],
        |f| {
            Ok(PlanRow {
                step: f.get(0)?,
                agent: f.get(1)?,
                planner: f.get(2)?,
                solve_us: f.get(3)?,
                fallbacks: f.get(4)?,
                clearance: optional(&f.get::<String>(5)?)?,
                detected: flag(f.get(6)?)?,
                tr_p: optional(&f.get::<String>(7)?)?,
                localised: flag(f.get(8)?)?,
            })
        },
    )?;
    // (step, agent) -> (i, x, y), sorted by i below.
    let mut paths: BTreeMap<(u32, u16), Vec<PathPoint>> = BTreeMap::new();
    for (step, agent, i, x, y) in read_csv(&dir.join("plan_paths.csv"), &["step", "agent", "i", "x", "y"], |f| {
        Ok((f.get::<u32>(0)?, f.get::<u16>(1)?, f.get::<u32>(2)?, f.get::<f64>(3)?, f.get::<f64>(4)?))
    })? {
        paths.entry((step, agent)).or_default().push((i, x, y));
    }
    let paths = paths
        .into_iter()
        .map(|(k, mut v)| {
            v.sort_by_key(|p| p.0);
            (k, v.into_iter().map(|(_, x, y)| (x, y)).collect())
        })
        .collect();
    let obstacle_at = read_csv(&dir.join("obstacles.csv"), &["step", "obstacle", "x", "y"], |f| {
        Ok(((f.get::<u32>(0)?, f.get::<usize>(1)?), (f.get::<f64>(2)?, f.get::<f64>(3)?)))
    })?
    .into_iter()
    .collect();
    let poses = read_csv(&dir.join("robots.csv"), &["step", "agent", "x", "y", "theta"], |f| {
        Ok(Pose { step: f.get(0)?, agent: f.get(1)?, x: f.get(2)?, y: f.get(3)?, theta: f.get(4)? })
    })?;
    Ok(Some(Plans {
        planning: run.planning,
        obstacles: run.obstacles,
        sensors: run.agents.into_iter().map(|a| (a.id, a.sensor)).collect(),
        rows,
        paths,
        obstacle_at,
        poses,
        summary,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensing_domains() {
        let s = |kind: &str, max_range, fov, det_cov| SensorInfo { kind: kind.into(), max_range, fov, det_cov };
        assert_eq!(s("linear_fov", Some(5.0), Some(1.0), None).domain(), Some(Domain::Sector { range: 5.0, fov: 1.0 }));
        assert_eq!(s("range", Some(7.0), None, None).domain(), Some(Domain::Disc(7.0)));
        assert_eq!(s("binary", None, None, Some([9.0, 0.0, 0.0, 9.0])).domain(), Some(Domain::Disc(6.0)));
        assert_eq!(s("bearing", None, None, None).domain(), None);
    }

    #[test]
    fn obstacle_outlines_and_motion() {
        let o: ObstacleInfo = serde_json::from_str(
            r#"{"id": 1, "shape": "rectangle", "size": [10, 4], "motion": {"kind": "static", "at": [1, 2]}}"#,
        )
        .unwrap();
        assert_eq!(o.outline(), Some(Outline::Rectangle(10.0, 4.0)));
        assert!(!o.moving());
        let o: ObstacleInfo =
            serde_json::from_str(r#"{"id": 0, "shape": "circle", "radius": 1, "motion": {"kind": "circle"}}"#).unwrap();
        assert_eq!(o.outline(), Some(Outline::Circle(1.0)));
        assert!(o.moving());
    }
}
