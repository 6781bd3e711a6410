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
    /// `GRANLOG_TEAM_TRACE` set: every probe's timings and decision go to
    /// stderr, to see what the governor does on a host.
    trace: bool,
}

impl Governor {
    /// A governor for a team of `threads` threads in a process that may
    /// run on `cpus` CPUs (its affinity set).
    pub fn new(threads: usize, cpus: usize) -> Governor {
        let trace = std::env::var_os("GRANLOG_TEAM_TRACE").is_some_and(|v| !v.is_empty());
        Governor { chooser: std::sync::Mutex::new(Chooser::new(threads, cpus)), trace }
    }

    /// How many threads run the next phase (1: the caller alone).
    pub fn width(&self) -> usize {
        self.lock().width()
    }

    /// A phase of `chunks` chunks took `phase`, of which the caller spent
    /// `waited` waiting for other threads. Only `comparable` phases feed the
    /// comparison of widths: phases of one kind that recur with the same
    /// work (the force pass, every step), so that time per chunk compares
    /// like with like. The others (the neighbour rebuild's passes, one step
    /// in ~100: a permutation's chunk costs a fraction of a force chunk, a
    /// part of the cell sort, which scans every particle and counts as one
    /// chunk, many times one) would make a window's time per chunk depend
    /// on whether a rebuild fell in it, and favour the width it fell on.
    pub fn record(&self, phase: Duration, chunks: usize, waited: Duration, comparable: bool) {
        let probe = self.lock().record(phase, chunks as u64, waited, comparable);
        if let Some(p) = probe.filter(|_| self.trace) {
            let times: Vec<String> = p.time_per_chunk_us.iter().zip(&p.widths).map(|(t, w)| format!("{w} threads {t:.3} us/chunk")).collect();
            eprintln!("granlog team: probe {}: {}; {} -> {} threads", p.probes, times.join(", "), p.from, p.to);
        }
    }

    /// What the governor has done since the team started.
    pub fn stats(&self) -> TeamStats {
        self.lock().stats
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
/// What a probe may cost, as a share of the windows until the next one,
/// when the choice was not clear (another width within `SWITCH_MARGIN`).
/// A probe's cost is its windows on widths slower than the chosen one;
/// two widths about as fast cost nothing to compare again, so an unclear
/// choice is re-checked as often as this allows instead of being held
/// twice as long at every probe, as a clear one is. When ties doubled the
/// wait too, a run on a shared 2-CPU host that went solo at its first
/// probe stayed solo for 2054 of its 2211 windows (BENCHMARKS.md).
pub(super) const PROBE_COST: f64 = 0.01;

/// What the team's phases did on one width since the team started.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct WidthStats {
    /// The width: how many threads ran these phases.
    pub threads: usize,
    /// Windows closed on this width, and how many of them in probes.
    pub windows: u64,
    pub probe_windows: u64,
    pub phases: u64,
    pub chunks: u64,
    /// Wall time of these phases, and of it what the caller spent waiting
    /// for other threads.
    pub phase_s: f64,
    pub caller_waited_s: f64,
}

/// The governor's counters, reported in `run --json`'s `timings.team`:
/// where its phases ran and what the probes cost.
#[derive(Debug, Clone, Copy, Default)]
pub struct TeamStats {
    /// The team's threads and the CPUs of the process's affinity set.
    pub threads: usize,
    pub cpus: usize,
    /// Probes finished, and how many of them changed the width.
    pub probes: u64,
    pub switches: u64,
    /// Per candidate width (the first `n_widths`).
    pub by_width: [WidthStats; 3],
    pub n_widths: usize,
    /// How often a thread parked (and was woken or timed out) on each of
    /// the team's bells: the next phase, a wait inside a phase, and a
    /// left-out helper's wait to be taken in (see `team.rs`).
    pub parks: [u64; 3],
}

impl serde::Serialize for TeamStats {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut s = serializer.serialize_struct("TeamStats", 8)?;
        s.serialize_field("threads", &self.threads)?;
        s.serialize_field("cpus", &self.cpus)?;
        s.serialize_field("probes", &self.probes)?;
        s.serialize_field("switches", &self.switches)?;
        s.serialize_field("by_width", &self.by_width[..self.n_widths])?;
        s.serialize_field("phase_parks", &self.parks[0])?;
        s.serialize_field("stage_parks", &self.parks[1])?;
        s.serialize_field("roster_parks", &self.parks[2])?;
        s.end()
    }
}

/// A probe's outcome, for the trace.
pub(super) struct ProbeOutcome {
    pub(super) probes: u64,
    pub(super) widths: Vec<usize>,
    pub(super) time_per_chunk_us: Vec<f64>,
    pub(super) from: usize,
    pub(super) to: usize,
}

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
    pub(super) stats: TeamStats,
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
        let fit = cpus.clamp(1, threads.max(1));
        let mut widths = vec![1, fit, threads.max(1)];
        widths.dedup();
        let mut stats = TeamStats { threads, cpus, n_widths: widths.len(), ..TeamStats::default() };
        for (s, &w) in stats.by_width.iter_mut().zip(&widths) {
            s.threads = w;
        }
        Chooser {
            stats,
            // As many threads as CPUs: more cannot all run at once, so
            // they start only if a probe finds them faster.
            current: widths.iter().position(|&w| w == fit).unwrap_or(0),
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
        self.widths[self.width_index()]
    }

    fn width_index(&self) -> usize {
        match &self.probe {
            Some((order, done)) => order[*done],
            None => self.current,
        }
    }

    /// Counts a phase that ran on `width()` and, if `comparable`, adds it
    /// to the window (see `Governor::record`); returns what a probe found
    /// when this phase ended one.
    pub(super) fn record(&mut self, phase: Duration, chunks: u64, waited: Duration, comparable: bool) -> Option<ProbeOutcome> {
        let s = &mut self.stats.by_width[self.width_index()];
        s.phases += 1;
        s.chunks += chunks;
        s.phase_s += phase.as_secs_f64();
        s.caller_waited_s += waited.as_secs_f64();
        if self.widths.len() == 1 || !comparable {
            return None;
        }
        self.window.add(Sample { time: phase, chunks, waited });
        if self.window.time >= WINDOW {
            let w = std::mem::take(&mut self.window);
            return self.close_window(w);
        }
        None
    }

    fn close_window(&mut self, w: Sample) -> Option<ProbeOutcome> {
        let s = &mut self.stats.by_width[self.width_index()];
        s.windows += 1;
        if let Some((order, done)) = &mut self.probe {
            s.probe_windows += 1;
            self.probed[order[*done]].add(w);
            *done += 1;
            if *done == order.len() {
                return Some(self.decide());
            }
            return None;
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
        None
    }

    /// Ends a probe: keeps the current width unless another was faster per
    /// chunk by `SWITCH_MARGIN`. A choice that beat every other width by the
    /// margin waits twice as long for the next probe; one that did not
    /// waits only as long as keeps the probes' cost within `PROBE_COST`.
    fn decide(&mut self) -> ProbeOutcome {
        self.probe = None;
        let t = |i: usize| self.probed[i].time_per_chunk_s();
        let n = self.widths.len();
        let best = (0..n).min_by(|&a, &b| t(a).total_cmp(&t(b))).unwrap_or(self.current);
        let from = self.widths[self.current];
        self.stats.probes += 1;
        if best != self.current && t(best) * (1.0 + SWITCH_MARGIN) < t(self.current) {
            self.current = best;
            self.exploit_len = EXPLOIT_MIN;
            self.stats.switches += 1;
        } else {
            let cur = t(self.current);
            let doubled = (self.exploit_len * 2).min(EXPLOIT_MAX);
            if (0..n).all(|i| i == self.current || cur * (1.0 + SWITCH_MARGIN) < t(i)) {
                self.exploit_len = doubled;
            } else {
                // Each probe runs 2 windows on each other width.
                let excess: f64 = (0..n).filter(|&i| i != self.current).map(|i| 2.0 * (t(i) / cur.max(1e-15) - 1.0).max(0.0)).sum();
                let affordable = (excess / PROBE_COST).ceil().min(f64::from(EXPLOIT_MAX)) as u32;
                self.exploit_len = doubled.min(affordable).max(EXPLOIT_MIN);
            }
        }
        self.exploit_left = self.exploit_len;
        let time_per_chunk_us = (0..self.widths.len()).map(|i| t(i) * 1e6).collect();
        ProbeOutcome { probes: self.stats.probes, widths: self.widths.clone(), time_per_chunk_us, from, to: self.widths[self.current] }
    }
}

#[cfg(test)]
#[path = "governor_tests.rs"]
mod tests;
