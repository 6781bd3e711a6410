//! The step's thread team: a fixed set of spinning helpers, each phase
//! dispatched through one atomic, static blocks of chunks with stealing
//! from the back (see `Team`).

use std::ops::Range;

/// A fixed team of threads for the step's parallel phases, in the manner of
/// an OpenMP parallel-for with a static schedule: each phase is dispatched to
/// spinning helpers through one atomic, the calling thread takes part, and
/// each thread first works through its own contiguous block of chunks (the
/// same particles every phase and every step, so they stay in that core's
/// cache), then takes chunks from the back of the others' blocks, all but
/// each block's last (see `TeamShared::take_all`).
///
/// Why not rayon here (it runs the analysers): a step of the long cell has
/// one or two parallel phases of 15-70 µs each. Rayon's idle workers yield and
/// then sleep on a futex, so each phase paid a wake-up (1.7 µs measured
/// from inside the pool, 12 µs from outside), and its work stealing hands a
/// chunk to whichever core is free, so the particles wander between the two
/// L2 caches. This team dispatches an empty phase in about 0.9 µs and keeps
/// each thread on its own particles: on two threads the long cell runs 1.7x
/// as fast as on one, against 1.53-1.6x with rayon. Stealing takes from the
/// back of a block and leaves its owner the next chunk, because stealing
/// from the front was 8% slower: the thread that finished first took 2-3 of
/// the 46 chunks in most phases, each a round trip of its particles between
/// the caches.
/// Helpers spin for `SPIN` after a phase, then sleep until the next one.
pub struct Team {
    shared: std::sync::Arc<TeamShared>,
    helpers: Vec<std::thread::JoinHandle<()>>,
}

#[repr(align(128))]
#[derive(Default)]
struct Padded<T>(T);

struct TeamShared {
    threads: usize,
    epoch: std::sync::atomic::AtomicU64,
    done: Padded<std::sync::atomic::AtomicUsize>,
    job: std::sync::Mutex<()>,
    job_ptr: std::cell::UnsafeCell<Option<JobRef>>,
    /// Per thread: what is left of its block of chunks, as `next << 32 | end`
    /// in one word, so that its owner can take chunks from the front while
    /// another thread takes from the back.
    blocks: Vec<Padded<std::sync::atomic::AtomicU64>>,
    /// The blocks of a two-stage phase's second stage.
    second_blocks: Vec<Padded<std::sync::atomic::AtomicU64>>,
    sleepers: std::sync::atomic::AtomicUsize,
    wake: std::sync::Condvar,
    shutdown: std::sync::atomic::AtomicBool,
    panicked: std::sync::atomic::AtomicBool,
}

/// What every thread of a phase runs, given its thread index.
#[derive(Clone, Copy)]
struct JobRef(*const (dyn Fn(usize) + Sync));
// SAFETY: the pointee is Sync and outlives every use (see `Team::dispatch`).
unsafe impl Send for JobRef {}
unsafe impl Sync for JobRef {}
// SAFETY: job_ptr is written only by the caller while no helper reads it
// (between phases), and published by the epoch's release store.
unsafe impl Sync for TeamShared {}
unsafe impl Send for TeamShared {}

/// How long an idle helper spins before it sleeps.
const SPIN: std::time::Duration = std::time::Duration::from_micros(200);

impl TeamShared {
    /// Runs chunks of `blocks` for thread `t`: its own block from the
    /// front, then from the back of the others' while they have at least two
    /// left. The last one is left to its owner, which is about to take it: a
    /// chunk run on the other core costs its particles a trip to that core's
    /// cache and back, about as much as waiting for it.
    fn take_all(&self, blocks: &[Padded<std::sync::atomic::AtomicU64>], t: usize, job: &dyn Fn(usize)) {
        use std::sync::atomic::Ordering::Relaxed;
        let own = &blocks[t].0;
        loop {
            let left = own.fetch_add(1 << 32, Relaxed);
            let (next, end) = (left >> 32, left & 0xffff_ffff);
            if next >= end {
                break;
            }
            job(next as usize);
        }
        for k in 1..self.threads {
            let other = &blocks[(t + k) % self.threads].0;
            let mut left = other.load(Relaxed);
            loop {
                let (next, end) = (left >> 32, left & 0xffff_ffff);
                if end < next + 2 {
                    break;
                }
                match other.compare_exchange_weak(left, (next << 32) | (end - 1), Relaxed, Relaxed) {
                    Ok(_) => {
                        job(end as usize - 1);
                        left = other.load(Relaxed);
                    }
                    Err(now) => left = now,
                }
            }
        }
    }

    /// Splits n chunks evenly into the threads' blocks.
    fn set_blocks(&self, blocks: &[Padded<std::sync::atomic::AtomicU64>], n: usize) {
        // A block's two ends share one word (see `blocks`).
        assert!(n < 1 << 32, "{n} chunks");
        for (t, b) in blocks.iter().enumerate() {
            let (start, end) = (t * n / self.threads, (t + 1) * n / self.threads);
            b.0.store(((start as u64) << 32) | end as u64, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

impl Team {
    pub fn new(threads: usize) -> std::io::Result<Team> {
        use std::sync::atomic::*;
        let threads = threads.max(1);
        let shared = std::sync::Arc::new(TeamShared {
            threads,
            epoch: AtomicU64::new(0),
            done: Padded(AtomicUsize::new(0)),
            job: std::sync::Mutex::new(()),
            job_ptr: std::cell::UnsafeCell::new(None),
            blocks: (0..threads).map(|_| Padded(AtomicU64::new(0))).collect(),
            second_blocks: (0..threads).map(|_| Padded(AtomicU64::new(0))).collect(),
            sleepers: AtomicUsize::new(0),
            wake: std::sync::Condvar::new(),
            shutdown: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
        });
        let mut helpers = Vec::new();
        for t in 1..threads {
            let s = shared.clone();
            helpers.push(std::thread::Builder::new().name(format!("granlog-step-{t}")).spawn(move || helper_loop(&s, t))?);
        }
        Ok(Team { shared, helpers })
    }

    pub fn threads(&self) -> usize {
        self.shared.threads
    }

    /// Calls `job(c)` once for every chunk c < n_chunks, on all threads.
    pub fn run(&self, n_chunks: usize, job: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        s.set_blocks(&s.blocks, n_chunks);
        self.dispatch(&|t| s.take_all(&s.blocks, t, job));
    }

    /// Calls `first(c)` and then `second(c)` once for every chunk
    /// c < n_chunks, on all threads, in one phase: `second(c)` begins once
    /// `first(e)` has returned for every e in `needs(c)`. `done` holds a
    /// flag per chunk (kept between calls, at least n_chunks of them).
    ///
    /// Each thread runs the first stage of its block, then the second, so a
    /// thread waits only where the second stage of its block needs first
    /// stages of another's, not for every thread at a barrier in between.
    /// No wait can deadlock: a thread starts its second stage only when no
    /// first stage is left for it to take, and every first stage taken runs
    /// to its end without waiting.
    pub fn run_two_stage(
        &self,
        n_chunks: usize,
        first: &(dyn Fn(usize) + Sync),
        second: &(dyn Fn(usize) + Sync),
        needs: &(dyn Fn(usize) -> Range<usize> + Sync),
        done: &[std::sync::atomic::AtomicU64],
    ) {
        use std::sync::atomic::Ordering::*;
        assert!(done.len() >= n_chunks);
        let s = &*self.shared;
        s.set_blocks(&s.blocks, n_chunks);
        s.set_blocks(&s.second_blocks, n_chunks);
        // The flags are stamped with the phase's epoch, so they need no reset.
        let epoch = s.epoch.load(Relaxed) + 1;
        self.dispatch(&|t| {
            s.take_all(&s.blocks, t, &|c| {
                first(c);
                done[c].store(epoch, Release);
            });
            s.take_all(&s.second_blocks, t, &|c| {
                for e in needs(c) {
                    while done[e].load(Acquire) != epoch {
                        if s.panicked.load(Relaxed) {
                            // That first stage will never finish; the caller panics.
                            return;
                        }
                        std::hint::spin_loop();
                    }
                }
                second(c);
            });
        });
    }

    /// Runs `routine(t)` on every thread t of the team (the caller is t = 0).
    fn dispatch(&self, routine: &(dyn Fn(usize) + Sync)) {
        use std::sync::atomic::Ordering::*;
        let s = &*self.shared;
        s.done.0.store(0, Relaxed);
        // SAFETY: no helper reads job_ptr until the epoch below changes, and
        // this call waits for every helper to finish with it before
        // returning, so the erased lifetime is never outlived.
        unsafe {
            let erased: *const (dyn Fn(usize) + Sync + '_) = routine;
            *s.job_ptr.get() = Some(JobRef(std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), *const (dyn Fn(usize) + Sync + 'static)>(erased)));
        }
        s.epoch.fetch_add(1, SeqCst);
        if s.sleepers.load(SeqCst) > 0 {
            let _g = s.job.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        let mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| routine(0)));
        if mine.is_err() {
            // Helpers waiting on this thread's work stop waiting.
            s.panicked.store(true, Relaxed);
        }
        while s.done.0.load(Acquire) < s.threads - 1 {
            std::hint::spin_loop();
        }
        let panicked = s.panicked.swap(false, Relaxed);
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if panicked {
            panic!("a step worker thread panicked");
        }
    }
}

fn helper_loop(s: &TeamShared, t: usize) {
    use std::sync::atomic::Ordering::*;
    let mut seen = 0u64;
    loop {
        let mut spins = 0u32;
        let mut since = std::time::Instant::now();
        let epoch = loop {
            let e = s.epoch.load(Acquire);
            if e != seen {
                break e;
            }
            std::hint::spin_loop();
            spins += 1;
            if spins.is_multiple_of(1024) && since.elapsed() > SPIN {
                let mut g = s.job.lock().unwrap_or_else(|e| e.into_inner());
                s.sleepers.fetch_add(1, SeqCst);
                while s.epoch.load(SeqCst) == seen {
                    g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
                }
                s.sleepers.fetch_sub(1, SeqCst);
                drop(g);
                since = std::time::Instant::now();
            }
        };
        seen = epoch;
        if s.shutdown.load(Acquire) {
            return;
        }
        // SAFETY: published by the epoch's release store; valid until this
        // helper increments `done`.
        let job = unsafe { (*s.job_ptr.get()).expect("job set before the epoch") };
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| unsafe { (*job.0)(t) }));
        if r.is_err() {
            s.panicked.store(true, Relaxed);
        }
        s.done.0.fetch_add(1, Release);
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        use std::sync::atomic::Ordering::*;
        let s = &*self.shared;
        s.shutdown.store(true, SeqCst);
        s.epoch.fetch_add(1, SeqCst);
        {
            let _g = s.job.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::parallel::tests::two_stage_needs;
    use std::sync::atomic::{AtomicU32, Ordering};

    #[test]
    fn team_runs_every_chunk_exactly_once() {
        for threads in [2, 3] {
            let team = Team::new(threads).unwrap();
            for n in [0usize, 1, 7, 8, 45, 1000] {
                let hits: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
                for _ in 0..50 {
                    team.run(n, &|c| {
                        hits[c].fetch_add(1, Ordering::Relaxed);
                    });
                }
                assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 50), "threads {threads}, {n} chunks");
            }
        }
    }

    #[test]
    fn two_stages_run_every_chunk_once_and_each_second_after_its_needs() {
        for (threads, n) in [(2, 46), (3, 40), (2, 9)] {
            let team = Team::new(threads).unwrap();
            let needs = two_stage_needs(n);
            let mut done = Vec::new();
            done.resize_with(n, Default::default);
            for round in 0..30u32 {
                let first: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
                let second: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
                team.run_two_stage(
                    n,
                    &|c| {
                        // Uneven first stages, so that the second ones must wait.
                        if (c + round as usize).is_multiple_of(7) {
                            std::thread::sleep(std::time::Duration::from_micros(50));
                        }
                        first[c].fetch_add(1, Ordering::Release);
                    },
                    &|c| {
                        for e in needs[c] as usize..=c {
                            assert_eq!(first[e].load(Ordering::Acquire), 1, "chunk {c} began before the first stage of {e} ended");
                        }
                        second[c].fetch_add(1, Ordering::Relaxed);
                    },
                    &|c| needs[c] as usize..c + 1,
                    &done,
                );
                assert!(first.iter().chain(&second).all(|h| h.load(Ordering::Relaxed) == 1), "threads {threads}, {n} chunks");
            }
        }
    }

    #[test]
    fn a_panic_in_a_first_stage_reaches_the_caller_without_a_deadlock() {
        let team = Team::new(2).unwrap();
        let n = 40;
        let needs = two_stage_needs(n);
        let mut done = Vec::new();
        done.resize_with(n, Default::default);
        for bad in [3, 37] {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                team.run_two_stage(
                    n,
                    &|c| {
                        if c == bad {
                            panic!("chunk {bad}");
                        }
                    },
                    &|_| {},
                    &|c| needs[c] as usize..c + 1,
                    &done,
                )
            }));
            assert!(r.is_err(), "chunk {bad}");
        }
        // The team stays usable.
        let again = AtomicU32::new(0);
        team.run(10, &|_| {
            again.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(again.load(Ordering::Relaxed), 10);
    }

    #[test]
    fn a_thief_takes_from_the_back_and_leaves_the_owner_its_next_chunk() {
        let team = Team::new(2).unwrap();
        let main = std::thread::current().id();
        let on_caller: Vec<AtomicU32> = (0..40).map(|_| AtomicU32::new(0)).collect();
        team.run(40, &|c| {
            // The caller's block (0..20) is instant, the helper's slow.
            if c >= 20 {
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            if std::thread::current().id() == main {
                on_caller[c].store(1, Ordering::Relaxed);
            }
        });
        let stolen: Vec<usize> = (20..40).filter(|&c| on_caller[c].load(Ordering::Relaxed) == 1).collect();
        assert!(stolen.contains(&39), "the caller stole from the back: {stolen:?}");
        assert!(!stolen.contains(&20), "the helper's first chunk is left to it: {stolen:?}");
        // What was stolen is a run at the back.
        assert!(stolen.windows(2).all(|w| w[1] == w[0] + 1) && stolen.last() == Some(&39), "{stolen:?}");
    }

    #[test]
    fn team_wakes_sleeping_helpers_and_shares_the_work() {
        let team = Team::new(2).unwrap();
        // Long enough for the helper to fall asleep between runs.
        std::thread::sleep(SPIN * 5);
        let on_helper = AtomicU32::new(0);
        let main = std::thread::current().id();
        team.run(64, &|_| {
            std::thread::sleep(std::time::Duration::from_micros(200));
            if std::thread::current().id() != main {
                on_helper.fetch_add(1, Ordering::Relaxed);
            }
        });
        assert!(on_helper.load(Ordering::Relaxed) > 0, "the helper took no chunk");
    }

    #[test]
    fn a_panicking_chunk_panics_the_caller_after_the_others_finish() {
        let team = Team::new(2).unwrap();
        let done = AtomicU32::new(0);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            team.run(40, &|c| {
                // In the helper's block (and in the caller's).
                if c == 37 || c == 3 {
                    panic!("chunk 37");
                }
                done.fetch_add(1, Ordering::Relaxed);
            })
        }));
        assert!(r.is_err());
        // The team stays usable.
        let again = AtomicU32::new(0);
        team.run(10, &|_| {
            again.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(again.load(Ordering::Relaxed), 10);
    }
}
