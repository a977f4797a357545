//! `robots[i].sensor`: the noise model and the sensing domain.

use std::f64::consts::TAU;

use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};

use super::check::{self, Checked};
use super::key::Key;
use super::raw::RawSensor;

const KINDS: [&str; 5] = ["range", "bearing", "range_bearing", "linear_fov", "binary"];
/// Domain keys any kind may have.
const DOMAIN: [&str; 3] = ["max_range", "fov", "p_detect"];

pub(crate) fn sensor(key: &Key, raw: &RawSensor) -> Checked<SensorSpec> {
    let kind = raw.kind.as_str();
    let what = "sensor kind";
    let takes: &[&str] = match kind {
        "range" | "bearing" => &["sigma"],
        "range_bearing" | "linear_fov" => &["cov"],
        "binary" => &["det_cov", "peak"],
        _ => return Err(check::unknown(&key.field("kind"), "sensor kind", kind, &KINDS)),
    };
    let takes: Vec<&str> = takes.iter().chain(&DOMAIN).copied().collect();
    check::only(
        key,
        what,
        kind,
        &[
            ("sigma", raw.sigma.is_some()),
            ("cov", raw.cov.is_some()),
            ("det_cov", raw.det_cov.is_some()),
            ("peak", raw.peak.is_some()),
        ],
        &takes,
    )?;
    let need = |name: &str| key.field(name);
    let model = match kind {
        "range" | "bearing" => {
            let sigma = check::need(key, "sigma", what, kind, raw.sigma)?;
            let sigma = check::positive(&need("sigma"), sigma)?;
            if kind == "range" {
                SensorModel::Range { sigma }
            } else {
                SensorModel::Bearing { sigma }
            }
        }
        "range_bearing" | "linear_fov" => {
            let cov = check::need(key, "cov", what, kind, raw.cov)?;
            let cov = check::covariance(&need("cov"), cov)?;
            if kind == "range_bearing" {
                SensorModel::RangeBearing { cov }
            } else {
                SensorModel::LinearFov { cov }
            }
        }
        _ => {
            let det_cov = check::need(key, "det_cov", what, kind, raw.det_cov)?;
            let det_cov = check::covariance(&need("det_cov"), det_cov)?;
            let peak = check::need(key, "peak", what, kind, raw.peak)?;
            let peak = check::in_left_open(&need("peak"), peak, 0.0, 1.0, "(0, 1]")?;
            SensorModel::Binary { det_cov, peak }
        }
    };
    let domain = SensorDomain {
        max_range: raw.max_range.map(|r| check::positive(&need("max_range"), r)).transpose()?,
        fov: raw
            .fov
            .map(|f| check::in_left_open(&need("fov"), f, 0.0, TAU, "(0, 2 pi] (radians)"))
            .transpose()?,
        p_detect: match raw.p_detect {
            None => 1.0,
            Some(p) => check::in_left_open(&need("p_detect"), p, 0.0, 1.0, "(0, 1]")?,
        },
    };
    Ok(SensorSpec { model, domain })
}
