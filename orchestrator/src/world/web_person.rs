//! A person playing a task run from the live page (issue 16, item 4):
//! the page posts the task clicked, the web server checks it against the
//! tasks' state the clock last published and leaves it here; the clock
//! takes it before the next step's tick ([`super::tasks::TaskWorld`]).
//! Shared between the two threads behind a mutex: the server never waits
//! for the clock, and the clock checks the choice again when it takes it
//! (a task may be done in between).

use std::sync::{Arc, Mutex, PoisonError};

#[derive(Debug, Default)]
struct State {
    done: Vec<bool>,
    /// The task clicked last, not yet taken by the clock.
    pending: Option<usize>,
}

/// Why a click is refused (the server answers it with a 4xx).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChoiceError {
    #[error("task {task} is not in the layout (tasks 0 to {last})")]
    UnknownTask { task: u64, last: usize },
    #[error("task {task} is already done")]
    Done { task: usize },
    #[error("every task is done")]
    AllDone,
}

/// The clicks of one run's web person.
#[derive(Debug, Clone, Default)]
pub struct WebPerson {
    state: Arc<Mutex<State>>,
}

impl WebPerson {
    /// A person for a layout of `tasks` tasks, none done.
    pub fn new(tasks: usize) -> Self {
        WebPerson { state: Arc::new(Mutex::new(State { done: vec![false; tasks], pending: None })) }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The web server's side: `task` becomes the person's next goal at the
    /// next step, if it is a task not yet done. A later click replaces an
    /// earlier one the clock has not taken.
    pub fn choose(&self, task: u64) -> Result<usize, ChoiceError> {
        let mut s = self.lock();
        if s.done.iter().all(|&d| d) {
            return Err(ChoiceError::AllDone);
        }
        let j = usize::try_from(task)
            .ok()
            .filter(|&j| j < s.done.len())
            .ok_or(ChoiceError::UnknownTask { task, last: s.done.len().saturating_sub(1) })?;
        if s.done[j] {
            return Err(ChoiceError::Done { task: j });
        }
        s.pending = Some(j);
        Ok(j)
    }

    /// The clock's side: the tasks done so far.
    pub fn publish(&self, done: &[bool]) {
        let mut s = self.lock();
        s.done = done.to_vec();
        if s.pending.is_some_and(|j| done.get(j).copied().unwrap_or(true)) {
            s.pending = None;
        }
    }

    /// The clock's side: the click to act on, if any.
    pub fn take(&self) -> Option<usize> {
        self.lock().pending.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clicks_are_checked_against_the_tasks_done() {
        let p = WebPerson::new(3);
        assert_eq!(p.choose(3), Err(ChoiceError::UnknownTask { task: 3, last: 2 }));
        assert_eq!(p.choose(u64::MAX), Err(ChoiceError::UnknownTask { task: u64::MAX, last: 2 }));
        assert_eq!(p.take(), None);
        assert_eq!(p.choose(1), Ok(1));
        assert_eq!(p.choose(2), Ok(2));
        assert_eq!(p.take(), Some(2), "the last click counts");
        assert_eq!(p.take(), None, "taken once");
        p.choose(0).unwrap();
        p.publish(&[true, false, false]);
        assert_eq!(p.take(), None, "a click on a task done since is dropped");
        assert_eq!(p.choose(0), Err(ChoiceError::Done { task: 0 }));
        p.publish(&[true, true, true]);
        assert_eq!(p.choose(1), Err(ChoiceError::AllDone));
    }
}
