//! A team of two threads that shares one of its two CPUs with a busy
//! thread at the same priority still finishes, with the serial run's
//! bytes. The busy thread takes that CPU for whole time slices, so one
//! of the team's threads keeps losing its core in the middle of phases:
//! the test holds on a fast machine as on a slow one, since the OS
//! scheduler, not the speed, makes the interference. Speed under
//! contention is measured by bench/contention.py, not here.
#![cfg(target_os = "linux")]

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A long cell cut to 100 d: about 5000 particles, 10 chunks, enough
/// for the team to split every phase (at least 8 chunks), with windows
/// short enough that the run writes every channel several times.
fn small_long_cell(threads: usize) -> granlog::config::RunConfig {
    let threads = format!("run.threads={threads}");
    common::cfg(
        "long-cell",
        &["cell.size_d=[100.0,20.0,16.4]", "run.duration_s=0.004", "sampling.window_s=0.0005", "sampling.snapshot_interval_s=0.001", &threads],
    )
}

/// Spins at normal priority on `cpu` until `stop`.
fn busy(cpu: usize, stop: &AtomicBool) {
    granlog::os::pin_thread(&[cpu]).expect("pin the busy thread");
    while !stop.load(Ordering::Relaxed) {
        std::hint::spin_loop();
    }
}

#[test]
fn two_threads_beside_a_busy_one_give_the_serial_bytes() {
    let cpus = granlog::os::thread_cpus().expect("sched_getaffinity");
    if cpus.len() < 2 {
        eprintln!("skipped: this process may run on {} CPU(s), the test needs 2", cpus.len());
        return;
    }
    let pair = [cpus[0], cpus[1]];
    let serial_cfg = small_long_cell(1);
    assert!(serial_cfg.n_particles >= 8 * 512, "{} particles: too few for the team to split the work", serial_cfg.n_particles);
    let serial = common::physical_bytes(&common::run_memory(serial_cfg));
    assert!(serial.iter().filter(|m| m.0 == "/stats").count() >= 4, "the run wrote too few windows to compare");

    // Threads of their own, not scoped: a run that never finishes must not
    // keep the test from failing.
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let busy_thread = {
        let stop = stop.clone();
        std::thread::spawn(move || busy(pair[0], &stop))
    };
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        // The team's helper inherits this thread's two CPUs.
        granlog::os::pin_thread(&pair).expect("pin the run");
        let _ = tx.send(common::physical_bytes(&common::run_memory(small_long_cell(2))));
    });
    // A bound on liveness only (the run takes well under a second alone):
    // a team that waits for a descheduled thread forever never answers.
    let parallel = rx.recv_timeout(Duration::from_secs(600));
    stop.store(true, Ordering::Relaxed);
    busy_thread.join().unwrap();
    let parallel = parallel.expect("the two-thread run beside a busy thread did not finish within 10 minutes");
    assert_eq!(parallel.len(), serial.len(), "message count");
    for (k, (p, s)) in parallel.iter().zip(&serial).enumerate() {
        assert!(p == s, "message {k} ({} at {} ns) differs from the serial run's", s.0, s.1);
    }
}
