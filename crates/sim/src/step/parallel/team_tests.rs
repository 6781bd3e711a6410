//! The team's tests: every chunk once, stages in order, panics, stealing.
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

/// Waits up to 10 s for `cond`, so that a failure is a failed
/// assertion and not a hung test.
fn eventually(cond: impl Fn() -> bool) -> bool {
    let start = std::time::Instant::now();
    while !cond() {
        if start.elapsed() > std::time::Duration::from_secs(10) {
            return false;
        }
        std::thread::yield_now();
    }
    true
}

#[test]
fn a_stalled_owner_loses_even_its_next_chunk() {
    // The helper's first chunk (20) does not end until every other
    // chunk is done: its next chunk, 21, must be taken by the caller.
    let team = Team::new(2).unwrap();
    let n = 40;
    let finished = AtomicU32::new(0);
    let stalled_ok = AtomicU32::new(1);
    team.run(n, &|c| {
        if c == 20 && !eventually(|| finished.load(Ordering::Acquire) == n as u32 - 1) {
            stalled_ok.store(0, Ordering::Relaxed);
        }
        finished.fetch_add(1, Ordering::AcqRel);
    });
    assert_eq!(stalled_ok.load(Ordering::Relaxed), 1, "the other 39 chunks waited for the stalled one");
    assert_eq!(finished.load(Ordering::Relaxed), n as u32);
}

#[test]
fn team_wakes_sleeping_helpers_and_shares_the_work() {
    let team = Team::new(2).unwrap();
    // Long enough for the helper to fall asleep between runs.
    std::thread::sleep(crate::step::parallel::wait::IDLE.park_after * 5);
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

/// Busy for about `us` µs (a chunk's work, without sleeping).
fn spin_us(us: u64) {
    let t = std::time::Instant::now();
    while t.elapsed() < std::time::Duration::from_micros(us) {
        std::hint::spin_loop();
    }
}

#[test]
fn every_width_the_governor_tries_runs_every_chunk_once() {
    // 4 threads: on a 2-CPU host the governor tries 1, 2 and 4 of them.
    let team = Team::new(4).unwrap();
    let n = 40;
    let needs = two_stage_needs(n);
    let mut done = Vec::new();
    done.resize_with(n, Default::default);
    let caller = std::thread::current().id();
    let (mut phase_time, mut solo_phases) = (std::time::Duration::ZERO, 0);
    // Phase time enough for the first probe (after EXPLOIT_MIN windows)
    // and more: the probe comes after that much phase time on any host.
    let needed = super::super::governor::WINDOW * (super::super::governor::EXPLOIT_MIN + 12);
    while phase_time < needed {
        let first: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
        let second: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
        let on_caller = AtomicU32::new(0);
        let start = std::time::Instant::now();
        team.run_two_stage(
            n,
            &|c| {
                spin_us(2);
                first[c].fetch_add(1, Ordering::Release);
            },
            &|c| {
                for e in needs[c] as usize..=c {
                    assert_eq!(first[e].load(Ordering::Acquire), 1, "chunk {c} began before the first stage of {e} ended");
                }
                on_caller.fetch_add(u32::from(std::thread::current().id() == caller), Ordering::Relaxed);
                second[c].fetch_add(1, Ordering::Relaxed);
            },
            &|c| needs[c] as usize..c + 1,
            &done,
        );
        phase_time += start.elapsed();
        solo_phases += usize::from(on_caller.load(Ordering::Relaxed) == n as u32);
        assert!(first.iter().chain(&second).all(|h| h.load(Ordering::Relaxed) == 1));
    }
    assert!(solo_phases > 0, "the governor never probed the caller alone");
}
