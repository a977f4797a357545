//! Range checks. Each is written as "the value is in range" so that NaN,
//! which fails every comparison, fails the check.

use protocol::{AgentId, Vec2};

use super::key::{Key, Problem};
use super::raw::RawPoint;

pub(crate) type Checked<T> = Result<T, Problem>;

/// A finite number.
pub(crate) fn finite(key: &Key, v: f64) -> Checked<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(key.problem(format!("must be a finite number, got {v}")))
    }
}

/// A finite number `> 0`.
pub(crate) fn positive(key: &Key, v: f64) -> Checked<f64> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(key.problem(format!("must be a finite number > 0, got {v}")))
    }
}

/// A finite number `>= 0`.
pub(crate) fn non_negative(key: &Key, v: f64) -> Checked<f64> {
    if v >= 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(key.problem(format!("must be a finite number >= 0, got {v}")))
    }
}

/// A number in `(lo, hi]`; `what` names the bounds for the message
/// (e.g. "(0, 2 pi]").
pub(crate) fn in_left_open(key: &Key, v: f64, lo: f64, hi: f64, what: &str) -> Checked<f64> {
    if v > lo && v <= hi {
        Ok(v)
    } else {
        Err(key.problem(format!("must be a number in {what}, got {v}")))
    }
}

/// An integer in `lo..=hi`.
pub(crate) fn int_in(key: &Key, v: i64, lo: i64, hi: i64) -> Checked<i64> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(key.problem(format!("must be an integer from {lo} to {hi}, got {v}")))
    }
}

/// A probability: a number in `[0, 1]`.
pub(crate) fn probability(key: &Key, v: f64) -> Checked<f64> {
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(key.problem(format!("must be a probability, a number in [0, 1], got {v}")))
    }
}

/// The id of one of `n` robots (`1 <= n <= MAX_ROBOTS`, checked with the
/// robots).
pub(crate) fn robot(key: &Key, v: i64, n: usize) -> Checked<AgentId> {
    let last = i64::try_from(n).expect("robot count is capped") - 1;
    if (0..=last).contains(&v) {
        Ok(AgentId::try_from(v).expect("below the robot count, which fits an id"))
    } else {
        Err(key.problem(format!("robot {v} does not exist (robots are 0 to {last})")))
    }
}

/// A link `[a, b]` between two different robots of `n`.
pub(crate) fn link(key: &Key, [a, b]: [i64; 2], n: usize) -> Checked<[AgentId; 2]> {
    let (a, b) = (robot(&key.index(0), a, n)?, robot(&key.index(1), b, n)?);
    if a == b {
        return Err(key.problem(format!("links robot {a} to itself")));
    }
    Ok([a, b])
}

/// A point with finite coordinates.
pub(crate) fn point(key: &Key, p: RawPoint) -> Checked<Vec2> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(Vec2::new(p[0], p[1]))
    } else {
        Err(key.problem(format!("must be [x, y] with finite numbers, got [{}, {}]", p[0], p[1])))
    }
}

/// A symmetric positive-definite 2x2 matrix, row-major `[a, b, c, d]`.
pub(crate) fn covariance(key: &Key, m: [f64; 4]) -> Checked<[f64; 4]> {
    let [a, b, c, d] = m;
    let shown = format!("[{a}, {b}, {c}, {d}]");
    if !m.iter().all(|v| v.is_finite()) {
        return Err(key.problem(format!("must hold finite numbers, got {shown}")));
    }
    if b != c {
        return Err(key.problem(format!("must be symmetric (row-major [a, b, b, d]), got {shown}")));
    }
    // Sylvester: a 2x2 symmetric matrix is positive definite iff its
    // leading minors a and ad - b^2 are positive.
    if a > 0.0 && a * d - b * c > 0.0 {
        Ok(m)
    } else {
        Err(key
            .problem(format!("must be positive definite (a > 0 and a*d - b*c > 0), got {shown}")))
    }
}

/// The keys that a kind does not take must be absent: `present` lists
/// `(key, given)` for the optional keys of a table, `takes` those `kind`
/// uses.
pub(crate) fn only(
    table: &Key,
    what: &str,
    kind: &str,
    present: &[(&str, bool)],
    takes: &[&str],
) -> Checked<()> {
    match present.iter().find(|(name, given)| *given && !takes.contains(name)) {
        None => Ok(()),
        Some((name, _)) => {
            let uses = if takes.is_empty() { "no other keys".to_owned() } else { takes.join(", ") };
            Err(table
                .field(name)
                .problem(format!("is not used by {what} \"{kind}\" (it takes {uses})")))
        }
    }
}

/// A key that `kind` requires.
pub(crate) fn need<T>(table: &Key, name: &str, what: &str, kind: &str, v: Option<T>) -> Checked<T> {
    v.ok_or_else(|| table.field(name).problem(format!("is required for {what} \"{kind}\"")))
}

/// The message for a name that is not one of `known`.
pub(crate) fn unknown(key: &Key, what: &str, got: &str, known: &[&str]) -> Problem {
    key.problem(format!("unknown {what} \"{got}\" (known: {})", known.join(", ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Key {
        Key::root().field("x")
    }

    #[test]
    fn nan_and_infinities_fail_every_range() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(finite(&k(), v).is_err());
            assert!(positive(&k(), v).is_err());
            assert!(non_negative(&k(), v).is_err());
            assert!(point(&k(), [v, 0.0]).is_err());
            assert!(covariance(&k(), [v, 0.0, 0.0, 1.0]).is_err());
        }
        assert!(in_left_open(&k(), f64::NAN, 0.0, 1.0, "(0, 1]").is_err());
        assert!(probability(&k(), f64::NAN).is_err());
    }

    #[test]
    fn robots_and_links() {
        assert_eq!(probability(&k(), 0.0), Ok(0.0));
        assert_eq!(probability(&k(), 1.0), Ok(1.0));
        assert!(probability(&k(), 1.01).is_err());
        assert_eq!(robot(&k(), 2, 3), Ok(2));
        assert_eq!(
            robot(&k(), 3, 3).unwrap_err().reason,
            "robot 3 does not exist (robots are 0 to 2)"
        );
        assert!(robot(&k(), -1, 3).is_err());
        assert_eq!(link(&k(), [0, 2], 3), Ok([0, 2]));
        assert_eq!(link(&k(), [0, 5], 3).unwrap_err().key.to_string(), "x[1]");
        assert_eq!(link(&k(), [1, 1], 3).unwrap_err().key.to_string(), "x");
    }

    #[test]
    fn ranges() {
        assert!(positive(&k(), 0.0).is_err());
        assert_eq!(positive(&k(), 1e-9), Ok(1e-9));
        assert_eq!(non_negative(&k(), 0.0), Ok(0.0));
        assert!(in_left_open(&k(), 0.0, 0.0, 1.0, "(0, 1]").is_err());
        assert_eq!(in_left_open(&k(), 1.0, 0.0, 1.0, "(0, 1]"), Ok(1.0));
        assert_eq!(int_in(&k(), 5, 1, 5), Ok(5));
        assert!(int_in(&k(), 0, 1, 5).is_err());
        assert_eq!(positive(&k(), -1.0).unwrap_err().reason, "must be a finite number > 0, got -1");
    }

    #[test]
    fn covariances() {
        assert!(covariance(&k(), [2.0, 0.5, 0.5, 1.0]).is_ok());
        assert!(covariance(&k(), [1.0, 0.5, 0.4, 1.0]).unwrap_err().reason.contains("symmetric"));
        assert!(covariance(&k(), [1.0, 2.0, 2.0, 1.0]).unwrap_err().reason.contains("definite"));
        assert!(covariance(&k(), [-1.0, 0.0, 0.0, -1.0]).is_err());
        assert!(covariance(&k(), [0.0, 0.0, 0.0, 1.0]).is_err());
    }

    #[test]
    fn only_names_the_stray_key() {
        let t = Key::root().field("sensor");
        let p = only(&t, "sensor kind", "bearing", &[("sigma", true), ("cov", true)], &["sigma"])
            .unwrap_err();
        assert_eq!(p.key.to_string(), "sensor.cov");
        assert!(p.reason.contains("\"bearing\""), "{}", p.reason);
    }
}
