//! The validated scenario: what the rest of the orchestrator runs. Built
//! only by [`crate::config`], so every value here is in range and every
//! default is filled in.

use std::time::Duration;

use protocol::control::Action;
use protocol::model::{EstimatorKind, FifoOptions, TargetModel};
use protocol::orchestrator_to_agent::{AgentSpec, TransportLimits};
use protocol::planning::{
    Mission, ObstacleShape, ObstacleSpec, PlannerSpec, RobotKinematics, RobotLimits, RobotModel, SqpOptions,
};
use protocol::sensor::{SensorModel, SensorSpec};
use protocol::{AgentId, GridSpec, Step, SwarmId};
use serde::{Serialize, Serializer};
use serde_json::{json, Map, Value};

use crate::links::control::LinkControl;
pub use crate::links::{Network, Topology};
pub use crate::world::{Motion, TruthNoise};

/// How steps are paced: protocol's own type, so what the agents are told
/// is what the clock does.
pub use protocol::orchestrator_to_agent::ClockMode;

/// The name of a clock mode in configs and `run.json`.
pub fn clock_name(mode: ClockMode) -> &'static str {
    match mode {
        ClockMode::Lockstep => "lockstep",
        ClockMode::Realtime => "realtime",
    }
}

/// One action of the scenario's `[[actions]]`, or the undoing of one that
/// has a `for` (which the config expands into its own entry).
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduledAction {
    /// It takes effect at this step, before the step's links are made:
    /// the links of step `at` already reflect it.
    pub at: Step,
    pub action: Action,
}

/// The filters' initial PDF: uniform, or a Gaussian mixture.
pub use protocol::planning::Prior;

/// `run.json`'s `prior`: `"uniform"` or `{"mixture": [{weight, mean, cov}]}`.
pub fn prior_json(prior: &Prior) -> Value {
    match prior {
        Prior::Uniform => "uniform".into(),
        Prior::Mixture(cs) => json!({ "mixture": cs.iter().map(|c| json!({
            "weight": c.weight, "mean": [c.mean.x, c.mean.y], "cov": c.cov,
        })).collect::<Vec<_>>() }),
    }
}

/// One robot; its id is its index in [`Scenario::robots`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    pub sensor: SensorSpec,
    /// Its path; for a planned robot, a static motion at its start pose.
    pub motion: Motion,
    /// It moves by its own planner ([`Scenario::planning`]).
    pub planned: bool,
}

/// How planned robots move and plan: one `[planning]` for all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planning {
    pub model: RobotModel,
    pub limits: RobotLimits,
    /// Seconds per step.
    pub dt: f64,
    pub planner: PlannerSpec,
    pub sqp: SqpOptions,
}

/// One obstacle; its id is its index in [`Scenario::obstacles`].
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    pub shape: ObstacleShape,
    pub motion: Motion,
}

/// One target; its id is its index in [`Scenario::targets`].
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSpec {
    /// How it really moves (the ground truth), without its noise.
    pub motion: Motion,
    /// Process noise on the true path (config `motion.noise`), seeded from
    /// the run seed and the target's id ([`crate::world::truth`]).
    pub noise: Option<TruthNoise>,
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
    /// Steps per second: the pace of a realtime clock (always given), or an
    /// upper bound on a lockstep one's (`None`: as fast as the agents go).
    /// In `(0, MAX_RATE]`. The command line's `--rate` replaces it
    /// (`config::Overrides`), so this is the pace the run uses.
    pub rate: Option<f64>,
    /// Lockstep: how long to wait for a step's reports before recording
    /// the laggards as missing it.
    pub step_timeout_ms: u64,
    /// The field and its histogram grid.
    pub grid: GridSpec,
    /// Every agent runs all of these, in this order; no duplicates.
    pub estimators: Vec<EstimatorKind>,
    /// Options of the FIFO estimator (the defaults unless `fifo` is listed
    /// and `[estimation] fifo` sets them).
    pub fifo: FifoOptions,
    /// CbDF rounds per step.
    pub cbdf_rounds: u32,
    /// At least one; ids are indices.
    pub robots: Vec<RobotSpec>,
    /// At least one; ids are indices.
    pub targets: Vec<TargetSpec>,
    /// Checked against `robots.len()`.
    pub network: Network,
    /// Sorted by step (stable: undoings first, then file order); every
    /// robot and link they name exists, every step is in `1..=steps`.
    pub actions: Vec<ScheduledAction>,
    /// Steps whose full PDFs go to `pdf/`: ascending, unique, in `1..=steps`.
    pub pdf_steps: Vec<Step>,
    pub prior: Prior,
    /// Set when some robot is planned.
    pub planning: Option<Planning>,
    pub obstacles: Vec<Obstacle>,
    /// Restart policy and per-robot agent programs.
    pub supervision: crate::supervise::Supervision,
    /// `[people]` (chapter 5) and `[tasks]` (chapter 6).
    pub people: Option<crate::world::people::PeopleSpec>,
    pub tasks: Option<crate::world::tasks::TaskRun>,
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

    /// The link overrides of a fresh run, seeded from the run seed.
    pub fn link_control(&self) -> LinkControl {
        LinkControl::new(self.n_robots(), self.seed)
    }

    /// The scheduled actions taking effect at `step`, in order.
    pub fn actions_at(&self, step: Step) -> &[ScheduledAction] {
        let from = self.actions.partition_point(|a| a.at < step);
        let to = self.actions.partition_point(|a| a.at <= step);
        &self.actions[from..to]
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
            fifo: self.fifo,
            clock: self.clock,
            // A restarted agent's spec sets its own first step.
            first_step: 1,
            previous_last_step: 0,
            cbdf_rounds: self.cbdf_rounds,
            limits,
            prior: self.prior.clone(),
            mission: self.mission(agent),
            teamwork: self.tasks.as_ref().map(crate::world::tasks::TaskRun::spec),
        }
    }

    /// The mission of robot `agent`, if it is planned.
    pub fn mission(&self, agent: AgentId) -> Option<Mission> {
        let robot = self.robots.get(usize::from(agent)).filter(|r| r.planned)?;
        let p = self.planning?;
        Some(Mission {
            kinematics: RobotKinematics { model: p.model, limits: p.limits, dt: p.dt, start: robot.motion.pose_at(1) },
            planner: p.planner,
            sqp: p.sqp,
            obstacles: self
                .obstacles
                .iter()
                .map(|o| ObstacleSpec { shape: o.shape, moving: !matches!(o.motion, Motion::Static { .. }) })
                .collect(),
        })
    }

    /// The resolved scenario in `run.json`'s shape (docs/RECORD.md): `name`, `seed`, `steps`,
    /// `clock`, `rate` (the pace used, `--rate` or `run.rate`, when either is set),
    /// `step_timeout_ms`, `grid`, `estimators`, `fifo` (`trimming`, `window`), `prior`, `network`
    /// (its topology's parameters, `loss` when set), `actions` (as [`action_json`] with `at`),
    /// `record.pdf_steps`, `agents` (`id`, `sensor`, `estimators`, `motion`) and `targets` (`id`,
    /// `motion`, `model`). The run adds `version` and each agent's `pid`.
    pub fn record_json(&self) -> Value {
        let estimators: Vec<&str> = self.estimators.iter().map(EstimatorKind::name).collect();
        let agents: Vec<Value> = self
            .robots
            .iter()
            .enumerate()
            .map(|(id, r)| {
                let mut motion = json!(r.motion);
                if r.planned {
                    motion["kind"] = "planned".into();
                }
                let mut agent = json!({
                    "id": id,
                    "sensor": sensor_json(&r.sensor),
                    "estimators": estimators,
                    "motion": motion,
                });
                if let Some(Some(p)) = self.supervision.programs.get(id) {
                    agent["program"] = json!({ "path": p.path.display().to_string(), "args": p.args });
                }
                agent
            })
            .collect();
        let targets: Vec<Value> = self
            .targets
            .iter()
            .enumerate()
            .map(|(id, t)| {
                let mut motion = json!(t.motion);
                if let Some(noise) = t.noise {
                    motion["noise"] = json!(noise);
                }
                json!({ "id": id, "motion": motion, "model": model_json(&t.model) })
            })
            .collect();
        let actions: Vec<Value> = self
            .actions
            .iter()
            .map(|a| {
                let mut v = action_json(&a.action);
                v["at"] = a.at.into();
                v
            })
            .collect();
        let mut v = json!({
            "name": self.name,
            "seed": self.seed,
            "steps": self.steps,
            "clock": clock_name(self.clock),
            "step_timeout_ms": self.step_timeout_ms,
            "grid": grid_json(&self.grid),
            "estimators": estimators,
            "fifo": { "trimming": self.fifo.trimming, "window": self.fifo.window },
            "cbdf": { "rounds": self.cbdf_rounds },
            "prior": prior_json(&self.prior),
            "network": self.network,
            "actions": actions,
            "record": { "pdf_steps": self.pdf_steps },
            "supervision": supervision_json(&self.supervision.restart),
            "agents": agents,
            "targets": targets,
        });
        if let Some(rate) = self.rate {
            v["rate"] = rate.into();
        }
        if let Some(p) = &self.planning {
            v["planning"] = planning_json(p);
        }
        if !self.obstacles.is_empty() {
            v["obstacles"] = self.obstacles.iter().enumerate().map(|(id, o)| obstacle_json(id, o)).collect();
        }
        v
    }
}

fn supervision_json(policy: &crate::supervise::RestartPolicy) -> Value {
    match policy {
        crate::supervise::RestartPolicy::Never => json!({ "restart": "never" }),
        crate::supervise::RestartPolicy::OnFailure { limit } => {
            json!({ "restart": "on-failure", "max_restarts": limit })
        }
    }
}

impl Serialize for Scenario {
    /// The same shape as [`Scenario::record_json`].
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.record_json().serialize(s)
    }
}

/// An action as in configs and `events.jsonl`: `{"do": "link-down",
/// "link": [1, 2], "oneway": false}`, `{"do": "isolate", "agent": 3}`,
/// `{"do": "partition", "groups": [[0, 1], [2]]}`, `{"do": "loss", "p": 0.3,
/// "link": null, "oneway": false}`, `{"do": "heal"}`, ...
pub fn action_json(action: &Action) -> Value {
    let mut v = json!({ "do": action.name() });
    match action {
        Action::LinkDown { a, b, oneway } | Action::LinkUp { a, b, oneway } => {
            v["link"] = json!([a, b]);
            v["oneway"] = (*oneway).into();
        }
        Action::Isolate { agent } | Action::Kill { agent } | Action::Restart { agent } => {
            v["agent"] = (*agent).into();
        }
        Action::Partition { groups } => v["groups"] = json!(groups),
        Action::Loss { p, link, oneway } => {
            v["p"] = (*p).into();
            v["link"] = link.map_or(Value::Null, |(a, b)| json!([a, b]));
            v["oneway"] = (*oneway).into();
        }
        Action::Heal | Action::Pause | Action::Resume | Action::Status => {}
    }
    v
}

/// `[planning]` as resolved, every default filled in.
pub fn planning_json(p: &Planning) -> Value {
    let l = p.limits;
    let mut v = json!({
        "planner": p.planner.name(),
        "model": p.model.name(),
        "dt": p.dt,
        "speed": [l.v_min, l.v_max],
        "accel": [l.a_min, l.a_max],
        "omega_max": l.omega_max,
        "horizon": p.planner.horizon(),
        "sqp": { "max_iterations": p.sqp.max_iterations, "tolerance": p.sqp.tolerance, "time_limit_ms": p.sqp.time_limit_ms },
    });
    match p.planner {
        PlannerSpec::Tracking(t) => {
            v["w1"] = t.w1.into();
            v["w2"] = t.w2.into();
            v["alpha1"] = t.alpha1.into();
            v["alpha2"] = t.alpha2.into();
            let k = t.kalman;
            v["kalman"] = json!({ "a": k.a, "bu": [k.bu.x, k.bu.y], "q": k.q, "mean": [k.mean.x, k.mean.y], "cov": k.cov });
        }
        PlannerSpec::Search(s) => {
            v["w1"] = s.w1.into();
            v["w2"] = s.w2.into();
            v["w3"] = s.w3.into();
            v["pnd_threshold"] = s.pnd_threshold.into();
            v["safe_distance"] = s.safe_distance.into();
            v["stop_cov_norm"] = s.stop_cov_norm.into();
            v["estimator"] = s.estimator.name().into();
            v["components"] = match s.components {
                protocol::planning::Components::Fixed(n) => n.into(),
                protocol::planning::Components::Auto { max } => json!({ "auto": { "max": max } }),
            };
        }
        PlannerSpec::Follow(f) => crate::world::people::follow_json(&f, &mut v),
    }
    v
}

/// An obstacle in `run.json`: `{"id", "shape", "radius" | "size", "motion"}`.
pub fn obstacle_json(id: usize, o: &Obstacle) -> Value {
    let mut v = json!({ "id": id, "motion": o.motion });
    match o.shape {
        ObstacleShape::Circle { radius } => {
            v["shape"] = "circle".into();
            v["radius"] = radius.into();
        }
        ObstacleShape::Rectangle { width, height } => {
            v["shape"] = "rectangle".into();
            v["size"] = json!([width, height]);
        }
    }
    v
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
    fn action_json_shapes() {
        assert_eq!(
            action_json(&Action::LinkDown { a: 1, b: 2, oneway: true }),
            json!({"do": "link-down", "link": [1, 2], "oneway": true})
        );
        assert_eq!(action_json(&Action::Kill { agent: 3 }), json!({"do": "kill", "agent": 3}));
        assert_eq!(
            action_json(&Action::Partition { groups: vec![vec![0, 1], vec![2]] }),
            json!({"do": "partition", "groups": [[0, 1], [2]]})
        );
        assert_eq!(
            action_json(&Action::Loss { p: 0.5, link: None, oneway: false }),
            json!({"do": "loss", "p": 0.5, "link": null, "oneway": false})
        );
        assert_eq!(action_json(&Action::Heal), json!({"do": "heal"}));
        assert_eq!(clock_name(ClockMode::Realtime), "realtime");
    }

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
