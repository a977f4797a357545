//! `aggregate.csv`: the trials' `estimates.csv` read back and summed up per
//! step, estimator and target (the columns and their meaning are in the
//! module doc of [`crate::trials`]). It is computed from the files, not from
//! the runs in memory, so it can be checked against the records alone.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::summary::TrialEntry;
use super::{io_at, mean_sd, TrialError};

/// The header of `aggregate.csv`.
pub const AGGREGATE_HEADER: &str = "step,estimator,target,trials,samples,error_mean,error_sd_trials,error_sd_pooled,entropy_mean,entropy_sd_trials,entropy_sd_pooled";

/// A row's place: step, estimator (by its rank in the order rows are
/// written) and target.
type Key = (u32, usize, u32);

/// One agent's (error, entropy) at one key.
type Sample = (f64, f64);

/// Writes `out/aggregate.csv` from the `estimates.csv` of every trial in
/// `trials` (folders relative to `out`). `estimators` gives the order of
/// the rows at each step; an estimator the records hold but that list does
/// not is written after them, in the order first met.
pub fn write_aggregate_csv(
    out: &Path,
    trials: &[TrialEntry],
    estimators: &[String],
) -> Result<(), TrialError> {
    let mut names = estimators.to_vec();
    // Per key, the samples of each trial that has any, in trial order.
    let mut all: BTreeMap<Key, Vec<Vec<Sample>>> = BTreeMap::new();
    for t in trials {
        let path = out.join(&t.dir).join("estimates.csv");
        let text = std::fs::read_to_string(&path).map_err(io_at(&path))?;
        for (key, samples) in read_estimates(&text, &path, &mut names)? {
            all.entry(key).or_default().push(samples);
        }
    }
    let mut csv = String::with_capacity(64 * (all.len() + 1));
    csv.push_str(AGGREGATE_HEADER);
    csv.push('\n');
    for ((step, rank, target), per_trial) in &all {
        let error = Columns::of(per_trial, |s| s.0);
        let entropy = Columns::of(per_trial, |s| s.1);
        let _ = writeln!(
            csv,
            "{step},{},{target},{},{},{error},{entropy}",
            names[*rank],
            per_trial.len(),
            per_trial.iter().map(Vec::len).sum::<usize>(),
        );
    }
    let path = out.join("aggregate.csv");
    std::fs::write(&path, csv).map_err(io_at(&path))
}

/// `mean,sd_trials,sd_pooled` of one quantity at one key.
struct Columns {
    mean: f64,
    sd_trials: Option<f64>,
    sd_pooled: Option<f64>,
}

impl Columns {
    fn of(per_trial: &[Vec<Sample>], value: fn(&Sample) -> f64) -> Self {
        let trial_means: Vec<f64> =
            per_trial.iter().map(|s| mean_sd(&s.iter().map(value).collect::<Vec<_>>()).0).collect();
        let pooled: Vec<f64> = per_trial.iter().flatten().map(value).collect();
        let (mean, sd_trials) = mean_sd(&trial_means);
        Self { mean, sd_trials, sd_pooled: mean_sd(&pooled).1 }
    }
}

impl std::fmt::Display for Columns {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        write!(f, "{},{},{}", self.mean, opt(self.sd_trials), opt(self.sd_pooled))
    }
}

/// One trial's `estimates.csv`: its samples by key, agents in file order.
/// Columns are found by name (RECORD.md lets writers add columns).
fn read_estimates(
    text: &str,
    path: &Path,
    names: &mut Vec<String>,
) -> Result<BTreeMap<Key, Vec<Sample>>, TrialError> {
    let bad = |line: usize, reason: String| TrialError::Csv { path: path.to_owned(), line, reason };
    let mut lines = text.lines();
    let header: Vec<&str> =
        lines.next().ok_or_else(|| bad(1, "empty file, no header".into()))?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| bad(1, format!("the header has no column `{name}`")))
    };
    let (c_step, c_est, c_target) = (col("step")?, col("estimator")?, col("target")?);
    let (c_error, c_entropy) = (col("error")?, col("entropy")?);
    let mut samples: BTreeMap<Key, Vec<Sample>> = BTreeMap::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
        let n = i + 2;
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != header.len() {
            return Err(bad(
                n,
                format!("{} fields, the header has {}", fields.len(), header.len()),
            ));
        }
        let number = |c: usize| -> Result<f64, TrialError> {
            fields[c]
                .parse()
                .map_err(|_| bad(n, format!("{}: not a number: {:?}", header[c], fields[c])))
        };
        let int = |c: usize| -> Result<u32, TrialError> {
            fields[c].parse().map_err(|_| {
                bad(n, format!("{}: not a non-negative integer: {:?}", header[c], fields[c]))
            })
        };
        let estimator = fields[c_est];
        let rank = match names.iter().position(|e| e == estimator) {
            Some(r) => r,
            None => {
                names.push(estimator.to_owned());
                names.len() - 1
            }
        };
        let key = (int(c_step)?, rank, int(c_target)?);
        samples.entry(key).or_default().push((number(c_error)?, number(c_entropy)?));
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "step,agent,estimator,target,entropy,error,extra";

    fn trial_dir(out: &Path, name: &str, rows: &[&str]) -> TrialEntry {
        let dir = out.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        let text =
            std::iter::once(HEADER).chain(rows.iter().copied()).collect::<Vec<_>>().join("\n");
        std::fs::write(dir.join("estimates.csv"), text + "\n").unwrap();
        TrialEntry { trial: 0, dir: name.to_owned(), seed: 0 }
    }

    #[test]
    fn sums_up_over_agents_then_trials() {
        let out = std::env::temp_dir().join(format!("trials-aggregate-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let a = trial_dir(
            &out,
            "trial-000",
            &["1,0,lifo,0,2,1,x", "1,1,lifo,0,4,3,x", "1,-1,cf,0,1,0.5,x"],
        );
        let b = trial_dir(
            &out,
            "trial-001",
            &["1,0,lifo,0,6,5,x", "1,-1,cf,0,3,1.5,x", "2,0,lifo,0,1,1,x"],
        );
        write_aggregate_csv(&out, &[a, b], &["lifo".into(), "cf".into()]).unwrap();
        let text = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], AGGREGATE_HEADER);
        // lifo step 1: trial means 2 and 5 (error), 3 and 6 (entropy);
        // pooled 1, 3, 5 (sd 2) and 2, 4, 6 (sd 2).
        let sd_trials = (4.5f64).sqrt();
        assert_eq!(lines[1], format!("1,lifo,0,2,3,3.5,{sd_trials},2,4.5,{sd_trials},2"));
        // cf: one sample per trial, 0.5 and 1.5.
        let sd = 0.5f64.sqrt();
        assert_eq!(lines[2], format!("1,cf,0,2,2,1,{sd},{sd},2,{},{}", 2f64.sqrt(), 2f64.sqrt()));
        // Step 2 has one trial, one sample: no spread.
        assert_eq!(lines[3], "2,lifo,0,1,1,1,,,1,,");
        assert_eq!(lines.len(), 4);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_broken_row_names_its_file_and_line() {
        let mut names = Vec::new();
        let text = format!("{HEADER}\n1,0,lifo,0,2,1,x\n1,0,lifo,0,oops,1,x\n");
        let e = read_estimates(&text, Path::new("t/estimates.csv"), &mut names).unwrap_err();
        assert_eq!(e.to_string(), "t/estimates.csv:3: entropy: not a number: \"oops\"");
        let e = read_estimates("step,agent\n", Path::new("e.csv"), &mut names).unwrap_err();
        assert!(e.to_string().contains("no column `estimator`"), "{e}");
    }
}
