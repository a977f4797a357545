//! Independent trials of one scenario (dissertation section 3.3.5: "Ten
//! test trials with randomly generated initial robot and target positions
//! are run"): `swarm run CONFIG --trials N --out DIR`.
//!
//! Trial `i` is [`randomise`]`(scenario, i)`: every path moved to a random
//! place inside the field and a run seed of its own, both drawn from the
//! scenario's seed and `i` alone; with `--vary noise` ([`Vary::Noise`])
//! only the run seed is its own, and the geometry is the config's. The trials run one after another, or up
//! to `--jobs J` side by side, each a complete record (RECORD.md, exactly
//! what a single run writes) in `DIR/trial-000/`, `DIR/trial-001/`, ...
//! Then two files sum them up, from the records in trial order, so they
//! are the same whatever J (but for the wall times).
//!
//! # `DIR/aggregate.csv`
//!
//! One row per step, estimator (`cf` included, last) and target, read back
//! from the trials' `estimates.csv`:
//!
//! `step,estimator,target,trials,samples,error_mean,error_sd_trials,error_sd_pooled,entropy_mean,entropy_sd_trials,entropy_sd_pooled`
//!
//! - `trials`: how many trials have a row for this step, estimator and
//!   target; `samples`: how many rows they have in all (one per agent that
//!   reported; `cf` has one per trial).
//! - `error_mean`: in each trial, the mean over its agents of the MAP error
//!   (`estimates.csv`'s `error`); then the mean of that over the trials.
//!   Every trial weighs the same, even one that lost an agent.
//! - `error_sd_trials`: the sample standard deviation (denominator n - 1)
//!   over trials of those per-trial means: how much trials differ. This is
//!   the error bar of a curve averaged over trials.
//! - `error_sd_pooled`: the sample standard deviation of all `samples`
//!   rows together (every agent of every trial): trial-to-trial spread plus
//!   the disagreement between agents within a trial.
//! - `entropy_*`: the same for `entropy` (nats).
//!
//! A standard deviation of fewer than two values is written empty. Floats
//! are written with full precision (`{}`), rows in the order above (steps
//! ascending, estimators in the scenario's order then `cf`, targets
//! ascending), so the same trials give the same file, byte for byte.
//!
//! # `DIR/aggregate.json`
//!
//! `scenario` (name), `seed` (the run seed the trials are drawn from),
//! `vary` (`"all"` or `"noise"`, [`Vary::name`]), `steps`, `trials` (a list of `{trial, dir, seed, steps_completed,
//! agents_lost, wall_time_s}`, `dir` relative to DIR, `seed` the trial's
//! run seed), `estimators` (per estimator, `cf` included: `trials` counted,
//! and `final_error`, `final_entropy`, `bytes_per_link_per_step`, each
//! `{mean, sd, min, max, n}` over the trials' `summary.json` values
//! `final_mean_error`, `final_mean_entropy`, `mean_bytes_per_link_per_step`,
//! with `sd` the sample standard deviation or null below two trials; and
//! `peak_cb_pairs`, the peak over trials), and `wall_time_s`, the trials'
//! wall times summed. "Final" is each trial's last completed step.

mod aggregate;
mod randomise;
mod summary;

use std::future::Future;
use std::path::{Path, PathBuf};
use std::pin::Pin;
use std::task::Poll;

pub use aggregate::{write_aggregate_csv, AGGREGATE_HEADER};
pub use randomise::{randomise, trial_seed, vary, Vary};
pub use summary::{write_aggregate_json, TrialEntry};

use record::CF;
use crate::run::{run, RunError, RunOptions, RunOutcome};
use crate::supervise::TransportKind;
use crate::scenario::Scenario;

/// Most trials in one invocation: folder names have three digits.
pub const MAX_TRIALS: u32 = 1000;

/// Why trials could not be set up, run or summed up.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// `--trials` is 0 or above [`MAX_TRIALS`].
    #[error("the number of trials must be between 1 and {MAX_TRIALS}, got {0}")]
    Count(u32),
    /// A path spans more of an axis than the field has: no offset keeps it
    /// inside, so it cannot be placed at random.
    #[error(
        "{key}: cannot be moved for a randomised trial: over the run its path spans {extent} m \
         in {axis}, and the field is only {field} m wide"
    )]
    NoRoom { key: String, axis: char, extent: f64, field: f64 },
    /// Every offset tried left the field by a rounding error.
    #[error("{key}: no offset tried keeps the path inside the field (rounding at its edge)")]
    Rounding { key: String },
    /// The trials' folder was refused (not empty, in use, a link) or not
    /// set up.
    #[error(transparent)]
    Folder(#[from] record::FolderError),
    /// The trials side by side need more file descriptors than allowed.
    #[error(transparent)]
    FdLimit(#[from] crate::fds::FdLimitError),
    /// A trial's run failed.
    #[error("trial {trial}: {source}")]
    Run {
        trial: u32,
        #[source]
        source: RunError,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A trial's record (`estimates.csv`, `summary.json`) does not read.
    #[error(transparent)]
    Read(#[from] record::ReadError),
    /// A trial's `summary.json` lacks a figure the aggregate needs.
    #[error("{}: {reason}", path.display())]
    Json { path: PathBuf, reason: String },
}

/// The folder of trial `i` inside the trials' folder: `trial-007`.
pub fn trial_dir_name(trial: u32) -> String {
    format!("trial-{trial:03}")
}

/// One trial about to run.
#[derive(Debug, Clone)]
pub struct Trial {
    pub index: u32,
    /// Where its record goes: `out/trial-NNN`.
    pub dir: PathBuf,
    /// Its randomised scenario (with its own seed).
    pub scenario: Scenario,
}

/// Every trial's scenario ([`vary`]), drawn before anything runs, so that a
/// scenario that cannot be randomised is refused before the first process
/// starts.
pub fn plan(scenario: &Scenario, out: &Path, trials: u32, how: Vary) -> Result<Vec<Trial>, TrialError> {
    if trials == 0 || trials > MAX_TRIALS {
        return Err(TrialError::Count(trials));
    }
    (0..trials)
        .map(|index| {
            let dir = out.join(trial_dir_name(index));
            Ok(Trial { index, dir, scenario: vary(scenario, index, how)? })
        })
        .collect()
}

/// How the trials are run: as a single run is ([`RunOptions`]).
pub struct TrialsOptions {
    /// Steps per second at most, for every trial.
    pub rate: Option<f64>,
    /// A progress bar per trial.
    pub progress: bool,
    /// Delete the record (trials or a single run's) the folder holds
    /// before the first trial (`--replace`).
    pub replace: bool,
    /// Trials run side by side at most (`--jobs`, at least 1).
    pub jobs: usize,
    /// How every trial's robots run (`--transport`).
    pub transport: TransportKind,
    /// What the trials were drawn to vary (`--vary`), for `aggregate.json`.
    pub vary: Vary,
}

/// What the trials did.
#[derive(Debug)]
pub struct TrialsOutcome {
    /// The trials that ran (all, unless one was stopped).
    pub ran: Vec<TrialEntry>,
    /// A trial was stopped (Ctrl-C): the later ones did not run, and the
    /// aggregate is over those that did.
    pub stopped_early: bool,
    /// The end-of-run table, averaged over trials.
    pub table: String,
}

/// A trial's run in progress.
type Running = Pin<Box<dyn Future<Output = Result<RunOutcome, RunError>>>>;

/// Runs `trials` (from [`plan`]) into their folders, at most `opts.jobs`
/// at a time, then writes `out/aggregate.csv` and `out/aggregate.json`.
/// `started` is told of each trial as it starts (for the command line to
/// say so). Once a trial is stopped or fails, no further one starts; those
/// running are let finish, so none is left half-done.
pub async fn run_trials(
    base: &Scenario,
    out: &Path,
    trials: Vec<Trial>,
    opts: &TrialsOptions,
    mut started: impl FnMut(&Trial, u32),
) -> Result<TrialsOutcome, TrialError> {
    // The folder as a whole is claimed as a single run's is (RECORD.md,
    // "The folder"): each trial then makes its own inside it.
    let _folder = record::Folder::claim(out, record::Existing::replace_if(opts.replace))?;
    let total = u32::try_from(trials.len()).unwrap_or(u32::MAX);
    let jobs = opts.jobs.max(1);
    // The file descriptors of every trial at once (each run raises the
    // limit for its own swarm only).
    crate::fds::raise_for(base.n_robots().saturating_mul(jobs))?;
    let mut waiting = trials.into_iter();
    // Polled together in this task, never spawned: the agents' death
    // signal is tied to the thread that forks them (supervise.rs).
    let mut running: Vec<(TrialEntry, Running)> = Vec::with_capacity(jobs);
    let mut ran = Vec::new();
    let mut stopped_early = false;
    let mut failed = None;
    loop {
        while running.len() < jobs && !stopped_early && failed.is_none() {
            let Some(trial) = waiting.next() else { break };
            started(&trial, total);
            let entry = TrialEntry { trial: trial.index, dir: trial_dir_name(trial.index), seed: trial.scenario.seed };
            // The folder was emptied above: nothing for a trial to replace.
            // Bars of trials side by side would overwrite each other.
            let run_opts = RunOptions {
                out: trial.dir.clone(),
                rate: opts.rate,
                progress: opts.progress && jobs == 1,
                replace: false,
                transport: opts.transport,
                live: None,
            };
            running.push((entry, Box::pin(run(trial.scenario, run_opts))));
        }
        if running.is_empty() {
            break;
        }
        let (i, result) = std::future::poll_fn(|cx| {
            for (i, (_, trial)) in running.iter_mut().enumerate() {
                if let Poll::Ready(result) = trial.as_mut().poll(cx) {
                    return Poll::Ready((i, result));
                }
            }
            Poll::Pending
        })
        .await;
        let (entry, _) = running.swap_remove(i);
        match result {
            Ok(outcome) => {
                stopped_early |= outcome.stopped_early;
                ran.push(entry);
            }
            Err(source) => {
                failed.get_or_insert(TrialError::Run { trial: entry.trial, source });
            }
        }
    }
    if let Some(e) = failed {
        return Err(e);
    }
    // In trial order, whichever finished first.
    ran.sort_by_key(|e| e.trial);
    let mut estimators: Vec<String> = base.estimators.iter().map(|e| e.name().to_owned()).collect();
    estimators.push(CF.to_owned());
    write_aggregate_csv(out, &ran, &estimators)?;
    let table = write_aggregate_json(out, base, opts.vary, &ran, &estimators)?;
    Ok(TrialsOutcome { ran, stopped_early, table })
}

/// Mean and sample standard deviation (n - 1; `None` below two values)
/// of `xs`, summed in order so that the same values give the same bits.
pub(crate) fn mean_sd(xs: &[f64]) -> (f64, Option<f64>) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sd = (xs.len() >= 2)
        .then(|| (xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt());
    (mean, sd)
}

/// `io::Error` at `path`, for `map_err`.
fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> TrialError + '_ {
    move |source| TrialError::Io { path: path.to_owned(), source }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_sd_of_known_values() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sum of squares 32, sample sd sqrt(32/7).
        let (m, sd) = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m, 5.0);
        assert!((sd.unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_sd(&[3.0]), (3.0, None));
    }

    #[test]
    fn folder_names_sort_in_trial_order() {
        assert_eq!(trial_dir_name(0), "trial-000");
        assert_eq!(trial_dir_name(999), "trial-999");
        assert!(trial_dir_name(9) < trial_dir_name(10));
    }
}
