//! Whether a phase runs on the team or on its caller alone (see `Governor`).

use std::time::{Duration, Instant};

/// Decides, from what the caller spends waiting, whether the team is worth
/// its threads just now.
///
/// On a host with more runnable threads than CPUs, a helper that loses its
/// core while it holds a chunk stops the phase until the OS gives the core
/// back, which can take many time slices. Two threads that each get their
/// fair share then run slower than one thread that never waits. With two
/// threads, the team beats its caller alone while the caller waits for less
/// than half of a phase: it did half the work in the other half. So over
/// each window of `WINDOW` of phases the caller's waits are summed, and if
/// they pass half, the next phases run on the caller alone for a while
/// (`SOLO_MIN`, doubled after each window that fails again, up to
/// `SOLO_MAX`), then the team is tried again. Which thread runs a chunk
/// changes no result, so neither does this.
pub struct Governor {
    state: std::sync::Mutex<State>,
}

struct State {
    phases: Duration,
    waited: Duration,
    solo_until: Option<Instant>,
    solo_for: Duration,
}

const WINDOW: Duration = Duration::from_millis(2);
const SOLO_MIN: Duration = Duration::from_millis(10);
const SOLO_MAX: Duration = Duration::from_millis(640);

impl Default for Governor {
    fn default() -> Self {
        Governor { state: std::sync::Mutex::new(State { phases: Duration::ZERO, waited: Duration::ZERO, solo_until: None, solo_for: SOLO_MIN }) }
    }
}

impl Governor {
    /// Whether the next phase runs on the caller alone.
    pub fn solo(&self) -> bool {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        match s.solo_until {
            Some(until) if Instant::now() < until => true,
            Some(_) => {
                s.solo_until = None;
                false
            }
            None => false,
        }
    }

    /// A phase on the team took `phase`, of which the caller waited `waited`.
    pub fn record(&self, phase: Duration, waited: Duration) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        s.phases += phase;
        s.waited += waited;
        if s.phases < WINDOW {
            return;
        }
        if s.waited * 2 > s.phases {
            s.solo_until = Some(Instant::now() + s.solo_for);
            s.solo_for = (s.solo_for * 2).min(SOLO_MAX);
        } else {
            s.solo_for = SOLO_MIN;
        }
        s.phases = Duration::ZERO;
        s.waited = Duration::ZERO;
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_over_half_the_phases_send_them_solo_for_a_while() {
        let g = Governor::default();
        let phase = Duration::from_micros(50);
        // Short waits: the team stays.
        for _ in 0..100 {
            g.record(phase, phase / 10);
        }
        assert!(!g.solo());
        // Waits over half of two windows (one at least is all of them): solo,
        // then the team again.
        for _ in 0..(2 * WINDOW.as_micros() / 50 + 1) {
            g.record(phase, phase * 6 / 10);
        }
        assert!(g.solo());
        std::thread::sleep(SOLO_MIN + Duration::from_millis(2));
        assert!(!g.solo(), "the team is tried again after the solo period");
    }
}
