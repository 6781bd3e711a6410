//! The step's thread team: a fixed set of helpers, each phase published
//! through one atomic word, static blocks of chunks, and stealing that
//! keeps a phase going when a thread loses its core (see `Team`).

use super::wait::{Bell, IDLE, IN_PHASE, LEFT_OUT};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::*};
use std::time::{Duration, Instant};

/// A fixed team of threads for the step's parallel phases, in the manner of
/// an OpenMP parallel-for with a static schedule: each phase is published to
/// the helpers through one atomic, the calling thread takes part, and each
/// thread first works through its own contiguous block of chunks (the same
/// particles every phase and every step, so they stay in that core's
/// cache), then takes chunks from the back of the others' blocks.
///
/// Why not rayon here (it runs the analysers): a step of the long cell has
/// one or two parallel phases of 15-70 µs each. Rayon's idle workers yield and
/// then sleep on a futex, so each phase paid a wake-up (1.7 µs measured
/// from inside the pool, 12 µs from outside), and its work stealing hands a
/// chunk to whichever core is free, so the particles wander between the two
/// L2 caches. Stealing from the front of a block was 8% slower than from
/// the back: the thread that finished first took 2-3 of the 46 chunks in
/// most phases, each a round trip of its particles between the caches.
///
/// When threads share their cores with other work, the OS deschedules one
/// of them for a time slice (milliseconds) at a time, and nothing may wait
/// for it (docs/physics.md §7, "Parallelism"):
/// - a phase ends when its chunks are done, not when every helper has
///   seen it: a helper that comes late finds the phase closed;
/// - a block's next chunk is left to its owner only while the owner is in
///   the phase and took a chunk within `LEAVE_LAST` (`TeamShared::take_all`);
/// - every wait spins, then yields, then parks (`wait::Bell`);
/// - the phases run on as many threads as run them fastest: the caller
///   alone, as many as there are CPUs, or all, chosen by timing them
///   against each other now and then (`governor::Governor`).
pub struct Team {
    shared: std::sync::Arc<TeamShared>,
    helpers: Vec<std::thread::JoinHandle<()>>,
    governor: super::governor::Governor,
}

#[repr(align(128))]
#[derive(Default)]
struct Padded<T>(T);

/// `TeamShared::state`: the phase's epoch, whether it is closed to helpers
/// that have not joined it, and how many helpers are in it, in one word, so
/// that joining is one compare-exchange.
const ACTIVE: u64 = (1 << 16) - 1;
const CLOSED: u64 = 1 << 16;
const EPOCH_SHIFT: u32 = 17;

struct TeamShared {
    threads: usize,
    state: Padded<AtomicU64>,
    job_ptr: std::cell::UnsafeCell<Option<JobRef>>,
    /// Per thread: what is left of its block of chunks, as `next << 32 | end`
    /// in one word, so that its owner can take chunks from the front while
    /// another thread takes from the back.
    blocks: Vec<Padded<AtomicU64>>,
    /// The blocks of a two-stage phase's second stage.
    second_blocks: Vec<Padded<AtomicU64>>,
    /// Per thread: the last epoch it joined.
    joined: Vec<Padded<AtomicU64>>,
    /// Three bells, so that ringing one wakes only the threads that wait
    /// for what changed: helpers wait on `phase_bell` for the next phase,
    /// waits inside a phase (a second stage's needs, the caller's wait
    /// for the helpers to leave) on `stage_bell`, which rings at every
    /// chunk's first stage, and helpers the governor left out on
    /// `roster_bell`, which rings when the width grows. With one bell, the
    /// chunks' rings woke the 2 left-out helpers of 4 threads on 2 CPUs
    /// (26x the voluntary context switches of three bells, BENCHMARKS.md),
    /// and each wake took a CPU from a working thread.
    phase_bell: Bell,
    stage_bell: Bell,
    roster_bell: Bell,
    shutdown: AtomicBool,
    panicked: AtomicBool,
    /// What the caller spent waiting in the current phase, ns (the caller
    /// alone writes it).
    caller_waited_ns: AtomicU64,
    /// How many threads run the current phase: threads t >= width leave
    /// it alone (written before the phase opens).
    width: AtomicUsize,
}

/// What every thread of a phase runs, given its thread index.
#[derive(Clone, Copy)]
struct JobRef(*const (dyn Fn(usize) + Sync));
// SAFETY: the pointee is Sync and outlives every use (see `Team::dispatch`).
unsafe impl Send for JobRef {}
// SAFETY: as for Send: the pointee is Sync, so calling it from several
// threads at once is sound.
unsafe impl Sync for JobRef {}
// SAFETY: job_ptr is written only by the caller while no helper is in a
// phase (between phases), and published by the state's release store;
// everything else is atomics or immutable after `Team::new`.
unsafe impl Sync for TeamShared {}
// SAFETY: as for Sync; the JobRef inside is Send.
unsafe impl Send for TeamShared {}

/// How long a thread with nothing else to do leaves a block's next chunk
/// to its owner after the owner's last take. A running owner takes it
/// when its current chunk ends (the long cell's chunks take 1-3 µs); one
/// that lost its core would leave it for milliseconds.
const LEAVE_LAST: Duration = Duration::from_micros(20);

impl TeamShared {
    /// Runs chunks of `blocks` for thread `t` until every chunk is taken
    /// (or one panicked): its own block from the front, then from the back
    /// of the others' while they have at least two left. A block's last
    /// one is left to its owner, which is about to take it (a chunk run on
    /// the other core costs its particles a trip to that core's cache and
    /// back, about as much as waiting for it), unless the owner has not
    /// joined the phase or has not taken a chunk for `LEAVE_LAST`.
    fn take_all(&self, blocks: &[Padded<AtomicU64>], t: usize, epoch: u64, job: &dyn Fn(usize)) {
        let own = &blocks[t].0;
        loop {
            let left = own.fetch_add(1 << 32, Relaxed);
            let (next, end) = (left >> 32, left & 0xffff_ffff);
            if next >= end || self.panicked.load(Relaxed) {
                break;
            }
            job(next as usize);
        }
        // The words of the blocks whose last chunk is being left to their
        // owner, and since when they have not changed.
        let mut watched: Option<(u64, Instant)> = None;
        loop {
            let mut left_to_owner: Option<u64> = None;
            let mut took = false;
            for k in 1..self.threads {
                let u = (t + k) % self.threads;
                let other = &blocks[u].0;
                let mut left = other.load(Relaxed);
                loop {
                    let (next, end) = (left >> 32, left & 0xffff_ffff);
                    if next >= end || self.panicked.load(Relaxed) {
                        break;
                    }
                    let owner_away = u != 0 && self.joined[u].0.load(Relaxed) != epoch;
                    let overdue = watched.is_some_and(|(_, since)| since.elapsed() > LEAVE_LAST);
                    if end == next + 1 && !owner_away && !overdue {
                        left_to_owner = Some(left_to_owner.unwrap_or(0).wrapping_mul(31).wrapping_add(left));
                        break;
                    }
                    match other.compare_exchange_weak(left, (next << 32) | (end - 1), Relaxed, Relaxed) {
                        Ok(_) => {
                            job(end as usize - 1);
                            took = true;
                            left = other.load(Relaxed);
                        }
                        Err(now) => left = now,
                    }
                }
            }
            if let Some((_, since)) = watched.filter(|_| t == 0 && (took || left_to_owner.is_none())) {
                self.caller_waited(since.elapsed());
            }
            let Some(left_to_owner) = left_to_owner.filter(|_| !self.panicked.load(Relaxed)) else {
                return;
            };
            if took || watched.is_none_or(|(w, _)| w != left_to_owner) {
                watched = Some((left_to_owner, Instant::now()));
            }
            std::hint::spin_loop();
        }
    }

    /// Splits n chunks evenly into the blocks of the first `width`
    /// threads; the others' are empty.
    fn set_blocks(&self, blocks: &[Padded<AtomicU64>], n: usize, width: usize) {
        // A block's two ends share one word (see `blocks`).
        assert!(n < 1 << 32, "{n} chunks");
        for (t, b) in blocks.iter().enumerate() {
            let (start, end) = if t < width { (t * n / width, (t + 1) * n / width) } else { (0, 0) };
            b.0.store(((start as u64) << 32) | end as u64, Relaxed);
        }
    }

    fn caller_waited(&self, d: Duration) {
        self.caller_waited_ns.fetch_add(d.as_nanos() as u64, Relaxed);
    }

    /// Waits until `ready()`; on the caller, the time counts as waited.
    fn wait_until(&self, t: usize, ready: impl Fn() -> bool) {
        if ready() {
            return;
        }
        let start = (t == 0).then(Instant::now);
        self.stage_bell.wait_for(IN_PHASE, || ready().then_some(()));
        if let Some(start) = start {
            self.caller_waited(start.elapsed());
        }
    }

    fn epoch(&self) -> u64 {
        self.state.0.load(Relaxed) >> EPOCH_SHIFT
    }
}

impl Team {
    pub fn new(threads: usize) -> std::io::Result<Team> {
        let threads = threads.max(1);
        assert!((threads as u64) < ACTIVE, "{threads} threads");
        let padded = |n: usize| (0..n).map(|_| Padded(AtomicU64::new(0))).collect::<Vec<_>>();
        let shared = std::sync::Arc::new(TeamShared {
            threads,
            state: Padded(AtomicU64::new(CLOSED)),
            job_ptr: std::cell::UnsafeCell::new(None),
            blocks: padded(threads),
            second_blocks: padded(threads),
            joined: padded(threads),
            phase_bell: Bell::default(),
            stage_bell: Bell::default(),
            roster_bell: Bell::default(),
            shutdown: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
            caller_waited_ns: AtomicU64::new(0),
            width: AtomicUsize::new(threads),
        });
        let mut helpers = Vec::new();
        for t in 1..threads {
            let s = shared.clone();
            helpers.push(std::thread::Builder::new().name(format!("granlog-step-{t}")).spawn(move || helper_loop(&s, t))?);
        }
        // The affinity set (what taskset or Slurm's cpuset gives).
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        Ok(Team { shared, helpers, governor: super::governor::Governor::new(threads, cpus) })
    }

    pub fn threads(&self) -> usize {
        self.shared.threads
    }

    /// Where the team's phases ran since it started (`run --json`'s
    /// `timings.team`).
    pub fn stats(&self) -> super::TeamStats {
        let s = &*self.shared;
        let parks = [&s.phase_bell, &s.stage_bell, &s.roster_bell].map(Bell::parks);
        super::TeamStats { parks, ..self.governor.stats() }
    }

    /// How many threads the governor has the next phase run on.
    pub fn width(&self) -> usize {
        self.governor.width()
    }

    /// Calls `job(c)` once for every chunk c < n_chunks, on all threads.
    pub fn run(&self, n_chunks: usize, job: &(dyn Fn(usize) + Sync)) {
        let width = self.governor.width();
        if width == 1 {
            let start = Instant::now();
            (0..n_chunks).for_each(job);
            self.governor.record(start.elapsed(), n_chunks, Duration::ZERO, false);
            return;
        }
        let s = &*self.shared;
        s.set_blocks(&s.blocks, n_chunks, width);
        let epoch = s.epoch() + 1;
        self.dispatch(width, n_chunks, false, &|t| s.take_all(&s.blocks, t, epoch, job));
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
    /// first stage is left for anyone to take, and every first stage taken
    /// runs to its end without waiting.
    pub fn run_two_stage(
        &self,
        n_chunks: usize,
        first: &(dyn Fn(usize) + Sync),
        second: &(dyn Fn(usize) + Sync),
        needs: &(dyn Fn(usize) -> Range<usize> + Sync),
        done: &[AtomicU64],
    ) {
        assert!(done.len() >= n_chunks);
        let width = self.governor.width();
        if width == 1 {
            let start = Instant::now();
            // Chunk by chunk, as a sequential pass would, when every chunk
            // needs only earlier ones.
            if (0..n_chunks).all(|c| needs(c).end <= c + 1) {
                (0..n_chunks).for_each(|c| {
                    first(c);
                    second(c);
                });
            } else {
                (0..n_chunks).for_each(first);
                (0..n_chunks).for_each(second);
            }
            self.governor.record(start.elapsed(), n_chunks, Duration::ZERO, true);
            return;
        }
        let s = &*self.shared;
        s.set_blocks(&s.blocks, n_chunks, width);
        s.set_blocks(&s.second_blocks, n_chunks, width);
        // The flags are stamped with the phase's epoch, so they need no reset.
        let epoch = s.epoch() + 1;
        self.dispatch(width, n_chunks, true, &|t| {
            s.take_all(&s.blocks, t, epoch, &|c| {
                first(c);
                done[c].store(epoch, Release);
                // A second stage of another thread may be parked on it.
                s.stage_bell.ring();
            });
            s.take_all(&s.second_blocks, t, epoch, &|c| {
                for e in needs(c) {
                    // A first stage that panicked never finishes; the caller panics.
                    s.wait_until(t, || done[e].load(Acquire) == epoch || s.panicked.load(Relaxed));
                }
                if !s.panicked.load(Relaxed) {
                    second(c);
                }
            });
        });
    }

    /// Runs `routine(t)` on the caller (t = 0) and on every helper
    /// t < width that joins before the caller's routine has returned,
    /// which it does once every chunk is taken; returns when every chunk
    /// taken is done. The phase's time goes to the governor, as that of
    /// `n_chunks` chunks (`comparable`: see `Governor::record`).
    fn dispatch(&self, width: usize, n_chunks: usize, comparable: bool, routine: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        let state = s.state.0.load(Relaxed);
        debug_assert!(state & CLOSED != 0 && state & ACTIVE == 0, "a phase is open");
        // SAFETY: no helper is in a phase (closed, none active), none reads
        // job_ptr until it has joined the phase opened below, and this call
        // closes that phase and waits for every helper in it to leave before
        // returning, so the erased lifetime is never outlived.
        unsafe {
            let erased: *const (dyn Fn(usize) + Sync + '_) = routine;
            *s.job_ptr.get() = Some(JobRef(std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), *const (dyn Fn(usize) + Sync + 'static)>(erased)));
        }
        let epoch = (state >> EPOCH_SHIFT) + 1;
        let start = Instant::now();
        s.caller_waited_ns.store(0, Relaxed);
        let grew = s.width.swap(width, Relaxed) < width;
        s.state.0.store(epoch << EPOCH_SHIFT, Release);
        s.phase_bell.ring();
        if grew {
            // Helpers left out of the last phases may be in this one.
            s.roster_bell.ring();
        }
        let mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| routine(0)));
        if mine.is_err() {
            // Helpers waiting on this thread's work stop waiting.
            s.panicked.store(true, Relaxed);
        }
        s.state.0.fetch_or(CLOSED, AcqRel);
        s.wait_until(0, || s.state.0.load(Acquire) & ACTIVE == 0);
        self.governor.record(start.elapsed(), n_chunks, Duration::from_nanos(s.caller_waited_ns.load(Relaxed)), comparable);
        let panicked = s.panicked.swap(false, Relaxed);
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if panicked {
            panic!("a step worker thread panicked");
        }
    }
}

/// A helper: waits for a phase, joins it unless it is closed already, runs
/// the phase's routine, leaves.
fn helper_loop(s: &TeamShared, t: usize) {
    let mut seen = 0u64;
    loop {
        let state = s.phase_bell.wait_for(IDLE, || {
            let state = s.state.0.load(Acquire);
            (state >> EPOCH_SHIFT != seen).then_some(state)
        });
        seen = state >> EPOCH_SHIFT;
        if s.shutdown.load(Acquire) {
            return;
        }
        // Published with the epoch by the state's release store. A helper
        // that reads a later phase's width has missed this phase anyway
        // (it is closed), and it re-reads at the next.
        if t >= s.width.load(Relaxed) {
            // Left out: likely of the next phases too, so it parks until
            // the width takes it in (on a host with fewer CPUs than
            // threads, a helper that wakes takes a CPU from one that works).
            s.roster_bell.wait_for(LEFT_OUT, || (s.shutdown.load(Acquire) || t < s.width.load(Relaxed)).then_some(()));
            continue;
        }
        let mut now = state;
        let joined = loop {
            if now >> EPOCH_SHIFT != seen || now & CLOSED != 0 {
                break false;
            }
            match s.state.0.compare_exchange_weak(now, now + 1, Acquire, Acquire) {
                Ok(_) => break true,
                Err(v) => now = v,
            }
        };
        if !joined {
            // Too late for that phase (its chunks were taken by the others).
            continue;
        }
        s.joined[t].0.store(seen, Relaxed);
        // SAFETY: published by the state's release store; valid until this
        // helper leaves the phase.
        let job = unsafe { (*s.job_ptr.get()).expect("job set before the phase opens") };
        // SAFETY: the routine outlives the phase, and this helper is in it
        // until the fetch_sub below (`Team::dispatch` waits for that).
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| unsafe { (*job.0)(t) }));
        if r.is_err() {
            s.panicked.store(true, Relaxed);
        }
        if s.state.0.fetch_sub(1, AcqRel) & ACTIVE == 1 {
            s.stage_bell.ring();
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.shutdown.store(true, SeqCst);
        s.state.0.fetch_add(1 << EPOCH_SHIFT, SeqCst);
        for bell in [&s.phase_bell, &s.stage_bell, &s.roster_bell] {
            bell.ring();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
#[path = "team_tests.rs"]
mod tests;
