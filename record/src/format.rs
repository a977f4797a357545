//! How the record writes a field: floats in Rust's `{}` (shortest exact
//! form: `0.0000001`, `100`, `-0`), which is what every record so far
//! holds and what RECORD.md promises; the csv crate alone would write
//! ryu's `1e-7` and `100.0`. Flags are `0`/`1`, an absent value is empty.
//! Used as `#[serde(with = "...")]` on the row types' fields.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serializer};

/// An `f64` written with `{}` (parsing it back gives the same bits).
pub mod float {
    use super::*;

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(v)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d)
    }
}

/// An `Option<f64>`: `{}` of the value, or an empty field for `None`.
pub mod opt_float {
    use super::*;

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.collect_str(v),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<f64>::deserialize(d)
    }
}

/// A `bool` written as `1` or `0`; anything else does not read back.
pub mod flag {
    use super::*;

    pub fn serialize<S: Serializer>(v: &bool, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(u8::from(*v))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
        match u8::deserialize(d)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(D::Error::custom(format_args!("{v} is not a flag (0 or 1)"))),
        }
    }
}
