//! What happens when in a run, stated once: like a LAMMPS fix's `nevery`,
//! every action has an interval in steps (the event engine's steps are
//! observations), and the run loop asks the schedule both how long a batch
//! of steps may be and what is due at its end.

use crate::config::RunConfig;
use crate::record::{Recorder, Sink};

/// Intervals in steps; 0 means never.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    /// The last step of the run.
    pub end_step: u64,
    /// Observers read the particles (always at a window's end too).
    pub observe_every: u64,
    /// A window ends: /pressure, /density, /interface and /stats are
    /// written, and a checkpoint may be (the hooks decide whether one is due).
    pub window_every: u64,
    /// /particles.
    pub snapshot_every: u64,
    /// /wall (and the viewer's /plates from it).
    pub wall_every: u64,
    /// The viewer's /scene.
    pub scene_every: u64,
    /// The recorder's clock is read, closing the chunk when the flush
    /// interval has passed. Reading it costs little, but not nothing for
    /// tiny systems stepped millions of times a second.
    pub flush_every: u64,
    /// Progress is reported (a thousand times a run).
    pub progress_every: u64,
}

/// What is due at one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Due {
    pub observe: bool,
    pub window_end: bool,
    pub snapshot: bool,
    pub wall: bool,
    pub scene: bool,
}

/// Steps between two readings of the recorder's clock in the soft engine:
/// cheap for tiny systems, and a fraction of the flush interval for big ones.
pub const FLUSH_CHECK_EVERY_STEPS: u64 = 64;

fn hits(every: u64, step: u64) -> bool {
    every > 0 && step.is_multiple_of(every)
}

/// The first multiple of `every` after `step`, or never.
fn next_multiple(every: u64, step: u64) -> u64 {
    step.checked_div(every).map_or(u64::MAX, |k| (k + 1) * every)
}

impl Schedule {
    /// The schedule of `cfg` recorded into `rec`. A recorder without the
    /// profiles (`--record minimal`) needs /stats only, so it observes 8
    /// times a window instead of every `observe_every_steps`; snapshots are
    /// taken only when /particles is recorded. The live view (`run --live`)
    /// has no interval here: it is handed what the recorder writes, thinned
    /// by wall time in its sink.
    pub(crate) fn for_run<S: Sink>(cfg: &RunConfig, rec: &Recorder<S>) -> Schedule {
        let observe_every = if rec.wants_profiles() {
            cfg.observe_every_steps
        } else {
            (cfg.steps_per_window / 8).max(cfg.observe_every_steps)
        };
        Schedule {
            end_step: cfg.steps_total,
            observe_every,
            window_every: cfg.steps_per_window,
            snapshot_every: if rec.wants_particles() { cfg.snapshot_every_steps } else { 0 },
            wall_every: cfg.wall_every_steps,
            scene_every: rec.scene_every_steps(),
            flush_every: FLUSH_CHECK_EVERY_STEPS,
            progress_every: (cfg.steps_total / 1000).max(1),
        }
    }

    /// What is due after `step`.
    pub fn due(&self, step: u64) -> Due {
        let window_end = hits(self.window_every, step);
        Due {
            observe: window_end || hits(self.observe_every, step),
            window_end,
            snapshot: hits(self.snapshot_every, step),
            wall: hits(self.wall_every, step),
            scene: hits(self.scene_every, step),
        }
    }

    /// The first step after `step` at which something reads the particles
    /// or writes a message: where a batch of steps must end.
    pub(crate) fn next_stop(&self, step: u64) -> u64 {
        [self.observe_every, self.window_every, self.snapshot_every, self.wall_every, self.scene_every]
            .into_iter()
            .map(|every| next_multiple(every, step))
            .fold(self.end_step, u64::min)
    }

    /// Whether the recorder's clock is read after a batch from `from` to `to`.
    pub(crate) fn flush_due(&self, from: u64, to: u64) -> bool {
        to / self.flush_every != from / self.flush_every
    }

    /// Whether progress is reported after a batch from `from` to `to`.
    pub(crate) fn progress_due(&self, from: u64, to: u64) -> bool {
        to / self.progress_every != from / self.progress_every
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule() -> Schedule {
        Schedule { end_step: 1000, observe_every: 10, window_every: 100, snapshot_every: 250, wall_every: 0, scene_every: 35, flush_every: 64, progress_every: 1 }
    }

    /// The batch ends where the step-by-step test of every interval first
    /// finds something due.
    #[test]
    fn next_stop_is_the_first_step_with_something_due() {
        let s = schedule();
        for from in 0..s.end_step {
            let mut stop = from + 1;
            while stop < s.end_step && s.due(stop) == Due::default() {
                stop += 1;
            }
            assert_eq!(s.next_stop(from), stop, "from step {from}");
        }
    }

    #[test]
    fn due_names_each_action() {
        let s = schedule();
        assert_eq!(s.due(100), Due { observe: true, window_end: true, snapshot: false, wall: false, scene: false });
        assert_eq!(s.due(250), Due { observe: true, window_end: false, snapshot: true, wall: false, scene: false });
        assert_eq!(s.due(35), Due { scene: true, ..Due::default() });
        assert_eq!(s.due(7), Due::default());
        assert!(s.flush_due(63, 64) && !s.flush_due(64, 127));
    }
}
