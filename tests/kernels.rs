//! The kernels a run picks: every contact search gives the same log, the
//! choice is reported in `run --json` and in the log's `run` metadata, and a
//! bad `--contact-search` is refused before anything is written.

mod common;
use granlog::record::{MemorySink, Recorder};
use granlog::step::Simulation;
use granlog::step::kernels::KernelRequest;
use granlog::step::search::ContactSearch;
use std::process::Command;
use std::time::Duration;

fn run_with(cfg: granlog::config::RunConfig, request: KernelRequest) -> (MemorySink, String, granlog::run::RunSummary) {
    let mut sim = Simulation::new(cfg.clone()).unwrap();
    sim.set_kernels(request);
    let chosen = sim.kernels().contact_search.clone();
    let rec = Recorder::new(MemorySink::default(), granlog::run::default_channels(&cfg), Duration::from_secs(2)).unwrap();
    let (summary, sink) = granlog::run::run(sim, rec, &mut |_, _, _| {}).unwrap();
    (sink, chosen, summary)
}

#[test]
fn every_contact_search_gives_the_same_log() {
    // A dense periodic cell (many contacts, rebuilds that reorder the
    // slots), and a long cell with end walls on two threads (chunks whose
    // rows reach into later ones, pairs across the periodic y edge).
    let cases: [&[&str]; 2] = [
        &["particles.volume_fraction=0.25", "run.duration_s=0.085", "contact.contact_time_s=1e-4"],
        &["particles.volume_fraction=0.1", "run.duration_s=0.085", "cell.size_d=[60.0,20.0,16.4]", "cell.boundary_x=walls", "run.threads=2", "contact.contact_time_s=1e-4"],
    ];
    let available: Vec<ContactSearch> = ContactSearch::ALL.into_iter().filter(|k| k.available()).collect();
    for sets in cases {
        let cfg = common::cfg("small-cell", sets);
        let (reference, name, summary) = run_with(cfg.clone(), KernelRequest::ContactSearch(ContactSearch::Scalar));
        assert_eq!(name, "scalar");
        let reference = common::physical_bytes(&reference);
        assert!(summary.neighbour_rebuilds > 3 && summary.max_overlap_d > 0.0, "no contacts or rebuilds is no test: {summary:?}");
        for &k in &available {
            let (sink, name, _) = run_with(cfg.clone(), KernelRequest::ContactSearch(k));
            assert_eq!(name, k.name());
            assert!(common::physical_bytes(&sink) == reference, "{k} changed the log of {sets:?}");
        }
        // Auto also switches kernels every block of its whole-step trial.
        let (auto, _, summary) = run_with(cfg.clone(), KernelRequest::Auto);
        assert!(common::physical_bytes(&auto) == reference, "the automatic choice changed the log of {sets:?}");
        if available.len() > 1 {
            assert_eq!(summary.kernels.step_trial.len(), available.len(), "the whole-step trial ran: {:?}", summary.kernels);
        }
    }
}

#[test]
fn the_choice_is_in_run_json_and_in_the_log_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.mcap");
    let run = Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.085", "--quiet", "--json", "--set", "contact.contact_time_s=1e-4", "--output"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let k = &v["kernels"];
    let name = k["contact_search"].as_str().unwrap();
    let kernel = ContactSearch::from_name(name).unwrap_or_else(|| panic!("unknown kernel {name}"));
    assert!(kernel.available());
    let available = ContactSearch::ALL.iter().filter(|k| k.available()).count();
    // The first stage's winner, which the run starts with.
    let mut first = name.to_string();
    if available > 1 {
        assert_eq!(k["chosen_by"], "timing", "{k}");
        let trial = k["trial"].as_array().unwrap();
        assert_eq!(trial.len(), available, "every available kernel is timed: {k}");
        assert!(trial.windows(2).all(|w| w[0]["ns_per_entry"].as_f64() <= w[1]["ns_per_entry"].as_f64()), "{k}");
        assert!(k["trial_entries"].as_u64().unwrap() > 0);
        first = trial[0]["kernel"].as_str().unwrap().to_string();
        // Then whole steps: every candidate, 7 blocks each, the fastest kept.
        let steps = k["step_trial"].as_array().unwrap();
        assert_eq!(steps.len(), available, "{k}");
        assert_eq!(steps[0]["kernel"], name, "the fastest whole steps are kept: {k}");
        assert!(steps.iter().all(|s| s["blocks"] == 7), "{k}");
        assert!(steps.windows(2).all(|w| w[0]["ns_per_particle_step"].as_f64() <= w[1]["ns_per_particle_step"].as_f64()), "{k}");
        assert_eq!(k["step_trial_steps"], 7 * 200 * available as u64, "{k}");
    }
    let bytes = std::fs::read(&out).unwrap();
    let meta = |record: &str| {
        mcap::read::LinearReader::new(&bytes)
            .unwrap()
            .find_map(|r| match r.unwrap() {
                mcap::records::Record::Metadata(m) if m.name == record => Some(m.metadata),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{record} metadata"))
    };
    let (start, end) = (meta("run"), meta("run_end"));
    assert!(start["kernels"].starts_with(&format!("contact_search={first} ")), "{start:?}");
    assert!(end["kernels"].starts_with(&format!("contact_search={name} ")), "{end:?}");
    if available > 1 {
        assert!(start["kernels"].contains("then whole steps with each, over the first"), "{start:?}");
        assert!(end["kernels"].contains("whole steps, ns per particle-step over the first"), "{end:?}");
    }

    // Requested: that kernel, and said so.
    let run = Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.01", "--quiet", "--json", "--force", "--contact-search", "scalar", "--output"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["kernels"]["contact_search"], "scalar");
    assert_eq!(v["kernels"]["chosen_by"], "requested");
}

#[test]
fn an_unknown_kernel_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.mcap");
    let run = Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.01", "--quiet", "--contact-search", "fastest", "--output"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2), "{}", String::from_utf8_lossy(&run.stderr));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("--contact-search") && err.contains("unknown contact search 'fastest'"), "{err}");
    assert!(!out.exists());
}
