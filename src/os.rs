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

/// The CPUs the calling thread may run on (its affinity set), Linux only.
#[cfg(target_os = "linux")]
pub fn thread_cpus() -> std::io::Result<Vec<usize>> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; the kernel writes at
    // most its size; CPU_ISSET reads within it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok((0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect())
    }
}

/// Restricts the calling thread (and the threads it starts from now on)
/// to `cpus`, Linux only: lets a test or benchmark put competing threads
/// on chosen CPUs.
#[cfg(target_os = "linux")]
pub fn pin_thread(cpus: &[usize]) -> std::io::Result<()> {
    // SAFETY: as in `thread_cpus`; CPU_SET is given indices below CPU_SETSIZE.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus.iter().filter(|&&c| c < libc::CPU_SETSIZE as usize) {
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}
