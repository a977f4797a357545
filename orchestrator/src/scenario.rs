//! The validated scenario: what the rest of the orchestrator runs. Built
//! only by [`crate::config`], so every value here is in range and every
//! default is filled in.

use std::time::Duration;

use protocol::orchestrator_to_agent::{AgentSpec, EstimatorKind, TargetModel, TransportLimits};
use protocol::sensor::{SensorModel, SensorSpec};
use protocol::{AgentId, GridSpec, Step, SwarmId};
use serde::{Serialize, Serializer};
use serde_json::{json, Map, Value};

pub use crate::links::Network;
pub use crate::world::Motion;

/// How steps are paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockMode {
    /// Step `k+1` starts when every live agent reported step `k`, or when
    /// the step timeout passes (RUNTIME.md, Clock).
    Lockstep,
}

impl ClockMode {
    /// The name in configs and `run.json`.
    pub fn name(&self) -> &'static str {
        match self {
            ClockMode::Lockstep => "lockstep",
        }
    }
}

/// The filters' initial PDF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Prior {
    /// Equal mass in every cell of the grid.
    Uniform,
}

impl Prior {
    /// The name in configs and `run.json`.
    pub fn name(&self) -> &'static str {
        match self {
            Prior::Uniform => "uniform",
        }
    }
}

/// One robot; its id is its index in [`Scenario::robots`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    pub sensor: SensorSpec,
    pub motion: Motion,
}

/// One target; its id is its index in [`Scenario::targets`].
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSpec {
    /// How it really moves (the ground truth).
    pub motion: Motion,
    /// How the filters believe it moves.
    pub model: TargetModel,
}

/// A validated scenario. Serialises as the scenario part of `run.json`
/// (see [`Scenario::record_json`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The config's `name`, or its file stem.
    pub name: String,
    pub seed: u64,
    /// Steps `1..=steps` are run.
    pub steps: Step,
    pub clock: ClockMode,
    /// Lockstep: how long to wait for a step's reports before recording
    /// the laggards as missing it.
    pub step_timeout_ms: u64,
    /// The field and its histogram grid.
    pub grid: GridSpec,
    /// Every agent runs all of these, in this order; no duplicates.
    pub estimators: Vec<EstimatorKind>,
    /// At least one; ids are indices.
    pub robots: Vec<RobotSpec>,
    /// At least one; ids are indices.
    pub targets: Vec<TargetSpec>,
    /// Checked against `robots.len()`.
    pub network: Network,
    /// Steps at which full PDFs are written to `pdf/`, ascending, no
    /// duplicates, each in `1..=steps`.
    pub pdf_steps: Vec<Step>,
    pub prior: Prior,
}

impl Scenario {
    pub fn step_timeout(&self) -> Duration {
        Duration::from_millis(self.step_timeout_ms)
    }

    pub fn n_robots(&self) -> usize {
        self.robots.len()
    }

    pub fn n_targets(&self) -> usize {
        self.targets.len()
    }

    /// Whether the PDFs of `step` are recorded (a tick's `want_pdf`).
    pub fn wants_pdf(&self, step: Step) -> bool {
        self.pdf_steps.binary_search(&step).is_ok()
    }

    /// Every robot's sensor, indexed by agent id.
    pub fn sensors(&self) -> Vec<SensorSpec> {
        self.robots.iter().map(|r| r.sensor).collect()
    }

    /// Every target's filter model, indexed by target id.
    pub fn target_models(&self) -> Vec<TargetModel> {
        self.targets.iter().map(|t| t.model).collect()
    }

    /// What agent `agent` is told at launch.
    pub fn agent_spec(&self, swarm: SwarmId, agent: AgentId, limits: TransportLimits) -> AgentSpec {
        AgentSpec {
            swarm,
            agent,
            seed: self.seed,
            steps: self.steps,
            grid: self.grid,
            sensors: self.sensors(),
            targets: self.target_models(),
            estimators: self.estimators.clone(),
            fifo: protocol::orchestrator_to_agent::FifoOptions::default(),
            clock: match self.clock {
                ClockMode::Lockstep => protocol::orchestrator_to_agent::ClockMode::Lockstep,
            },
            first_step: 1,
            limits,
        }
    }

    /// The resolved scenario in `run.json`'s shape (RECORD.md): `name`,
    /// `seed`, `steps`, `clock`, `step_timeout_ms`, `grid`, `estimators`,
    /// `prior`, `network`, `record.pdf_steps`, `agents` (`id`, `sensor`,
    /// `estimators`, `motion`) and `targets` (`id`, `motion`, `model`). The
    /// run adds `version` and each agent's `pid`.
    pub fn record_json(&self) -> Value {
        let estimators: Vec<&str> = self.estimators.iter().map(EstimatorKind::name).collect();
        let agents: Vec<Value> = self
            .robots
            .iter()
            .enumerate()
            .map(|(id, r)| {
                json!({
                    "id": id,
                    "sensor": sensor_json(&r.sensor),
                    "estimators": estimators,
                    "motion": r.motion,
                })
            })
            .collect();
        let targets: Vec<Value> = self
            .targets
            .iter()
            .enumerate()
            .map(|(id, t)| json!({ "id": id, "motion": t.motion, "model": model_json(&t.model) }))
            .collect();
        json!({
            "name": self.name,
            "seed": self.seed,
            "steps": self.steps,
            "clock": self.clock,
            "step_timeout_ms": self.step_timeout_ms,
            "grid": grid_json(&self.grid),
            "estimators": estimators,
            "prior": self.prior,
            "network": self.network,
            "record": { "pdf_steps": self.pdf_steps },
            "agents": agents,
            "targets": targets,
        })
    }
}

impl Serialize for Scenario {
    /// The same shape as [`Scenario::record_json`].
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.record_json().serialize(s)
    }
}

/// A sensor as in `run.json`: `kind`, its noise fields, and `max_range`,
/// `fov`, `p_detect` only where the domain is limited.
pub fn sensor_json(sensor: &SensorSpec) -> Value {
    let mut m = Map::new();
    m.insert("kind".into(), sensor.model.kind().into());
    match sensor.model {
        SensorModel::Range { sigma } | SensorModel::Bearing { sigma } => {
            m.insert("sigma".into(), sigma.into());
        }
        SensorModel::RangeBearing { cov } | SensorModel::LinearFov { cov } => {
            m.insert("cov".into(), json!(cov));
        }
        SensorModel::Binary { det_cov, peak } => {
            m.insert("det_cov".into(), json!(det_cov));
            m.insert("peak".into(), peak.into());
        }
    }
    let d = sensor.domain;
    if let Some(r) = d.max_range {
        m.insert("max_range".into(), r.into());
    }
    if let Some(fov) = d.fov {
        m.insert("fov".into(), fov.into());
    }
    if d.p_detect != 1.0 {
        m.insert("p_detect".into(), d.p_detect.into());
    }
    Value::Object(m)
}

/// A target's filter model: `{"drift": [x, y], "sigma": s}`.
pub fn model_json(model: &TargetModel) -> Value {
    json!({ "drift": [model.drift.x, model.drift.y], "sigma": model.sigma })
}

/// The grid: `{"x_min", "x_max", "y_min", "y_max", "nx", "ny"}`.
pub fn grid_json(g: &GridSpec) -> Value {
    json!({
        "x_min": g.x_min, "x_max": g.x_max,
        "y_min": g.y_min, "y_max": g.y_max,
        "nx": g.nx, "ny": g.ny,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::sensor::SensorDomain;

    #[test]
    fn sensor_json_shapes() {
        let bearing = SensorSpec {
            model: SensorModel::Bearing { sigma: 0.5 },
            domain: SensorDomain::default(),
        };
        assert_eq!(sensor_json(&bearing), json!({"kind": "bearing", "sigma": 0.5}));
        let limited = SensorSpec {
            model: SensorModel::Binary { det_cov: [4.0, 0.0, 0.0, 4.0], peak: 0.9 },
            domain: SensorDomain { max_range: Some(20.0), fov: Some(1.0), p_detect: 0.8 },
        };
        assert_eq!(
            sensor_json(&limited),
            json!({
                "kind": "binary", "det_cov": [4.0, 0.0, 0.0, 4.0], "peak": 0.9,
                "max_range": 20.0, "fov": 1.0, "p_detect": 0.8,
            })
        );
        let cov = SensorSpec {
            model: SensorModel::LinearFov { cov: [1.0, 0.0, 0.0, 2.0] },
            domain: SensorDomain { max_range: None, fov: Some(0.5), p_detect: 1.0 },
        };
        assert_eq!(
            sensor_json(&cov),
            json!({"kind": "linear_fov", "cov": [1.0, 0.0, 0.0, 2.0], "fov": 0.5})
        );
    }
}
