//! Checks a [`SensorSpec`] before any filter uses it, so that a bad config
//! fails loudly at start-up instead of as NaN in a PDF hours later.

use protocol::sensor::{SensorModel, SensorSpec};

use super::gaussian::Cov2;

/// Why a sensor spec cannot be used. Comparisons are written so that NaN
/// fails them.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A noise standard deviation is not a positive finite number.
    #[error("sensor noise sigma {0} must be positive and finite")]
    Sigma(f64),
    /// A covariance matrix is not symmetric positive definite.
    #[error("sensor covariance {0:?} is not symmetric positive definite")]
    Covariance([f64; 4]),
    /// The binary sensor's peak detection probability is outside [0, 1].
    #[error("binary sensor peak {0} outside [0, 1]")]
    Peak(f64),
    /// `p_detect` outside [0, 1].
    #[error("detection probability {0} outside [0, 1]")]
    PDetect(f64),
    /// `max_range` not a positive number.
    #[error("max_range {0} must be positive")]
    MaxRange(f64),
    /// `fov` not a positive number.
    #[error("fov {0} must be positive")]
    Fov(f64),
}

fn unit_interval(p: f64) -> bool {
    (0.0..=1.0).contains(&p)
}

/// False for NaN, as every check here must be.
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Accepts a spec whose models [`observe`](super::observe) and
/// [`likelihood`](super::likelihood) can evaluate without producing NaN.
pub fn validate(spec: &SensorSpec) -> Result<(), SensorError> {
    match spec.model {
        SensorModel::Range { sigma } | SensorModel::Bearing { sigma } => {
            if !(positive(sigma) && sigma.is_finite()) {
                return Err(SensorError::Sigma(sigma));
            }
        }
        SensorModel::RangeBearing { cov } | SensorModel::LinearFov { cov } => {
            Cov2::new(cov).ok_or(SensorError::Covariance(cov))?;
        }
        SensorModel::Binary { det_cov, peak } => {
            Cov2::new(det_cov).ok_or(SensorError::Covariance(det_cov))?;
            if !unit_interval(peak) {
                return Err(SensorError::Peak(peak));
            }
        }
    }
    let d = &spec.domain;
    if !unit_interval(d.p_detect) {
        return Err(SensorError::PDetect(d.p_detect));
    }
    if let Some(r) = d.max_range {
        if !positive(r) {
            return Err(SensorError::MaxRange(r));
        }
    }
    if let Some(f) = d.fov {
        if !positive(f) {
            return Err(SensorError::Fov(f));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::sensor::SensorDomain;

    fn spec(model: SensorModel) -> SensorSpec {
        SensorSpec { model, domain: SensorDomain::default() }
    }

    #[test]
    fn accepts_sane_and_rejects_bad_specs() {
        assert_eq!(validate(&spec(SensorModel::Range { sigma: 0.5 })), Ok(()));
        assert!(validate(&spec(SensorModel::Bearing { sigma: 0.0 })).is_err());
        assert!(validate(&spec(SensorModel::Bearing { sigma: f64::NAN })).is_err());
        assert!(validate(&spec(SensorModel::LinearFov { cov: [1.0, 2.0, 2.0, 1.0] })).is_err());
        assert!(validate(&spec(SensorModel::Binary { det_cov: [1.0, 0.0, 0.0, 1.0], peak: 1.5 }))
            .is_err());
        let mut s = spec(SensorModel::Range { sigma: 1.0 });
        s.domain.p_detect = f64::NAN;
        assert!(validate(&s).is_err());
        s.domain.p_detect = 0.9;
        s.domain.fov = Some(-1.0);
        assert_eq!(validate(&s), Err(SensorError::Fov(-1.0)));
    }
}
