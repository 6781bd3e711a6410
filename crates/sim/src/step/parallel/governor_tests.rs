//! The governor's decisions on made-up hosts: each test states what a
//! chunk costs on each width, and the chooser sees only phase times, so
//! nothing here depends on the machine that runs it.

use super::*;

/// A made-up host: the phase time per chunk on a width, and the share of
/// a team phase that the caller waits.
struct Host {
    chunk_time: fn(usize) -> Duration,
    waited_share: f64,
}

const CHUNKS: u64 = 20;

/// Runs phases of `CHUNKS` chunks each on `host` until `windows` windows
/// have closed, and returns the width of every phase.
fn drive(c: &mut Chooser, host: &Host, windows: usize) -> Vec<usize> {
    let mut widths = Vec::new();
    let mut closed = 0;
    while closed < windows {
        let w = c.width();
        let phase = (host.chunk_time)(w) * CHUNKS as u32;
        let waited = if w > 1 { phase.mul_f64(host.waited_share) } else { Duration::ZERO };
        c.record(phase, CHUNKS, waited, true);
        // A window that closed left an empty one.
        closed += usize::from(c.window.time.is_zero());
        widths.push(w);
    }
    widths
}

fn share(widths: &[usize], w: usize) -> f64 {
    widths.iter().filter(|&&x| x == w).count() as f64 / widths.len() as f64
}

/// Unloaded 2-CPU host: 2 threads run a chunk in 0.55 of the time.
const UNLOADED: Host = Host { chunk_time: |w| if w == 1 { us(10.0) } else { us(5.5) }, waited_share: 0.05 };
/// A busy process on one of the two CPUs: the team waits for its helper.
const LOADED: Host = Host { chunk_time: |w| if w == 1 { us(11.0) } else { us(16.0) }, waited_share: 0.6 };

fn us(x: f64) -> Duration {
    Duration::from_secs_f64(x * 1e-6)
}

#[test]
fn unloaded_the_team_stays_and_probes_become_rare() {
    let mut c = Chooser::new(2, 2);
    let widths = drive(&mut c, &UNLOADED, 20_000);
    assert_eq!(c.width(), 2);
    let solo = share(&widths, 1);
    // Probes: 2 solo windows after 16, 32, ... 1024 windows.
    assert!(solo > 0.0 && solo < 0.005, "{solo} of the phases ran solo");
    assert_eq!(c.exploit_len, EXPLOIT_MAX, "the probes backed off");
}

#[test]
fn loaded_the_caller_runs_alone_after_the_first_probe() {
    let mut c = Chooser::new(2, 2);
    let first = drive(&mut c, &LOADED, EXPLOIT_MIN as usize + 4);
    assert_eq!(c.width(), 1, "the first probe chose the caller alone");
    assert!(first.contains(&1));
    let widths = drive(&mut c, &LOADED, 20_000);
    assert!(share(&widths, 2) < 0.005, "{} of the phases ran on the team", share(&widths, 2));
    assert_eq!(c.exploit_len, EXPLOIT_MAX, "solo kept winning, so the probes backed off");
}

#[test]
fn a_load_that_comes_is_noticed_within_a_few_windows() {
    let mut c = Chooser::new(2, 2);
    drive(&mut c, &UNLOADED, 20_000);
    assert_eq!(c.exploit_len, EXPLOIT_MAX);
    // The caller's waits shorten the time to the next probe to
    // EXPLOIT_MIN windows, then the probe (4 windows) decides.
    // A probe under way when the load came may keep the team once.
    drive(&mut c, &LOADED, 2 * (EXPLOIT_MIN as usize + 4) + 4);
    assert_eq!(c.width(), 1);
}

#[test]
fn a_load_that_goes_is_noticed_by_the_next_probe() {
    let mut c = Chooser::new(2, 2);
    drive(&mut c, &LOADED, 20_000);
    assert_eq!(c.width(), 1);
    // At most EXPLOIT_MAX windows, then the probe (after the one under
    // way, if any).
    drive(&mut c, &UNLOADED, EXPLOIT_MAX as usize + 10);
    assert_eq!(c.width(), 2);
}

#[test]
fn widths_within_the_margin_never_swap() {
    // The caller alone 5% faster: not enough to leave the team, whose
    // waits are short.
    let close = Host { chunk_time: |w| if w == 1 { us(10.0) } else { us(10.5) }, waited_share: 0.1 };
    let mut c = Chooser::new(2, 2);
    drive(&mut c, &close, 20_000);
    assert_eq!(c.width(), 2);
    assert_eq!(c.stats.switches, 0);
    // Started solo, it stays solo too.
    let mut c = Chooser::new(2, 2);
    drive(&mut c, &LOADED, 100);
    assert_eq!(c.width(), 1);
    let switched = c.stats.switches;
    let close_solo = Host { chunk_time: |w| if w == 1 { us(10.5) } else { us(10.0) }, waited_share: 0.1 };
    drive(&mut c, &close_solo, 20_000);
    assert_eq!(c.width(), 1);
    assert_eq!(c.stats.switches, switched);
}

/// The share of the phases' time, over `widths` (one entry per phase),
/// lost to the ones that did not run on `chosen`.
fn lost_share(widths: &[usize], host: &Host, chosen: usize) -> f64 {
    let on_chosen = (host.chunk_time)(chosen);
    let spent: Duration = widths.iter().map(|&w| (host.chunk_time)(w)).sum();
    1.0 - (on_chosen * widths.len() as u32).as_secs_f64() / spent.as_secs_f64()
}

#[test]
fn an_unclear_choice_is_checked_again_soon() {
    // A burst of load during the first probe sends the caller alone; then
    // the team is only 5% faster for a while (a tie), then the load goes.
    let mut c = Chooser::new(2, 2);
    drive(&mut c, &LOADED, EXPLOIT_MIN as usize + 4);
    assert_eq!(c.width(), 1);
    let tie = Host { chunk_time: |w| if w == 1 { us(10.5) } else { us(10.0) }, waited_share: 0.1 };
    drive(&mut c, &tie, 2000);
    assert_eq!(c.width(), 1, "a tie changes nothing");
    // Ties did not push the next probe away: held ties doubled the wait
    // to EXPLOIT_MAX windows.
    assert_eq!(c.exploit_len, EXPLOIT_MIN);
    drive(&mut c, &UNLOADED, 2 * (EXPLOIT_MIN as usize + 4));
    assert_eq!(c.width(), 2);
}

#[test]
fn a_tie_beside_a_slow_width_keeps_probes_within_their_cost() {
    // 4 threads on 2 CPUs once the surplus threads cost nothing: 2 and 4
    // threads tie, the caller alone is 1.8x slower.
    let over = Host {
        chunk_time: |w| match w {
            1 => us(9.9),
            2 => us(5.5),
            _ => us(5.6),
        },
        waited_share: 0.1,
    };
    let mut c = Chooser::new(4, 2);
    drive(&mut c, &over, 5000);
    assert!(c.width() > 1);
    let widths = drive(&mut c, &over, 20_000);
    let lost = lost_share(&widths, &over, c.width());
    assert!(lost > 0.0 && lost < PROBE_COST, "{lost} of the time lost to probes");
    assert!(c.exploit_len < EXPLOIT_MAX && c.exploit_len > EXPLOIT_MIN, "{}", c.exploit_len);
}

#[test]
fn phases_that_are_not_comparable_are_counted_but_do_not_weigh() {
    // Every 10th force pass, a rebuild: 14 passes that are cheap per chunk
    // on the caller alone, as if a window that held one ran faster.
    let mut c = Chooser::new(2, 2);
    let mut k = 0u64;
    while c.stats.probes < 8 {
        let w = c.width();
        let phase = (UNLOADED.chunk_time)(w) * CHUNKS as u32;
        c.record(phase, CHUNKS, Duration::ZERO, true);
        k += 1;
        if k.is_multiple_of(10) {
            for _ in 0..14 {
                let cheap = if c.width() == 1 { us(0.1) } else { us(0.4) };
                c.record(cheap * 46, 46, Duration::ZERO, false);
            }
        }
    }
    assert_eq!(c.width(), 2);
    assert_eq!(c.stats.switches, 0);
    let s = &c.stats.by_width[..c.stats.n_widths];
    let phases: u64 = s.iter().map(|w| w.phases).sum();
    assert_eq!(phases, k + k / 10 * 14, "every phase counted");
    assert_eq!(s.iter().map(|w| w.probe_windows).sum::<u64>(), 8 * 4);
    assert_eq!(s[0].probe_windows, s[0].windows, "the caller ran alone only in probes");
}

#[test]
fn more_threads_than_cpus_try_as_many_threads_as_cpus() {
    // 4 threads on 2 CPUs: 2 threads beat both 1 and 4.
    let over = Host {
        chunk_time: |w| match w {
            1 => us(10.0),
            2 => us(5.5),
            _ => us(8.0),
        },
        waited_share: 0.3,
    };
    let mut c = Chooser::new(4, 2);
    assert_eq!(c.widths, [1, 2, 4]);
    assert_eq!(c.width(), 2, "starts on as many threads as CPUs");
    drive(&mut c, &over, 20_000);
    assert_eq!(c.width(), 2);
}

#[test]
fn one_thread_never_probes() {
    let mut c = Chooser::new(1, 2);
    assert_eq!(drive(&mut c, &UNLOADED, 1000).iter().max(), Some(&1));
    // cpus above threads: the team's size is the largest width.
    assert_eq!(Chooser::new(2, 8).widths, [1, 2]);
}
