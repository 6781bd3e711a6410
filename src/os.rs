//! The process-level calls into libc, the only unsafe code outside the
//! step's kernels.
use std::process::Command;

/// Restores the default SIGPIPE action. Rust ignores SIGPIPE, so
/// `granlog ... | head` would panic at the next print; like other
/// command-line tools, end quietly instead. Call once, first thing in `main`.
pub fn default_sigpipe() {
    #[cfg(target_os = "linux")]
    // SAFETY: set once, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// A task process ends when the thread that started it does, so that
/// killing `sweep run` (not only Ctrl-C, which reaches the whole process
/// group) does not leave runs going on in the background. Linux only;
/// elsewhere a task outlives a killed pool until its next progress line
/// finds the pipe closed.
pub fn stop_with_parent(cmd: &mut Command) {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::process::CommandExt;
        let pool = std::process::id();
        // SAFETY: between fork and exec only async-signal-safe calls, and no
        // allocation (the error is a raw OS error).
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // The pool died before prctl took effect: no signal will come.
                if libc::getppid() as u32 != pool {
                    return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
                }
                Ok(())
            });
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = cmd;
}
