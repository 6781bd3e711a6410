//! How many of the team's threads run its phases (see `Governor`).

use std::time::Duration;

/// Chooses, by timing them against each other, how many threads run the
/// team's phases: the caller alone, as many as the process has CPUs, or
/// every thread of the team.
///
/// Whether the team is worth its threads depends on what else runs on the
/// host, which nothing inside the process can see: a helper that loses its
/// core while it holds a chunk stops the phase until the OS gives the core
/// back, and then two threads that each get their fair share run slower
/// than one thread that never waits. So the governor measures: the phases
/// are grouped into windows of `WINDOW` of phase time, and every so often
/// it runs a probe, a few adjacent windows on each candidate width in
/// the order a, b, b, a (a drift of the load over the probe then weighs on
/// both alike), compares their phase time per chunk, and keeps the faster.
/// See `Chooser` for the rules; which thread runs a chunk changes no
/// result, so neither does the governor.
pub struct Governor {
    chooser: std::sync::Mutex<Chooser>,
}

impl Governor {
    /// A governor for a team of `threads` threads in a process that may
    /// run on `cpus` CPUs (its affinity set).
    pub fn new(threads: usize, cpus: usize) -> Governor {
        Governor { chooser: std::sync::Mutex::new(Chooser::new(threads, cpus)) }
    }

    /// How many threads run the next phase (1: the caller alone).
    pub fn width(&self) -> usize {
        self.lock().width()
    }

    /// A phase of `chunks` chunks took `phase`, of which the caller spent
    /// `waited` waiting for other threads.
    pub fn record(&self, phase: Duration, chunks: usize, waited: Duration) {
        self.lock().record(phase, chunks as u64, waited);
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Chooser> {
        // Only the team's caller locks it, so this never contends; a
        // panic inside leaves nothing half-updated that matters.
        self.chooser.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Phase time per window. The long cell's phases take 15-70 µs, so a
/// window holds 30-130 phases, enough that where it starts and ends within
/// the steps' cycle of phases shifts its time per chunk by a few % at most.
pub(super) const WINDOW: Duration = Duration::from_millis(2);
/// Windows on the chosen width after a probe that changed the choice, or
/// after the caller waited too much (see `Chooser::close_window`).
pub(super) const EXPLOIT_MIN: u32 = 16;
/// The longest run of windows between probes: 1024 windows, about 2 s of
/// phases, bounds how long a load that came or went goes unnoticed, and
/// makes a probe's cost (a few windows on the slower width) 0.5% at most.
pub(super) const EXPLOIT_MAX: u32 = 1024;
/// How much faster per chunk another width must be, over a probe, to
/// replace the current one. Without it two widths of about the same
/// speed would swap at every probe, each swap costing the particles a trip
/// between the caches; the window-to-window spread on a shared host is of
/// this order, so smaller differences are not trusted.
pub(super) const SWITCH_MARGIN: f64 = 0.10;

/// The governor's decisions, without threads or clocks: phase times come
/// in through `record`, so tests drive it with made-up durations.
pub(super) struct Chooser {
    /// Candidate widths, ascending, distinct.
    widths: Vec<usize>,
    /// Index in `widths` of the width phases run on between probes.
    current: usize,
    /// The window being filled.
    window: Sample,
    /// During a probe: the widths' indices, one per window, and how many
    /// windows of it are done.
    probe: Option<(Vec<usize>, usize)>,
    /// What each candidate did in the current probe.
    probed: Vec<Sample>,
    /// Windows left before the next probe, and how many the last probe
    /// granted (doubled each time a probe confirms the choice).
    exploit_left: u32,
    exploit_len: u32,
}

#[derive(Clone, Copy, Default)]
struct Sample {
    time: Duration,
    chunks: u64,
    waited: Duration,
}

impl Sample {
    fn add(&mut self, other: Sample) {
        self.time += other.time;
        self.chunks += other.chunks;
        self.waited += other.waited;
    }
    fn time_per_chunk_s(&self) -> f64 {
        self.time.as_secs_f64() / self.chunks.max(1) as f64
    }
}

impl Chooser {
    pub(super) fn new(threads: usize, cpus: usize) -> Chooser {
        let mut widths = vec![1, cpus.clamp(1, threads.max(1)), threads.max(1)];
        widths.dedup();
        Chooser {
            current: widths.len() - 1,
            probed: vec![Sample::default(); widths.len()],
            widths,
            window: Sample::default(),
            probe: None,
            // The first probe comes soon: the host's load is unknown.
            exploit_left: EXPLOIT_MIN,
            exploit_len: EXPLOIT_MIN,
        }
    }

    pub(super) fn width(&self) -> usize {
        match &self.probe {
            Some((order, done)) => self.widths[order[*done]],
            None => self.widths[self.current],
        }
    }

    pub(super) fn record(&mut self, phase: Duration, chunks: u64, waited: Duration) {
        if self.widths.len() == 1 {
            return;
        }
        self.window.add(Sample { time: phase, chunks, waited });
        if self.window.time >= WINDOW {
            let w = std::mem::take(&mut self.window);
            self.close_window(w);
        }
    }

    fn close_window(&mut self, w: Sample) {
        if let Some((order, done)) = &mut self.probe {
            self.probed[order[*done]].add(w);
            *done += 1;
            if *done == order.len() {
                self.decide();
            }
            return;
        }
        // A caller that waits for over half of the team's phases does half
        // the work in the other half, at best what it would do alone: the
        // load has changed, so the next probe comes sooner.
        if self.widths[self.current] > 1 && w.waited * 2 > w.time {
            self.exploit_len = EXPLOIT_MIN;
            self.exploit_left = self.exploit_left.min(EXPLOIT_MIN);
        }
        self.exploit_left = self.exploit_left.saturating_sub(1);
        if self.exploit_left == 0 {
            let n = self.widths.len();
            let order = (0..n).chain((0..n).rev()).collect();
            self.probed.iter_mut().for_each(|s| *s = Sample::default());
            self.probe = Some((order, 0));
        }
    }

    /// Ends a probe: keeps the current width unless another was faster per
    /// chunk by `SWITCH_MARGIN`, and waits longer for the next probe each
    /// time the choice holds.
    fn decide(&mut self) {
        self.probe = None;
        let t = |i: usize| self.probed[i].time_per_chunk_s();
        let best = (0..self.widths.len()).min_by(|&a, &b| t(a).total_cmp(&t(b))).unwrap_or(self.current);
        if best != self.current && t(best) * (1.0 + SWITCH_MARGIN) < t(self.current) {
            self.current = best;
            self.exploit_len = EXPLOIT_MIN;
        } else {
            self.exploit_len = (self.exploit_len * 2).min(EXPLOIT_MAX);
        }
        self.exploit_left = self.exploit_len;
    }
}

#[cfg(test)]
#[path = "governor_tests.rs"]
mod tests;
