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
        c.record(phase, CHUNKS, waited);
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
    let widths = drive(&mut c, &close, 20_000);
    assert_eq!(c.width(), 2);
    assert!(share(&widths, 1) < 0.005, "{} solo", share(&widths, 1));
    // Started solo, it stays solo too.
    let mut c = Chooser::new(2, 2);
    drive(&mut c, &LOADED, 100);
    assert_eq!(c.width(), 1);
    let close_solo = Host { chunk_time: |w| if w == 1 { us(10.5) } else { us(10.0) }, waited_share: 0.1 };
    let widths = drive(&mut c, &close_solo, 20_000);
    assert_eq!(c.width(), 1);
    assert!(share(&widths, 2) < 0.005);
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
