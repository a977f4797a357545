//! What the run loop hands on when a step is over, and to whom. The loop
//! owns the world, the links and who is alive; everything that only looks
//! at a finished step (the record's rows, the score, the planning record,
//! the progress bar) is an [`Observer`], called in a fixed order so that
//! the record is the same for the same seed.

use std::collections::BTreeMap;

use indicatif::ProgressBar;
use protocol::agent_to_orchestrator::{Estimate, Report};
use protocol::planning::PlanReport;
use protocol::{AgentId, GridSpec, Step};
use record::planning::{PlanRecord, PlanRow};
use record::{EstimateRow, Record, RecordError, CF, CF_AGENT};
use serde_json::json;

use crate::links::LinkSet;
use crate::score::planning::Observed;
use crate::score::Scoreboard;
use crate::world::WorldState;

/// One finished step, as every observer sees it.
pub struct StepView<'a> {
    pub k: Step,
    /// The truth the step was sensed in (robots before this step's moves).
    pub state: &'a WorldState,
    /// The links that were up during the step.
    pub links: &'a LinkSet,
    /// The reports that came in time, by agent.
    pub reports: &'a BTreeMap<AgentId, Report>,
    /// The centralised filter's estimates of the step.
    pub baseline: &'a [Estimate],
    /// What each planned robot chose, as the loop checked it.
    pub planned: &'a [Planned<'a>],
    /// A task run as the live page draws it (only under `--live`).
    pub tasks: Option<&'a serde_json::Value>,
}

/// A planned robot's step, checked against the truth by the loop.
pub struct Planned<'a> {
    pub agent: AgentId,
    pub plan: &'a PlanReport,
    /// Whether its sensor detected target 0 this step.
    pub detected: bool,
    /// Distance to the nearest obstacle's boundary (negative: inside).
    pub clearance: Option<f64>,
    /// Error of the estimate the planner used.
    pub error: Option<f64>,
    /// The speed the robot has during this step (its previous plan's).
    pub speed_now: f64,
}

/// An agent whose process ended while it counted as lost.
#[derive(Debug, Clone, Copy)]
pub struct Loss {
    pub agent: AgentId,
    pub step: Step,
    pub code: Option<i32>,
    pub signal: Option<i32>,
}

/// Something that looks at every finished step. `record` is the run's
/// record, for observers that write rows or events.
pub trait Observer {
    fn step(&mut self, view: &StepView<'_>, record: &mut Record) -> Result<(), RecordError>;
    /// An agent was lost (died, or did not finish).
    fn lost(&mut self, _loss: &Loss) {}
}

/// The rows of the record's core files: truth, robots, topology,
/// measurements, estimates (CF first), PDFs, and rejected messages.
pub struct RecordRows {
    pub grid: GridSpec,
    /// Each robot's sensor kind, by agent id, beside its readings.
    pub sensors: Vec<record::measurements::SensorKind>,
    /// `record.pdf_steps`, sorted: the agents' PDFs of other steps (asked
    /// for by `--live`) are not recorded.
    pub pdf_steps: Vec<Step>,
}

impl Observer for RecordRows {
    fn step(&mut self, v: &StepView<'_>, record: &mut Record) -> Result<(), RecordError> {
        let k = v.k;
        for (t, p) in v.state.targets.iter().enumerate() {
            record.truth(k, t, *p)?;
        }
        for (i, p) in v.state.robots.iter().enumerate() {
            record.robot(k, i, *p)?;
        }
        for (from, to) in v.links.edges() {
            record.link(k, from, to)?;
        }
        let truth = |e: &Estimate| v.state.targets[usize::from(e.target)];
        for e in v.baseline {
            record.estimate(&EstimateRow::new(k, CF_AGENT, CF, e, truth(e)))?;
            if let Some(pdf) = &e.pdf {
                record.pdf(CF, CF_AGENT, e.target, k, &self.grid, pdf)?;
            }
        }
        for (agent, report) in v.reports {
            let sensor = self.sensors.get(usize::from(*agent)).copied().unwrap_or_default();
            for r in &report.readings {
                record.measurement(k, *agent, r.target, &r.reading, sensor)?;
            }
            for e in &report.estimates {
                let name = e.estimator.name();
                record.estimate(&EstimateRow::new(k, i64::from(*agent), name, e, truth(e)))?;
                if let Some(pdf) = e.pdf.as_ref().filter(|_| self.pdf_steps.binary_search(&k).is_ok()) {
                    record.pdf(name, i64::from(*agent), e.target, k, &self.grid, pdf)?;
                }
            }
            let inbox = report.inbox;
            if inbox.never_came > 0 {
                record.event(k, "messages_never_came", json!({ "agent": agent, "never_came": inbox.never_came }))?;
            }
            if inbox.rejected() > 0 {
                record.event(k, "messages_rejected", json!({
                    "agent": agent,
                    "undecodable": inbox.undecodable,
                    "foreign_swarm": inbox.foreign_swarm,
                    "wrong_sender": inbox.wrong_sender,
                    "wrong_step": inbox.wrong_step,
                    "invalid": inbox.invalid,
                }))?;
            }
        }
        Ok(())
    }
}

/// `obstacles.csv`, `plans.csv` and `plan_paths.csv`, for scenarios with
/// planned robots or obstacles.
pub struct PlanRows {
    pub file: PlanRecord,
    /// The planner's name, when robots plan.
    pub planner: Option<&'static str>,
}

impl Observer for PlanRows {
    fn step(&mut self, v: &StepView<'_>, _record: &mut Record) -> Result<(), RecordError> {
        for (o, p) in v.state.obstacles.iter().enumerate() {
            self.file.obstacle(v.k, o, *p)?;
        }
        if let Some(planner) = self.planner {
            for p in v.planned {
                let row = PlanRow { step: v.k, agent: p.agent, planner, plan: p.plan, clearance: p.clearance, detected: p.detected };
                self.file.plan(&row)?;
            }
        }
        self.file.flush()
    }
}

impl Observer for Scoreboard {
    fn step(&mut self, v: &StepView<'_>, _record: &mut Record) -> Result<(), RecordError> {
        self.cf(v.k, v.baseline, v.state);
        Scoreboard::step(self, v.k, v.reports, v.state, v.links);
        for p in v.planned {
            let observed = Observed { step: v.k, plan: p.plan, detected: p.detected, clearance: p.clearance, error: p.error };
            self.plans.observe(p.agent, &observed);
        }
        Ok(())
    }

    fn lost(&mut self, l: &Loss) {
        Scoreboard::lost(self, l.agent, l.step, l.code, l.signal);
    }
}

/// The progress bar moves once per step.
pub struct Progress(pub ProgressBar);

impl Observer for Progress {
    fn step(&mut self, _v: &StepView<'_>, _record: &mut Record) -> Result<(), RecordError> {
        self.0.inc(1);
        Ok(())
    }
}
