//! The join of a stopped task's continuation onto its partial log, on logs
//! written here: the partial log's messages up to the checkpoint, then the
//! segment's after it, one sequence throughout, the segment's `run_end`.

mod common;
use common::{messages, write_log};
use granlog_sweep::Error;
use granlog_sweep::resume::{join, last_log_time_ns};

fn config() -> toml::Table {
    toml::from_str(common::TOY).unwrap()
}

#[test]
fn messages_up_to_the_checkpoint_then_the_continuations() {
    let tmp = tempfile::tempdir().unwrap();
    let (partial, segment, out) = (tmp.path().join("p.mcap"), tmp.path().join("s.mcap"), tmp.path().join("j.mcap"));
    // Killed at 70 ns after a checkpoint at 50 ns; the continuation starts
    // with a preamble at the checkpoint's time.
    write_log(&partial, &config(), None, &[10, 20, 30, 40, 50, 60, 70], false);
    write_log(&segment, &config(), Some("complete"), &[50, 60, 70, 80, 90], true);
    assert_eq!(last_log_time_ns(&partial).unwrap(), 70);
    let n = join(&partial, &segment, 50, &out, true).unwrap();
    assert_eq!((n.from_partial, n.from_segment), (5, 4));
    let m = messages(&out);
    let times: Vec<u64> = m.iter().map(|x| x.2).collect();
    assert_eq!(times, [10, 20, 30, 40, 50, 60, 70, 80, 90]);
    assert!(m.iter().enumerate().all(|(k, x)| x.1 == k as u32 + 1 && x.0 == "/x" && x.3 == x.2.to_le_bytes()));
    let insp = granlog_sweep::check::inspect(&out, Some(&config()), None);
    assert_eq!(insp.state, granlog_sweep::check::State::Complete, "{:?}", insp.reason);
}

#[test]
fn a_partial_log_that_stops_before_the_checkpoint_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (partial, segment, out) = (tmp.path().join("p.mcap"), tmp.path().join("s.mcap"), tmp.path().join("j.mcap"));
    write_log(&partial, &config(), None, &[10, 20], false);
    write_log(&segment, &config(), Some("complete"), &[50, 60], true);
    let e = join(&partial, &segment, 50, &out, true).unwrap_err();
    assert!(matches!(&e, Error::Join(granlog_analysis::Error::BadLog { path, .. }) if *path == partial), "{e:?}");
    assert!(e.to_string().ends_with("the partial log ends at 0.000000 s, before the checkpoint at 0.000000 s"), "{e}");
}

#[test]
fn an_unfinished_continuation_is_refused_only_when_it_must_be_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let (partial, segment, out) = (tmp.path().join("p.mcap"), tmp.path().join("s.mcap"), tmp.path().join("j.mcap"));
    write_log(&partial, &config(), None, &[10, 20, 30], false);
    write_log(&segment, &config(), None, &[20, 30, 40], false);
    let e = join(&partial, &segment, 20, &out, true).unwrap_err();
    assert!(e.to_string().ends_with("the continuation's log is not finished"), "{e}");
    // An earlier continuation, itself stopped: read to its last chunk.
    let n = join(&partial, &segment, 20, &out, false).unwrap();
    assert_eq!((n.from_partial, n.from_segment), (2, 2));
    assert_eq!(messages(&out).iter().map(|x| x.2).collect::<Vec<_>>(), [10, 20, 30, 40]);
}
