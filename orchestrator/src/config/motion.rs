//! `motion` of robots and targets, a target's filter `model`, and the
//! check that a path stays inside the field.

use protocol::model::TargetModel;
use protocol::{GridSpec, Step, Vec2};

use super::check::{self, Checked};
use super::key::Key;
use super::raw::{RawModel, RawMotion};
use crate::world::{wrap_angle, Motion};

const KINDS: [&str; 4] = ["static", "linear", "circle", "sinusoid"];

/// The filters' default motion noise for a target on a straight line, metres
/// per step: enough to absorb a grid cell's worth of quantisation.
pub const DEFAULT_LINEAR_SIGMA: f64 = 0.5;

/// Whose path it is: only a static robot has a heading to set (moving
/// ones face where they go; targets have none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    Robot,
    Target,
}

pub(crate) fn motion(key: &Key, raw: &RawMotion, role: Role) -> Checked<Motion> {
    let kind = raw.kind.as_str();
    let what = "motion kind";
    let takes: &[&str] = match (kind, role) {
        ("static", Role::Robot) => &["at", "heading"],
        ("static", Role::Target) => &["at"],
        ("linear", _) => &["start", "velocity"],
        ("circle", _) => &["center", "radius", "period", "phase"],
        ("sinusoid", _) => &["start", "velocity", "amplitude", "period", "phase"],
        _ => return Err(check::unknown(&key.field("kind"), "motion kind", kind, &KINDS)),
    };
    check::only(
        key,
        what,
        kind,
        &[
            ("at", raw.at.is_some()),
            ("heading", raw.heading.is_some()),
            ("start", raw.start.is_some()),
            ("velocity", raw.velocity.is_some()),
            ("center", raw.center.is_some()),
            ("radius", raw.radius.is_some()),
            ("period", raw.period.is_some()),
            ("phase", raw.phase.is_some()),
            ("amplitude", raw.amplitude.is_some()),
        ],
        takes,
    )?;
    let k = |name: &str| key.field(name);
    let point = |name: &str, v: Option<[f64; 2]>| -> Checked<Vec2> {
        check::point(&k(name), check::need(key, name, what, kind, v)?)
    };
    let phase = || raw.phase.map_or(Ok(0.0), |p| check::finite(&k("phase"), p));
    let period =
        || check::positive(&k("period"), check::need(key, "period", what, kind, raw.period)?);
    Ok(match kind {
        "static" => Motion::Static {
            at: point("at", raw.at)?,
            heading: wrap_angle(raw.heading.map_or(Ok(0.0), |h| check::finite(&k("heading"), h))?),
        },
        "linear" => Motion::Linear {
            start: point("start", raw.start)?,
            velocity: point("velocity", raw.velocity)?,
        },
        "circle" => Motion::Circle {
            center: point("center", raw.center)?,
            radius: check::positive(
                &k("radius"),
                check::need(key, "radius", what, kind, raw.radius)?,
            )?,
            period: period()?,
            phase: phase()?,
        },
        _ => {
            let start = point("start", raw.start)?;
            let velocity = point("velocity", raw.velocity)?;
            if velocity == Vec2::default() {
                return Err(k("velocity")
                    .problem("must be non-zero for a sinusoid (it swings across its velocity)"));
            }
            let amplitude = check::need(key, "amplitude", what, kind, raw.amplitude)?;
            Motion::Sinusoid {
                start,
                velocity,
                amplitude: check::non_negative(&k("amplitude"), amplitude)?,
                period: period()?,
                phase: phase()?,
            }
        }
    })
}

/// The target's filter model: as written, or the default for its path.
pub(crate) fn model(
    key: &Key,
    raw: Option<&RawModel>,
    path: &Motion,
    steps: Step,
) -> Checked<TargetModel> {
    if let Some(raw) = raw {
        return Ok(TargetModel {
            drift: check::point(&key.field("drift"), raw.drift)?,
            sigma: check::non_negative(&key.field("sigma"), raw.sigma)?,
        });
    }
    Ok(match *path {
        Motion::Static { .. } => TargetModel::STATIC,
        Motion::Linear { velocity, .. } => {
            TargetModel { drift: velocity, sigma: DEFAULT_LINEAR_SIGMA }
        }
        // Curved paths have no constant drift; a random walk as wide as the
        // fastest step covers them.
        Motion::Circle { .. } | Motion::Sinusoid { .. } => {
            TargetModel { drift: Vec2::default(), sigma: path.max_step_length(steps) }
        }
    })
}

/// The path is inside the field (edges included) at every step `1..=steps`.
pub(crate) fn inside(key: &Key, path: &Motion, steps: Step, g: &GridSpec) -> Checked<()> {
    for step in 1..=steps {
        let p = path.position_at(step);
        let inside = p.x >= g.x_min && p.x <= g.x_max && p.y >= g.y_min && p.y <= g.y_max;
        if !inside {
            return Err(key.problem(format!(
                "leaves the field at step {step}: at ({}, {}), the field is x in [{}, {}], y in [{}, {}]",
                p.x, p.y, g.x_min, g.x_max, g.y_min, g.y_max
            )));
        }
    }
    Ok(())
}
