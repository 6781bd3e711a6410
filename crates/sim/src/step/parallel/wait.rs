//! How the team's threads wait: spin, then yield, then park (see `Bell`).

use std::sync::atomic::{AtomicUsize, Ordering::SeqCst, fence};
use std::time::{Duration, Instant};

/// How long a wait spins, then yields, before it parks.
///
/// Spinning answers within tens of nanoseconds, which a phase of 15-70 µs
/// needs when every thread has a core. Yielding costs a system call
/// (about 0.3 µs here) and answers almost as fast when nothing else
/// wants the core, but hands the core over when something does: the
/// thread that a waiter waits for may be the one that wants it.
/// Parking frees the core until the awaited thread rings the bell.
#[derive(Clone, Copy, Debug)]
pub struct Backoff {
    pub spin: Duration,
    /// Time since the start of the wait after which it parks.
    pub park_after: Duration,
    /// The longest a parked thread sleeps before it looks again, a
    /// backstop: every change a waiter waits for rings the bell.
    pub park_max: Duration,
}

/// A wait inside a phase (for a chunk another thread runs): the chunk a
/// running thread holds ends within a few µs, so a longer wait means that
/// thread lost its core, and spinning would only keep the core from it.
pub const IN_PHASE: Backoff = Backoff { spin: Duration::from_micros(10), park_after: Duration::from_micros(50), park_max: Duration::from_millis(1) };

/// A helper's wait for the next phase: the gap between the phases of a
/// step is a few µs, that between batches (observations) hundreds. A
/// helper that missed a wake-up costs nothing but its share of the work
/// (the phase runs without it), so it looks again only every 20 ms: a
/// small cell, which never dispatches, keeps its helpers asleep.
pub const IDLE: Backoff = Backoff { spin: Duration::from_micros(10), park_after: Duration::from_micros(200), park_max: Duration::from_millis(20) };

/// A left-out helper's wait for the governor to take it in again: it is
/// likely left out of the next phases too, and on a host with fewer CPUs
/// than threads (where the governor leaves helpers out) a spinning helper
/// takes the core from one that works.
pub const LEFT_OUT: Backoff = Backoff { spin: Duration::ZERO, park_after: Duration::ZERO, park_max: Duration::from_millis(20) };

/// Where threads park and are woken. A waiter registers in `sleepers`
/// before its last look at the condition, and whoever changes what a
/// waiter may wait for rings after the change (`ring`), so that one of
/// the two always sees the other (both sides fence); `Backoff::park_max`
/// bounds the cost of anything missed.
#[derive(Default)]
pub struct Bell {
    sleepers: AtomicUsize,
    lock: std::sync::Mutex<()>,
    wake: std::sync::Condvar,
    /// Parks so far, each ended by a ring or by `park_max` (`TeamStats`).
    parks: std::sync::atomic::AtomicU64,
}

impl Bell {
    /// Wakes every parked thread, if there is one (a fence and a load
    /// otherwise).
    pub fn ring(&self) {
        fence(SeqCst);
        if self.sleepers.load(SeqCst) > 0 {
            let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.wake.notify_all();
        }
    }

    pub fn parks(&self) -> u64 {
        self.parks.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Waits until `ready()` gives a value, by `backoff`, and returns it.
    pub fn wait_for<T>(&self, backoff: Backoff, mut ready: impl FnMut() -> Option<T>) -> T {
        let start = Instant::now();
        let mut polls = 0u32;
        loop {
            if let Some(v) = ready() {
                return v;
            }
            polls = polls.wrapping_add(1);
            // Reading the clock costs ~20 ns; every 32 polls is often enough.
            if !polls.is_multiple_of(32) {
                std::hint::spin_loop();
                continue;
            }
            let waited = start.elapsed();
            if waited < backoff.spin {
                std::hint::spin_loop();
            } else if waited < backoff.park_after {
                std::thread::yield_now();
            } else if let Some(v) = self.park(backoff.park_max, &mut ready) {
                return v;
            }
        }
    }

    fn park<T>(&self, max: Duration, ready: &mut impl FnMut() -> Option<T>) -> Option<T> {
        let g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.sleepers.fetch_add(1, SeqCst);
        fence(SeqCst);
        let v = ready();
        if v.is_none() {
            drop(self.wake.wait_timeout(g, max).unwrap_or_else(|e| e.into_inner()));
            self.parks.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        self.sleepers.fetch_sub(1, SeqCst);
        v
    }
}

