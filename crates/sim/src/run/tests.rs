//! The `run` and `run_end` records as both engines write them, read back
//! through the schema's types.

use crate::config::{self, RunConfig};
use crate::record::MemorySink;
use crate::schema::meta::{RunEnd, RunMetadata, RunStatus};
use std::collections::BTreeMap;

fn cfg(sets: &[&str]) -> RunConfig {
    let mut all = vec!["run.duration_s=0.02", "run.threads=1", "contact.contact_time_s=1e-4"];
    all.extend_from_slice(sets);
    let sets: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap()
}

fn record<'a>(sink: &'a MemorySink, name: &str) -> &'a BTreeMap<String, String> {
    &sink.metadata.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no {name} record")).1
}

#[test]
fn the_soft_run_record_is_the_configs_metadata_with_the_runs_own_keys() {
    let c = cfg(&[]);
    let (summary, sink) = super::run_config(c.clone(), MemorySink::default()).unwrap();
    let run = RunMetadata::from_map(record(&sink, "run")).unwrap();
    assert_eq!(run.to_map(), *record(&sink, "run"), "written and read back: the same text");
    let want = RunMetadata { kernels: run.kernels.clone(), provenance: run.provenance.clone(), ..c.metadata() };
    assert_eq!(run, want);
    assert!(run.kernels.is_some() && run.provenance.is_some() && run.event.is_none());
    let end = RunEnd::from_map(record(&sink, "run_end")).unwrap();
    assert_eq!((end.status, end.steps, end.error.as_deref()), (RunStatus::Complete, Some(summary.steps), None));
    assert_eq!(end.kernels, Some(summary.kernels.summary()));
    assert_eq!(end.to_map(), *record(&sink, "run_end"));
}

#[test]
fn the_event_run_records_say_what_engine_wrote_them() {
    let c = cfg(&["engine.kind=event", "run.duration_s=0.05"]);
    let (summary, sink) = crate::event::run::run_config(c.clone(), MemorySink::default()).unwrap();
    let run = RunMetadata::from_map(record(&sink, "run")).unwrap();
    assert_eq!(run, RunMetadata { kernels: Some("event engine (no contact search)".into()), ..c.metadata() });
    assert_eq!(run.event.map(|e| e.observe_interval_s), Some(c.dt_s));
    let end = RunEnd::from_map(record(&sink, "run_end")).unwrap();
    let counts = end.event.expect("an event log's run_end has the counts");
    assert_eq!((end.status, end.steps), (RunStatus::Complete, Some(summary.steps)));
    assert_eq!((counts.events, counts.pair_collisions), (summary.events, summary.pair_collisions));
    assert_eq!(end.to_map(), *record(&sink, "run_end"));
}

/// `messages` in a run's summary is what the log holds, whatever is recorded.
#[test]
fn the_summary_counts_the_messages_written() {
    use crate::record::Recorder;
    use crate::run::{RecordLevel, channels_for};
    use crate::step::Simulation;
    for level in [RecordLevel::Default, RecordLevel::Minimal] {
        let c = cfg(&[]);
        let rec = Recorder::new(MemorySink::default(), channels_for(&c, level), std::time::Duration::from_secs(2)).unwrap();
        let (summary, sink) = super::run(Simulation::new(c).unwrap(), rec, &mut |_, _, _| {}).unwrap();
        assert_eq!(summary.messages, sink.messages.len() as u64, "{level:?}");
    }
    let (summary, sink) = crate::event::run::run_config(cfg(&["engine.kind=event"]), MemorySink::default()).unwrap();
    assert_eq!(summary.messages, sink.messages.len() as u64, "event engine");
}
