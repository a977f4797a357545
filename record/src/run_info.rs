//! `run.json`: the resolved scenario and the run's provenance (keys and
//! meanings: RECORD.md). Every top-level key has a field; what the record
//! only carries along (the network, the prior, the motions, a sensor's
//! noise) stays JSON. Fields the writer always fills are defaulted when
//! read, so a hand-made or partial file still reads.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub seed: u64,
    pub steps: u32,
    #[serde(default)]
    pub clock: String,
    /// Steps per second; only when set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
    #[serde(default)]
    pub step_timeout_ms: u64,
    pub grid: Grid,
    /// The estimators every agent runs, in order (CF is not listed).
    #[serde(default)]
    pub estimators: Vec<String>,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub fifo: Value,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub cbdf: Value,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub prior: Value,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub network: Value,
    #[serde(default)]
    pub actions: Vec<Value>,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub record: Value,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub supervision: Value,
    pub agents: Vec<AgentInfo>,
    pub targets: Vec<TargetInfo>,
    /// Only with planned robots.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planning: Option<PlanningInfo>,
    /// Only with obstacles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleInfo>,
    #[serde(default)]
    pub version: String,
    /// The git commit `swarm` was built from (`unknown` outside git);
    /// empty in a record from before the key.
    #[serde(default)]
    pub commit: String,
    #[serde(default)]
    pub swarm_id: String,
    #[serde(default)]
    pub agent_program: String,
    /// `"iox"` (a process per robot) or `"memory"` (one host process, the
    /// robots talking in memory); records from before the key are `"iox"`.
    #[serde(default = "iox")]
    pub transport: String,
    /// Keys a newer writer added, kept as they are.
    #[serde(flatten)]
    pub other: Map<String, Value>,
}

fn iox() -> String {
    "iox".to_owned()
}

/// `grid`: cell `(ix, iy)` spans `[x_min + ix*dx, x_min + (ix+1)*dx)`,
/// likewise in y.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
    pub nx: usize,
    pub ny: usize,
}

impl Grid {
    pub fn dx(&self) -> f64 {
        (self.x_max - self.x_min) / self.nx as f64
    }

    pub fn dy(&self) -> f64 {
        (self.y_max - self.y_min) / self.ny as f64
    }
}

/// One entry of `agents`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentInfo {
    pub id: u16,
    /// Absent in the first write, before the agents are spawned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pid: Option<u32>,
    #[serde(default)]
    pub sensor: SensorInfo,
    #[serde(default)]
    pub estimators: Vec<String>,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub motion: Value,
    /// `{path, args}` when the robot runs another program than the agent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub program: Option<Value>,
}

/// One entry of `targets`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetInfo {
    pub id: u16,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub motion: Value,
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub model: Value,
}

/// A robot's sensor: the fields that give its sensing domain, the noise
/// fields as they are.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SensorInfo {
    #[serde(default)]
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_range: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub det_cov: Option<[f64; 4]>,
    /// `sigma`, `cov`, `peak`, `p_detect`.
    #[serde(flatten)]
    pub noise: Map<String, Value>,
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

/// `planning`: the planner's name and safe distance typed, its settings
/// as they are.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanningInfo {
    #[serde(default)]
    pub planner: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safe_distance: Option<f64>,
    #[serde(flatten)]
    pub settings: Map<String, Value>,
}

/// One entry of `obstacles`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleInfo {
    pub id: usize,
    pub shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 2]>,
    #[serde(default)]
    pub motion: Value,
}

/// An obstacle's shape: a circle of a radius, or an axis-aligned
/// rectangle of (width, height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outline {
    Circle(f64),
    Rectangle(f64, f64),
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

/// What the run adds to the scenario's own description.
pub struct Provenance<'a> {
    pub version: &'a str,
    /// The git commit of the build (`unknown` outside git).
    pub commit: &'a str,
    pub swarm_id: String,
    pub agent_program: String,
    /// The agents' first pids, in id order; empty before they start.
    pub pids: &'a [u32],
    /// `--transport`: `"iox"` or `"memory"`.
    pub transport: &'a str,
}

impl RunInfo {
    /// `run.json` of a scenario (its `Scenario::record_json`) run as
    /// `provenance` says.
    pub fn of_scenario(scenario: Value, provenance: Provenance<'_>) -> Result<Self, serde_json::Error> {
        let mut info: RunInfo = serde_json::from_value(scenario)?;
        info.version = provenance.version.to_owned();
        info.commit = provenance.commit.to_owned();
        info.swarm_id = provenance.swarm_id;
        info.agent_program = provenance.agent_program;
        info.transport = provenance.transport.to_owned();
        for (a, pid) in info.agents.iter_mut().zip(provenance.pids) {
            a.pid = Some(*pid);
        }
        Ok(info)
    }

    /// The JSON value written to `run.json` (keys sorted, as
    /// `serde_json`'s maps keep them).
    pub fn to_json(&self) -> Value {
        // Only maps with string keys and plain values: cannot fail.
        serde_json::to_value(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn scenario() -> Value {
        json!({
            "name": "t", "seed": 7, "steps": 50, "clock": "lockstep", "step_timeout_ms": 10000,
            "grid": { "x_min": 0.0, "x_max": 100.0, "y_min": -1.5, "y_max": 1e-7, "nx": 100, "ny": 3 },
            "estimators": ["lifo"], "fifo": { "trimming": true, "window": null }, "cbdf": { "rounds": 1 },
            "prior": "uniform", "network": { "topology": "ring" }, "actions": [{ "do": "kill", "agent": 1, "at": 3 }],
            "record": { "pdf_steps": [50] }, "supervision": { "restart": "never" },
            "agents": [
                { "id": 0, "sensor": { "kind": "range", "sigma": 1.0, "max_range": 20.0 }, "estimators": ["lifo"], "motion": { "kind": "static" } },
                { "id": 1, "sensor": { "kind": "binary", "det_cov": [4.0, 0.0, 0.0, 4.0], "peak": 0.9 }, "estimators": ["lifo"],
                  "motion": { "kind": "planned" }, "program": { "path": "/bin/x", "args": [] } },
            ],
            "targets": [{ "id": 0, "motion": { "kind": "static", "at": [1.0, 2.0] }, "model": { "drift": [0.0, 0.0], "sigma": 0.0 } }],
            "planning": { "planner": "search", "dt": 1.0, "safe_distance": 2.0, "horizon": 5 },
            "obstacles": [{ "id": 0, "shape": "circle", "radius": 1.0, "motion": { "kind": "static" } }],
            "later_key": { "x": 1 },
        })
    }

    #[test]
    fn a_scenario_goes_through_unchanged_but_for_the_provenance() {
        let provenance =
            Provenance { version: "0.1.0", commit: "abc123", swarm_id: "ab".into(), agent_program: "/a".into(), pids: &[11, 12], transport: "memory" };
        let info = RunInfo::of_scenario(scenario(), provenance).unwrap();
        let mut want = scenario();
        want["version"] = "0.1.0".into();
        want["commit"] = "abc123".into();
        want["swarm_id"] = "ab".into();
        want["agent_program"] = "/a".into();
        want["transport"] = "memory".into();
        want["agents"][0]["pid"] = 11.into();
        want["agents"][1]["pid"] = 12.into();
        let text = |v: &Value| serde_json::to_string_pretty(v).unwrap();
        assert_eq!(text(&info.to_json()), text(&want));
        // Read back, it is the same value.
        assert_eq!(serde_json::from_value::<RunInfo>(info.to_json()).unwrap(), info);
        // Before the spawn: no pids at all.
        let provenance = Provenance { version: "0.1.0", commit: "abc123", swarm_id: "ab".into(), agent_program: "/a".into(), pids: &[], transport: "iox" };
        let info = RunInfo::of_scenario(scenario(), provenance).unwrap();
        assert!(info.to_json()["agents"][0].get("pid").is_none());
    }

    #[test]
    fn a_record_from_before_the_transport_key_was_multi_process() {
        let mut old = scenario();
        old.as_object_mut().unwrap().remove("later_key");
        let info: RunInfo = serde_json::from_value(old).unwrap();
        assert_eq!(info.transport, "iox");
        assert!(info.other.is_empty());
    }

    #[test]
    fn the_grid_is_required() {
        let err = serde_json::from_str::<RunInfo>(r#"{"steps": 5, "agents": [], "targets": []}"#).unwrap_err();
        assert!(err.to_string().contains("grid"), "{err}");
    }

    #[test]
    fn sensing_domains() {
        let s = |kind: &str, max_range, fov, det_cov| SensorInfo { kind: kind.into(), max_range, fov, det_cov, noise: Map::new() };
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
