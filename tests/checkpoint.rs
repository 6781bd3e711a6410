//! Checkpoint and resume: the messages of a resumed run are byte-identical
//! to the uninterrupted run's after the checkpoint (except
//! /stats.steps_per_wall_s, which measures the machine).

mod common;
use granlog::record::log_time_ns;
use common::reliability::*;

fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = SMALL.to_vec();
    v.extend_from_slice(extra);
    v
}

#[test]
fn resumed_run_continues_byte_identically() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (full, part, ckpt, rest) = (p("full.mcap"), p("part.mcap"), p("part.ckpt"), p("rest.mcap"));

    let o = granlog(&[&["run"][..], &args(&["--duration", "0.1", "--output", &full])].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    // Stops at 0.08 s; the checkpoint falls at the window end at 0.05 s (3 drive periods).
    let o = granlog(
        &[&["run"][..], &args(&["--duration", "0.08", "--output", &part, "--checkpoint-every", "0.05", "--checkpoint", &ckpt])]
            .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::path::Path::new(&ckpt).exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary checkpoint files left: {leftovers:?}");

    // Resume, extending the run to the full run's 0.1 s.
    let o = granlog(&["run", "--resume", &ckpt, "--duration", "0.1", "--output", &rest, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));

    let full = read_log(full.as_ref());
    let part = read_log(part.as_ref());
    let rest = read_log(rest.as_ref());
    let run_meta = &rest.metadata["run"];
    let step: u64 = run_meta["resumed_at_step"].parse().unwrap();
    let dt: f64 = run_meta["dt_s"].parse().unwrap();
    let window_s: f64 = run_meta["window_s"].parse().unwrap();
    let steps_per_window = (window_s / dt).round() as u64;
    assert_eq!(step % steps_per_window, 0, "checkpoint not at a window boundary");
    assert!((step as f64 * dt - 0.05).abs() < window_s, "checkpoint at {} s", step as f64 * dt);
    let t_ck = log_time_ns(step as f64 * dt);

    let after: Vec<Msg> = full.messages.iter().filter(|m| m.log_time_ns > t_ck).map(canonical).collect();
    // The segment opens with the viewer's preamble at the checkpoint's time
    // ("run resumed" on /log, the frames and plates); everything after it
    // continues the run.
    let preamble: Vec<&Msg> = rest.messages.iter().filter(|m| m.log_time_ns <= t_ck).collect();
    for m in &preamble {
        assert!(["/log", "/tf_static", "/tf", "/plates", "/scene"].contains(&m.topic.as_str()), "{} at the checkpoint time", m.topic);
    }
    let resumed: Vec<Msg> = rest.messages.iter().filter(|m| m.log_time_ns > t_ck).map(canonical).collect();
    assert!(resumed.len() > 40, "resumed segment has only {} messages", resumed.len());
    if after.len() != resumed.len() {
        let count = |v: &[Msg]| {
            let mut m = std::collections::BTreeMap::new();
            v.iter().for_each(|x| *m.entry(x.topic.clone()).or_insert(0) += 1);
            m
        };
        panic!("message counts after the checkpoint differ: full {:?}, resumed {:?}", count(&after), count(&resumed));
    }
    for (k, (a, b)) in after.iter().zip(&resumed).enumerate() {
        assert_eq!(a, b, "message {k} after the checkpoint differs ({} at {} ns)", a.topic, a.log_time_ns);
    }
    // The checkpointed run itself is the full run's prefix (same seed, shorter
    // duration; only the /log start line, which states the step count, differs).
    let prefix = |l: &Log| -> Vec<Msg> {
        l.messages.iter().filter(|m| m.log_time_ns <= t_ck && m.topic != "/log").map(canonical).collect()
    };
    let (before, part_before) = (prefix(&full), prefix(&part));
    assert_eq!(before.len(), part_before.len());
    assert!(before == part_before, "the checkpointed run is not a prefix of the full run");
    // The segment says where it came from and carries the same config.
    assert_eq!(rest.metadata["run_end"]["status"], "complete");
    assert_eq!(run_meta["resumed_from_log"], part.metadata["run"]["checkpoint_file"].replace("part.ckpt", "part.mcap"));
    assert_eq!(rest.attachments.len(), 1);
    let strip = |m: &std::collections::BTreeMap<String, String>| {
        let mut m = m.clone();
        // The kernels and their trial timings are facts of the host.
        m.retain(|k, _| !k.starts_with("resumed_") && !k.starts_with("checkpoint_") && k != "kernels");
        m
    };
    assert_eq!(strip(run_meta), strip(&full.metadata["run"]));
}

#[test]
fn checkpoint_refuses_to_overwrite_and_resume_refuses_config_changes() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (out, ckpt) = (p("a.mcap"), p("a.ckpt"));
    std::fs::write(&ckpt, b"precious").unwrap();
    let o = granlog(&[&["run"][..], &args(&["--duration", "0.02", "--output", &out, "--checkpoint-every", "0.01", "--checkpoint", &ckpt])].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&ckpt).unwrap(), b"precious");
    assert!(!std::path::Path::new(&out).exists(), "a refused run wrote its log");

    let o = granlog(&["run", "--resume", &ckpt, "--preset", "small-cell", "--output", &p("b.mcap")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume") && stderr(&o).contains("--preset"), "{}", stderr(&o));
}

/// Steps `sim` to the next window end.
fn to_window_end(sim: &mut granlog::step::Simulation) {
    loop {
        sim.step();
        if sim.state.step.is_multiple_of(sim.cfg.steps_per_window) {
            return;
        }
    }
}

/// Resuming restores the exact state, storage order and neighbour-list
/// schedule: checkpoints at several window ends, some right after a list
/// rebuild (and storage re-sort) and some long after one, all continue
/// bit-identically.
#[test]
fn restored_state_evolves_bit_identically_wherever_the_checkpoint_falls() {
    use granlog::{checkpoint, config, step::Simulation};
    let sets: Vec<String> =
        ["contact.contact_time_s=1e-4", "particles.volume_fraction=0.04", "run.duration_s=1", "sampling.window_s=0.0002"]
            .map(String::from)
            .to_vec();
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut sim = Simulation::new(cfg).unwrap();
    let (mut fresh_list, mut old_list) = (false, false);
    // Rebuild count 10 steps before each step, to tell a list (and storage
    // order) a few steps old from an older one.
    let mut recent = std::collections::VecDeque::new();
    for _ in 0..4000 {
        recent.push_back(sim.state.neighbour_rebuilds);
        sim.step();
        if recent.len() > 10 {
            recent.pop_front();
        }
        if !sim.state.step.is_multiple_of(sim.cfg.steps_per_window) || recent.len() < 10 {
            continue;
        }
        let rebuilt = sim.state.neighbour_rebuilds != recent[0];
        if (rebuilt && fresh_list) || (!rebuilt && old_list) {
            continue;
        }
        let path = dir.path().join(format!("at-{}.ckpt", sim.state.step));
        std::fs::write(&path, checkpoint::encode(&sim, Default::default(), "x.mcap".as_ref()).unwrap()).unwrap();
        let mut twin = checkpoint::resume(&path, &[]).unwrap().sim;
        assert_eq!(twin.state, sim.state, "restored state differs");
        for _ in 0..3 {
            to_window_end(&mut sim);
            to_window_end(&mut twin);
        }
        assert_eq!(twin.state, sim.state, "state differs 3 windows after a resume (list rebuilt in the 10 steps before: {rebuilt})");
        recent.clear();
        if rebuilt { fresh_list = true } else { old_list = true }
        if fresh_list && old_list {
            return;
        }
    }
    panic!("never checkpointed both after and long after a rebuild ({fresh_list}, {old_list})");
}
