//! The process's termination flag, set by SIGTERM, SIGINT and SIGHUP:
//! an agent process's, or a host process's for all its robot threads.
//! iceoryx2's own handler keeps one "last signal" that any later signal
//! overwrites (and reading it clears it), so a termination request could
//! be lost; this flag, once set, stays set.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    REQUESTED.store(true, Ordering::SeqCst);
}

pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Whether `signal` is ignored in this process now.
pub fn ignored(signal: libc::c_int) -> bool {
    // SAFETY: a null new action only reads the current one into `old`,
    // which is plain old data and valid when zeroed.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Handles SIGTERM and SIGINT (and SIGHUP if `hangup`) with the flag.
/// No `SA_RESTART`: a blocking wait returns at once, and the flag is
/// looked at right after it.
pub fn install(hangup: bool) -> std::io::Result<()> {
    let all = [libc::SIGTERM, libc::SIGINT, libc::SIGHUP];
    for &signal in if hangup { &all[..] } else { &all[..2] } {
        // SAFETY: `on_signal` is async-signal-safe and lives for the
        // whole process; the action is fully initialised below.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::sigemptyset(&mut action.sa_mask);
            action.sa_flags = 0;
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// [`install`], with SIGHUP only if whoever started us did not ignore it
/// (nohup): what a host process does once, before its robots start.
pub fn install_keeping_an_ignored_hangup() -> std::io::Result<()> {
    install(!ignored(libc::SIGHUP))
}
