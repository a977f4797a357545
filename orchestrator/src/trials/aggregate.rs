//! `aggregate.csv`: the trials' `estimates.csv` read back and summed up per
//! step, estimator and target (the columns and their meaning are in the
//! module doc of [`crate::trials`]). It is computed from the files, not from
//! the runs in memory, so it can be checked against the records alone.

use std::collections::BTreeMap;
use std::path::Path;

use record::{aggregate, estimates, RecordDir};

use super::summary::TrialEntry;
use super::{io_at, mean_sd, TrialError};

/// The header of `aggregate.csv`.
pub const AGGREGATE_HEADER: &str = aggregate::HEADER;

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
        let rows = RecordDir::new(out.join(&t.dir)).estimates()?;
        for (key, samples) in samples(&rows, &mut names) {
            all.entry(key).or_default().push(samples);
        }
    }
    let rows: Vec<aggregate::Row> = all
        .iter()
        .map(|((step, rank, target), per_trial)| {
            let error = Columns::of(per_trial, |s| s.0);
            let entropy = Columns::of(per_trial, |s| s.1);
            aggregate::Row {
                step: *step,
                estimator: names[*rank].clone(),
                target: *target,
                trials: per_trial.len(),
                samples: per_trial.iter().map(Vec::len).sum(),
                error_mean: error.mean,
                error_sd_trials: error.sd_trials,
                error_sd_pooled: error.sd_pooled,
                entropy_mean: entropy.mean,
                entropy_sd_trials: entropy.sd_trials,
                entropy_sd_pooled: entropy.sd_pooled,
            }
        })
        .collect();
    let path = out.join("aggregate.csv");
    let bytes = record::csv_file::to_bytes(AGGREGATE_HEADER, &rows).map_err(|e| TrialError::Io { path: path.clone(), source: e.into() })?;
    record::folder::write_new(&path, &bytes).map_err(io_at(&path))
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

/// One trial's estimates: its samples by key, agents in file order.
fn samples(rows: &[estimates::Row], names: &mut Vec<String>) -> BTreeMap<Key, Vec<Sample>> {
    let mut samples: BTreeMap<Key, Vec<Sample>> = BTreeMap::new();
    for r in rows {
        let rank = match names.iter().position(|e| *e == r.estimator) {
            Some(rank) => rank,
            None => {
                names.push(r.estimator.clone());
                names.len() - 1
            }
        };
        samples.entry((r.step, rank, u32::from(r.target))).or_default().push((r.error, r.entropy));
    }
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial_dir(out: &Path, name: &str, rows: &[(u32, i64, &str, f64, f64)]) -> TrialEntry {
        let dir = out.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        let rows: Vec<estimates::Row> = rows
            .iter()
            .map(|&(step, agent, estimator, entropy, error)| estimates::Row {
                step,
                agent,
                estimator: estimator.into(),
                entropy,
                error,
                ..Default::default()
            })
            .collect();
        std::fs::write(dir.join("estimates.csv"), record::csv_file::to_bytes(estimates::HEADER, &rows).unwrap()).unwrap();
        TrialEntry { trial: 0, dir: name.to_owned(), seed: 0 }
    }

    #[test]
    fn sums_up_over_agents_then_trials() {
        let out = std::env::temp_dir().join(format!("trials-aggregate-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let a = trial_dir(&out, "trial-000", &[(1, 0, "lifo", 2.0, 1.0), (1, 1, "lifo", 4.0, 3.0), (1, -1, "cf", 1.0, 0.5)]);
        let b = trial_dir(&out, "trial-001", &[(1, 0, "lifo", 6.0, 5.0), (1, -1, "cf", 3.0, 1.5), (2, 0, "lifo", 1.0, 1.0)]);
        write_aggregate_csv(&out, &[a, b], &["lifo".into(), "cf".into()]).unwrap();
        let text = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
        let back: Vec<aggregate::Row> = RecordDir::new(&out).csv("aggregate.csv").unwrap();
        let _ = std::fs::remove_dir_all(&out);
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
        assert_eq!((back.len(), back[2].error_sd_trials, back[1].estimator.as_str()), (3, None, "cf"));
    }

    #[test]
    fn a_broken_row_names_its_file_and_line() {
        let out = std::env::temp_dir().join(format!("trials-aggregate-bad-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let t = trial_dir(&out, "trial-000", &[(1, 0, "lifo", 2.0, 1.0), (1, 1, "lifo", 4.0, 3.0)]);
        let path = out.join("trial-000/estimates.csv");
        let text = std::fs::read_to_string(&path).unwrap().replacen(",lifo,0,0,0,0,0,4,", ",lifo,0,0,0,0,0,oops,", 1);
        std::fs::write(&path, text).unwrap();
        let e = write_aggregate_csv(&out, &[t], &[]).unwrap_err();
        let _ = std::fs::remove_dir_all(&out);
        let e = e.to_string();
        assert!(e.contains("trial-000/estimates.csv:3: column entropy:"), "{e}");
    }
}
