//! Which kernels a simulation runs, and why.
//!
//! Every kernel of one job gives the same bits (see `search`), so the choice
//! is free to follow speed alone, and is made in two stages. Before the
//! first step `Simulation` times each available contact search on the
//! run's own neighbour list, alternating them round by round (which also
//! checks that each finds the scalar search's pairs), and starts with the
//! one with the lowest median. Then, over the run's first few hundred
//! steps, it runs whole steps with each in turn, in blocks, and keeps the
//! one whose blocks have the lowest median time per particle-step: a
//! step's cost also holds what the search alone does not show, such as the
//! packed kernel's extra copy of the positions, which decides whether a
//! long cell's state fits the host's L2 (BENCHMARKS.md, "cachegrind").
//! The choice is reported in `run --json` (`kernels`), in the log's `run`
//! metadata (the first stage, with the trial to come) and in its `run_end`
//! metadata (both).

use super::forces::{ContactScratch, search_rows};
use super::parallel;
use super::search::{self, ContactSearch, Packed, SearchView};
use serde::Serialize;
use std::time::{Duration, Instant};

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KernelRequest {
    /// Time the available kernels and keep the fastest.
    #[default]
    Auto,
    /// This contact search, whatever the timing.
    ContactSearch(ContactSearch),
}

impl KernelRequest {
    /// `auto` or a contact-search kernel's name.
    pub fn parse(s: &str) -> Result<Self, String> {
        if s == "auto" {
            return Ok(KernelRequest::Auto);
        }
        let names: Vec<&str> = ContactSearch::ALL.iter().map(|k| k.name()).collect();
        let k = ContactSearch::from_name(s).ok_or_else(|| format!("unknown contact search '{s}' (auto, {})", names.join(", ")))?;
        if !k.available() {
            return Err(format!("the {k} contact search needs AVX2, which this CPU lacks (use auto or scalar)"));
        }
        Ok(KernelRequest::ContactSearch(k))
    }
}

/// One candidate's trial.
#[derive(Debug, Clone, Serialize)]
pub struct KernelTrial {
    pub kernel: String,
    /// Median over the rounds of the time for the whole list, per entry, ns.
    pub ns_per_entry: f64,
    pub rounds: usize,
}

/// One candidate's blocks of whole steps.
#[derive(Debug, Clone, Serialize)]
pub struct StepTrialRow {
    pub kernel: String,
    /// Median over its blocks of the time per particle-step, ns.
    pub ns_per_particle_step: f64,
    pub blocks: usize,
}

/// The kernels chosen, with the evidence.
#[derive(Debug, Clone, Serialize)]
pub struct Kernels {
    /// The contact search (`scalar`, `gather-avx2`, `packed-avx2`).
    pub contact_search: String,
    /// How it was chosen: `timing`, `requested`, `only one available`, or
    /// `no list entries to time`.
    pub chosen_by: String,
    /// The streaming loops (kick, drift, gravity): compiled for AVX2 and
    /// for any x86-64 (`multiversion`), the AVX2 copy used where present.
    pub streaming: String,
    /// The trial of every candidate, fastest first (empty unless timed).
    pub trial: Vec<KernelTrial>,
    /// The neighbour-list entries each trial round searched.
    pub trial_entries: usize,
    /// The whole-step trial, fastest first: empty until it is over, and
    /// for runs too short for it (then `step_trial_steps` is 0).
    pub step_trial: Vec<StepTrialRow>,
    /// The steps the whole-step trial takes (or took).
    pub step_trial_steps: u64,
}

impl Kernels {
    pub fn new(contact_search: ContactSearch, chosen_by: &str) -> Self {
        Kernels {
            contact_search: contact_search.name().into(),
            chosen_by: chosen_by.into(),
            streaming: streaming_kernels().into(),
            trial: Vec::new(),
            trial_entries: 0,
            step_trial: Vec::new(),
            step_trial_steps: 0,
        }
    }

    /// The fastest candidate by median round time (ties: the earlier
    /// candidate), and the report. `rounds[c]` holds candidate c's times.
    pub fn from_trial(candidates: &[ContactSearch], rounds: &[Vec<Duration>], entries: usize) -> (ContactSearch, Kernels) {
        assert!(!candidates.is_empty() && candidates.len() == rounds.len());
        let mut rows: Vec<(ContactSearch, f64, usize)> = candidates.iter().zip(rounds).map(|(&k, t)| (k, median_s(t), t.len())).collect();
        // A stable sort keeps the preference order among equal times.
        rows.sort_by(|a, b| a.1.total_cmp(&b.1));
        let best = rows[0].0;
        let mut k = Kernels::new(best, "timing");
        k.trial_entries = entries;
        k.trial = rows
            .iter()
            .map(|&(kernel, t, n)| KernelTrial { kernel: kernel.name().into(), ns_per_entry: t * 1e9 / entries.max(1) as f64, rounds: n })
            .collect();
        (best, k)
    }

    /// One line for the log's `run` metadata and for people.
    pub fn summary(&self) -> String {
        let mut s = format!("contact_search={} ({}), streaming={}", self.contact_search, self.chosen_by, self.streaming);
        if !self.trial.is_empty() {
            let t: Vec<String> = self.trial.iter().map(|t| format!("{} {:.2}", t.kernel, t.ns_per_entry)).collect();
            s += &format!("; ns per entry over {} entries: {}", self.trial_entries, t.join(", "));
        }
        if !self.step_trial.is_empty() {
            let t: Vec<String> = self.step_trial.iter().map(|t| format!("{} {:.2}", t.kernel, t.ns_per_particle_step)).collect();
            s += &format!("; whole steps, ns per particle-step over the first {} steps: {}", self.step_trial_steps, t.join(", "));
        } else if self.step_trial_steps > 0 {
            s += &format!("; then whole steps with each, over the first {} steps (the choice in run_end)", self.step_trial_steps);
        }
        s
    }
}

/// The median of `t`, s (infinite for none).
fn median_s(t: &[Duration]) -> f64 {
    let mut s: Vec<f64> = t.iter().map(|d| d.as_secs_f64()).collect();
    s.sort_by(f64::total_cmp);
    if s.is_empty() { f64::INFINITY } else { s[s.len() / 2] }
}

/// What one step of the whole-step trial leads to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TrialTick {
    /// The block goes on.
    InBlock,
    /// The block is over: the next one runs this kernel.
    Next(ContactSearch),
    /// The last block is over.
    Done,
}

/// The whole-step trial under way: block b runs candidate
/// `(b % k + b / k) % k` of k, so that each round rotates the order.
#[derive(Debug, Clone)]
pub(super) struct StepTrial {
    /// In the first stage's order, fastest first.
    candidates: Vec<ContactSearch>,
    block_steps: u64,
    rounds: usize,
    /// Per candidate: the time of each of its blocks.
    times: Vec<Vec<Duration>>,
    block: usize,
    in_block: u64,
    elapsed: Duration,
}

impl StepTrial {
    /// Blocks of about `PARTICLE_STEPS_PER_BLOCK` particle-steps (about
    /// 10 ms, long enough to hold several neighbour rebuilds, whose share
    /// would otherwise decide), between 5 and 200 steps, `ROUNDS` per
    /// candidate.
    const PARTICLE_STEPS_PER_BLOCK: u64 = 1_000_000;
    const ROUNDS: usize = 7;

    fn new(candidates: Vec<ContactSearch>, n_particles: usize) -> Self {
        let block_steps = Self::PARTICLE_STEPS_PER_BLOCK.div_ceil(n_particles.max(1) as u64).clamp(5, 200);
        let k = candidates.len();
        StepTrial { candidates, block_steps, rounds: Self::ROUNDS, times: vec![Vec::new(); k], block: 0, in_block: 0, elapsed: Duration::ZERO }
    }

    fn steps(&self) -> u64 {
        self.block_steps * (self.rounds * self.candidates.len()) as u64
    }

    fn steps_done(&self) -> u64 {
        self.block as u64 * self.block_steps + self.in_block
    }

    fn candidate(&self, block: usize) -> usize {
        let k = self.candidates.len();
        (block % k + block / k) % k
    }

    /// Counts one step of `took`.
    fn tick(&mut self, took: Duration) -> TrialTick {
        self.elapsed += took;
        self.in_block += 1;
        if self.in_block < self.block_steps {
            return TrialTick::InBlock;
        }
        let c = self.candidate(self.block);
        self.times[c].push(self.elapsed);
        (self.in_block, self.elapsed) = (0, Duration::ZERO);
        self.block += 1;
        if self.block == self.rounds * self.candidates.len() {
            return TrialTick::Done;
        }
        TrialTick::Next(self.candidates[self.candidate(self.block)])
    }

    /// The fastest candidate by median block time (ties: the earlier
    /// one), and the rows of the report.
    fn result(&self, n_particles: usize) -> (ContactSearch, Vec<StepTrialRow>) {
        let per = 1e9 / (self.block_steps as f64 * n_particles.max(1) as f64);
        let mut rows: Vec<(ContactSearch, f64, usize)> = self.candidates.iter().zip(&self.times).map(|(&k, t)| (k, median_s(t), t.len())).collect();
        // A stable sort keeps the first stage's order among equal times.
        rows.sort_by(|a, b| a.1.total_cmp(&b.1));
        let report = rows.iter().map(|&(k, t, n)| StepTrialRow { kernel: k.name().into(), ns_per_particle_step: t * per, blocks: n }).collect();
        (rows[0].0, report)
    }
}

/// The instruction set of the `multiversion` loops on this CPU.
pub fn streaming_kernels() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        return "avx2";
    }
    "portable"
}

/// The choice itself: the trial runs on the simulation's own list.
impl super::Simulation {
    /// The kernels in use and how they were chosen.
    pub fn kernels(&self) -> &Kernels {
        &self.ws.kernels
    }

    /// Steps left in the whole-step trial of the contact searches (0 once
    /// the choice is made, or when there is none).
    pub fn kernel_trial_steps_left(&self) -> u64 {
        self.ws.step_trial.as_ref().map_or(0, |t| t.steps() - t.steps_done())
    }

    /// Chooses the contact search: the one requested, or with `Auto` the
    /// fastest of the available ones, timed on the current neighbour list
    /// (each searches the whole list, round by round in rotating order,
    /// until every one has run `TRIAL_MIN_ROUNDS` rounds and the trial
    /// `TRIAL_BUDGET`, or `TRIAL_MAX_ROUNDS` rounds). Every kernel finds the
    /// same pairs, so the trajectory does not depend on the choice; the
    /// trial also checks that on this list and refuses a kernel that
    /// disagrees with the scalar one. With `Auto`, in a run at least ten
    /// times longer than it, the whole-step trial follows (`StepTrial`,
    /// counted by `step_trial_tick` after every step), and its fastest
    /// kernel replaces the first stage's.
    pub fn set_kernels(&mut self, request: KernelRequest) {
        const TRIAL_MIN_ROUNDS: usize = 5;
        const TRIAL_MAX_ROUNDS: usize = 200;
        const TRIAL_BUDGET: Duration = Duration::from_millis(10);
        let candidates: Vec<ContactSearch> = ContactSearch::ALL.into_iter().filter(|k| k.available()).collect();
        let (kernel, mut report) = match request {
            KernelRequest::ContactSearch(k) => (k, Kernels::new(k, "requested")),
            KernelRequest::Auto if candidates.len() == 1 => (candidates[0], Kernels::new(candidates[0], "only one available")),
            KernelRequest::Auto => {
                let entries: usize = self.ws.neighbours.chunks.iter().map(|c| c.idx.len()).sum();
                if entries == 0 {
                    (candidates[0], Kernels::new(candidates[0], "no list entries to time"))
                } else {
                    self.time_contact_searches(&candidates, entries, TRIAL_MIN_ROUNDS, TRIAL_MAX_ROUNDS, TRIAL_BUDGET)
                }
            }
        };
        self.ws.step_trial = None;
        if request == KernelRequest::Auto && report.trial.len() > 1 {
            // The first stage's order, fastest first, of the kernels that
            // agreed with the scalar search.
            let order: Vec<ContactSearch> = report.trial.iter().filter_map(|t| ContactSearch::from_name(&t.kernel)).collect();
            let trial = StepTrial::new(order, self.state.particles.len());
            // Only where the run is long enough for the trial to be a
            // small part of it.
            if self.cfg.steps_total.saturating_sub(self.state.step) >= 10 * trial.steps() {
                report.step_trial_steps = trial.steps();
                self.ws.step_trial = Some(trial);
            }
        }
        self.ws.kernels = report;
        self.use_contact_search(kernel);
        if !kernel.needs_packed() {
            self.ws.packed = Vec::new();
        }
    }

    /// Switches the contact search, packing the positions for the packed
    /// one (the state is whole, or half a step ahead inside a batch: either
    /// way the positions the next force pass reads).
    fn use_contact_search(&mut self, kernel: ContactSearch) {
        let was = self.ws.search_kernel;
        self.ws.search_kernel = kernel;
        if kernel.needs_packed() && (!was.needs_packed() || self.ws.packed.len() != self.state.particles.len()) {
            self.pack_all();
        }
    }

    /// After each step of the whole-step trial: counts the step's time
    /// (neighbour phase and force pass) to the kernel that ran it, moves to
    /// the next block's kernel, and at the end keeps the fastest.
    pub(super) fn step_trial_tick(&mut self, took: Duration) {
        let Some(trial) = self.ws.step_trial.as_mut() else { return };
        match trial.tick(took) {
            TrialTick::InBlock => {}
            TrialTick::Next(next) => self.use_contact_search(next),
            TrialTick::Done => {
                let (best, rows) = trial.result(self.state.particles.len());
                self.ws.step_trial = None;
                self.ws.kernels.contact_search = best.name().into();
                self.ws.kernels.step_trial = rows;
                self.use_contact_search(best);
                if !best.needs_packed() {
                    self.ws.packed = Vec::new();
                }
            }
        }
    }

    /// Packs every position into the workspace's copy.
    fn pack_all(&mut self) {
        let p = &self.state.particles;
        self.ws.packed.resize(p.len(), Packed::default());
        search::pack([&p.x, &p.y, &p.z], &mut self.ws.packed);
    }

    fn time_contact_searches(
        &mut self,
        candidates: &[ContactSearch],
        entries: usize,
        min_rounds: usize,
        max_rounds: usize,
        budget: Duration,
    ) -> (ContactSearch, Kernels) {
        // The trial fills the workspace's packed copy, which the packed
        // kernel keeps if it wins.
        self.pack_all();
        let p = &self.state.particles;
        let n = p.len();
        let packed = &self.ws.packed;
        let nl = &self.ws.neighbours;
        let (geom, d) = (&self.geom, self.cfg.diameter_m);
        let mut scratch = ContactScratch::default();
        // Called with each chunk's index and found entries, where given.
        type Each<'e> = Option<&'e mut dyn FnMut(usize, &[u32])>;
        let search_all = |k: ContactSearch, scratch: &mut ContactScratch, mut each: Each| {
            for (c, rows) in nl.chunks.iter().enumerate() {
                let base = c * parallel::CHUNK;
                let view = base..parallel::chunk_range(rows.reach as usize, n).end;
                let pos = [&p.x[view.clone()], &p.y[view.clone()], &p.z[view.clone()]];
                let found = search_rows(k, geom, d, SearchView { pos, packed: &packed[view] }, rows, base, scratch);
                if let Some(f) = each.as_mut() {
                    f(c, scratch.found_entries(found));
                }
            }
        };
        // The scalar kernel's entries, against which the others are checked.
        let mut reference: Vec<Vec<u32>> = vec![Vec::new(); nl.chunks.len()];
        search_all(ContactSearch::Scalar, &mut scratch, Some(&mut |c, f| reference[c] = f.to_vec()));
        let mut agree: Vec<ContactSearch> = Vec::new();
        for &k in candidates {
            let mut same = true;
            search_all(k, &mut scratch, Some(&mut |c, f| same &= f == &reference[c][..]));
            if same {
                agree.push(k);
            }
        }
        let mut rounds: Vec<Vec<Duration>> = vec![Vec::new(); agree.len()];
        let started = Instant::now();
        for round in 0..max_rounds {
            for o in 0..agree.len() {
                let c = (o + round) % agree.len();
                let t = Instant::now();
                search_all(agree[c], &mut scratch, None);
                rounds[c].push(t.elapsed());
            }
            if round + 1 >= min_rounds && started.elapsed() >= budget {
                break;
            }
        }
        let (best, mut report) = Kernels::from_trial(&agree, &rounds, entries);
        for k in candidates.iter().filter(|k| !agree.contains(k)) {
            report.chosen_by += &format!("; {k} refused: it disagreed with the scalar search");
        }
        (best, report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lowest_median_wins_and_ties_keep_the_preference() {
        let ms = |v: &[u64]| v.iter().map(|&m| Duration::from_micros(m)).collect::<Vec<_>>();
        let c = [ContactSearch::PackedAvx2, ContactSearch::GatherAvx2, ContactSearch::Scalar];
        // One slow outlier round does not decide.
        let (best, k) = Kernels::from_trial(&c, &[ms(&[30, 31, 900]), ms(&[20, 21, 22]), ms(&[40, 41, 42])], 1000);
        assert_eq!(best, ContactSearch::GatherAvx2);
        assert_eq!(k.trial[0].kernel, "gather-avx2");
        assert!((k.trial[0].ns_per_entry - 21.0).abs() < 1e-9, "{}", k.trial[0].ns_per_entry);
        let (best, _) = Kernels::from_trial(&c, &[ms(&[5]), ms(&[5]), ms(&[5])], 10);
        assert_eq!(best, ContactSearch::PackedAvx2);
        assert!(k.summary().contains("contact_search=gather-avx2 (timing)"));
    }

    #[test]
    fn the_step_trial_rotates_the_candidates_and_keeps_the_fastest_median() {
        let c = vec![ContactSearch::PackedAvx2, ContactSearch::GatherAvx2, ContactSearch::Scalar];
        let mut t = StepTrial::new(c.clone(), 1002);
        assert_eq!(t.block_steps, 200, "1e6 particle-steps, at most 200 steps");
        assert_eq!(StepTrial::new(c.clone(), 23_053).block_steps, 44);
        assert_eq!(StepTrial::new(c.clone(), 230_000).block_steps, 5, "at least 5 steps");
        assert_eq!(t.steps(), 200 * 7 * 3);
        // Rounds rotate the order: 0 1 2, 1 2 0, 2 0 1, ...
        let order: Vec<usize> = (0..9).map(|b| t.candidate(b)).collect();
        assert_eq!(order, [0, 1, 2, 1, 2, 0, 2, 0, 1]);
        // Gather's steps take 1 µs, packed's 2 µs, scalar's 3 µs, but one
        // of gather's blocks is slowed 100× (a busy host): the median decides.
        let us = [2u64, 1, 3];
        let mut switches = Vec::new();
        let mut steps = 0;
        loop {
            let (b, k) = (t.block, t.candidate(t.block));
            let slow = if k == 1 && b == 1 { 100 } else { 1 };
            steps += 1;
            match t.tick(Duration::from_micros(us[k] * slow)) {
                TrialTick::InBlock => {}
                TrialTick::Next(next) => switches.push(next),
                TrialTick::Done => break,
            }
        }
        assert_eq!(steps, t.steps());
        assert_eq!(switches.len(), 7 * 3 - 1);
        assert_eq!(switches[..3], [ContactSearch::GatherAvx2, ContactSearch::Scalar, ContactSearch::GatherAvx2]);
        let (best, rows) = t.result(1002);
        assert_eq!(best, ContactSearch::GatherAvx2);
        assert_eq!(rows.iter().map(|r| r.kernel.as_str()).collect::<Vec<_>>(), ["gather-avx2", "packed-avx2", "scalar"]);
        assert!((rows[0].ns_per_particle_step - 1000.0 / 1002.0).abs() < 1e-9, "{}", rows[0].ns_per_particle_step);
        assert!(rows.iter().all(|r| r.blocks == 7));
    }

    #[test]
    fn requests_parse_or_name_the_problem() {
        assert_eq!(KernelRequest::parse("auto"), Ok(KernelRequest::Auto));
        assert_eq!(KernelRequest::parse("scalar"), Ok(KernelRequest::ContactSearch(ContactSearch::Scalar)));
        let e = KernelRequest::parse("fast").unwrap_err();
        assert!(e.contains("unknown contact search 'fast'") && e.contains("packed-avx2"), "{e}");
    }
}
