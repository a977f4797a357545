//! `topology.csv`: the directed links up at each step.

use serde::{Deserialize, Serialize};

pub const HEADER: &str = "step,from,to";

/// The link `from -> to` was up during `step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub from: u16,
    pub to: u16,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        crate::csv_file::assert_round_trip(HEADER, &[Row { step: 1, from: 0, to: 1 }, Row { step: 1, from: 1, to: 0 }]);
    }
}
