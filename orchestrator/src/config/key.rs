//! Key paths into the config (`robots[2].sensor.sigma`) and the problems
//! reported at them, with the line a key sits on.

use std::fmt;

use toml::de::{DeTable, DeValue};

#[derive(Debug, Clone, PartialEq, Eq)]
enum Seg {
    Field(String),
    Index(usize),
}

/// A path from the top of the file to one value.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct Key(Vec<Seg>);

impl Key {
    /// The whole file.
    pub(crate) fn root() -> Self {
        Self::default()
    }

    /// `self.name`.
    pub(crate) fn field(&self, name: &str) -> Self {
        let mut k = self.clone();
        k.0.push(Seg::Field(name.to_owned()));
        k
    }

    /// `self[i]`.
    pub(crate) fn index(&self, i: usize) -> Self {
        let mut k = self.clone();
        k.0.push(Seg::Index(i));
        k
    }

    /// A problem at this key.
    pub(crate) fn problem(&self, reason: impl Into<String>) -> Problem {
        Problem { key: self.clone(), reason: reason.into() }
    }

    /// The 1-based line of the deepest part of this key that is written in
    /// `text` (a key that a kind requires but the file lacks points at its
    /// table). `None` if not even the first part is there, or the text
    /// does not parse.
    pub(crate) fn line_in(&self, text: &str) -> Option<usize> {
        let root = DeValue::Table(DeTable::parse(text).ok()?.into_inner());
        let mut value = &root;
        let mut found = None;
        for seg in &self.0 {
            let next = match seg {
                Seg::Field(name) => value.get(name.as_str()),
                Seg::Index(i) => value.get(*i),
            };
            let Some(next) = next else { break };
            found = Some(next.span().start);
            value = next.get_ref();
        }
        found.map(|offset| line_of(text, offset))
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Field(name) if i == 0 => write!(f, "{name}")?,
                Seg::Field(name) => write!(f, ".{name}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A value that is well-formed but impossible, at `key`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Problem {
    pub(crate) key: Key,
    pub(crate) reason: String,
}

/// The 1-based line of a byte offset.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_joins_fields_and_indices() {
        let k = Key::root().field("robots").index(2).field("sensor").field("sigma");
        assert_eq!(k.to_string(), "robots[2].sensor.sigma");
        assert_eq!(
            Key::root().field("network").field("links").index(1).index(0).to_string(),
            "network.links[1][0]"
        );
        assert_eq!(Key::root().to_string(), "");
    }

    #[test]
    fn finds_lines_of_keys() {
        let text = "name = \"x\"\n[run]\nsteps = 3\n\n[[robots]]\nsensor = { kind = \"range\" }\n\
                    [[robots]]\n[robots.sensor]\nkind = \"bearing\"\nsigma = -1\n";
        let k = |s: &[&str]| {
            let mut k = Key::root();
            for p in s {
                k = match p.parse::<usize>() {
                    Ok(i) => k.index(i),
                    Err(_) => k.field(p),
                };
            }
            k
        };
        assert_eq!(k(&["run", "steps"]).line_in(text), Some(3));
        assert_eq!(k(&["robots", "1", "sensor", "sigma"]).line_in(text), Some(10));
        // A missing key points at its table.
        assert_eq!(k(&["robots", "0", "sensor", "sigma"]).line_in(text), Some(6));
        assert_eq!(k(&["field"]).line_in(text), None);
    }
}
