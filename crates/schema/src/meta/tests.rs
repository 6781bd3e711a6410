use super::*;

fn map(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// The `run` record of a soft small-cell log as granlog wrote it before the
/// record had a type (values copied from such a log, the commit masked).
fn soft_log_record() -> BTreeMap<String, String> {
    map(&[
        ("amplitude_m", "0.001281"),
        ("boundaries", "periodic,periodic,plates"),
        ("box_m", "0.012199999999999999,0.012199999999999999,0.010003999999999999"),
        ("checkpoint_every_s", "0.02"),
        ("checkpoint_file", "soft.mcap.ckpt"),
        ("contact_time_s", "0.00002"),
        ("diameter_m", "0.00061"),
        ("dt_s", "0.0000003999968000255998"),
        ("duration_s", "0.05999992000063999"),
        ("format_version", "1"),
        ("frequency_hz", "60"),
        ("git_commit", "7ea8c14"),
        ("granlog_version", "0.1.0"),
        ("gravity_m_per_s2", "9.81"),
        ("host_cpu", "AMD EPYC"),
        ("host_l2", "1024K"),
        ("kernels", "contact_search=packed-avx2 (timing), streaming=avx2"),
        ("mass_kg", "0.0000002971174342101936"),
        ("n_particles", "1002"),
        ("pair_damping_kg_per_s", "0.003314991971351433"),
        ("pair_stiffness_n_per_m", "3344.9169554501837"),
        ("placement", "random"),
        ("preset", "small-cell"),
        ("restitution", "0.8"),
        ("seed", "1"),
        ("start_time", "2026-12-17T09:30:00.000000000Z"),
        ("start_time_ns", "1797499800000000000"),
        ("threads", "1"),
        ("viewer", "full"),
        ("volume_fraction", "0.0799765202971792"),
        ("wall_contact_time_s", "0.000028284271247461906"),
        ("wall_damping_kg_per_s", "0.004688106605043119"),
        ("window_s", "0.016666666666666666"),
    ])
}

#[test]
fn a_written_record_reads_back_as_the_same_bytes_and_values() {
    let m = soft_log_record();
    let meta = RunMetadata::from_map(&m).unwrap();
    assert_eq!(meta.to_map(), m, "read then written: the same keys and the same text");
    assert_eq!(meta.boundaries, [Boundary::Periodic, Boundary::Periodic, Boundary::Plates]);
    assert_eq!(meta.placement, Some(Placement::Random));
    assert_eq!(meta.viewer, Some(ViewerLevel::Full));
    assert_eq!(meta.dt_s, 3.999968000255998e-7);
    assert_eq!(meta.start.as_ref().map(|s| s.start_time_ns), Some(1_797_499_800_000_000_000));
    assert_eq!(meta.provenance.as_ref().map(|p| p.host_l2.as_str()), Some("1024K"));
    assert_eq!(meta.extra, map(&[("checkpoint_every_s", "0.02"), ("checkpoint_file", "soft.mcap.ckpt")]));
    assert_eq!(meta.event, None);
}

#[test]
fn typed_values_written_then_read_are_equal() {
    let mut meta = RunMetadata::from_map(&soft_log_record()).unwrap();
    // Values whose shortest text is long, and an event log's keys.
    meta.mass_kg = 1.0 / 3.0 * 1e-7;
    meta.box_m = [0.1 + 0.2, 1e-300, 5e-324];
    meta.event = Some(EventKeys { tc_time_s: 1e-7, observe_interval_s: 1.0 / 600.0 });
    meta.wall_restitution = Some(0.95);
    meta.boundaries = [Boundary::Walls, Boundary::Periodic, Boundary::Plates];
    meta.placement = Some(Placement::Slab);
    meta.provenance = None;
    meta.start = None;
    let m = meta.to_map();
    assert_eq!(m["engine"], "event");
    assert_eq!(m["boundaries"], "walls,periodic,plates");
    assert_eq!(m["placement"], "slab");
    assert!(!m.contains_key("git_commit") && !m.contains_key("start_time"));
    assert_eq!(RunMetadata::from_map(&m).unwrap(), meta);
}

#[test]
fn an_old_log_record_parses() {
    // The keys of the first logs: no viewer, kernels, provenance or engine.
    let mut m = soft_log_record();
    for k in ["viewer", "kernels", "git_commit", "host_cpu", "host_l2", "start_time", "start_time_ns", "checkpoint_every_s", "checkpoint_file"] {
        m.remove(k);
    }
    let meta = RunMetadata::from_map(&m).unwrap();
    assert_eq!(meta.n_particles, 1002);
    assert_eq!(meta.window_s, 1.0 / 60.0);
    assert_eq!((meta.viewer, meta.kernels.as_deref(), meta.provenance.as_ref()), (None, None, None));
    assert!(meta.extra.is_empty());
    assert_eq!(meta.to_map(), m);
}

#[test]
fn the_keys_a_reader_needs_are_enough() {
    // What the analyzers' synthetic logs hold.
    let m = map(&[
        ("format_version", "1"),
        ("n_particles", "100"),
        ("diameter_m", "0.00061"),
        ("mass_kg", "2.97e-7"),
        ("box_m", "0.1,0.0061,0.01"),
        ("boundaries", "walls,periodic,plates"),
        ("volume_fraction", "0.08"),
        ("window_s", "0.0166"),
    ]);
    let meta = RunMetadata::from_map(&m).unwrap();
    assert!(meta.restitution.is_nan() && meta.dt_s.is_nan());
    assert_eq!((meta.amplitude_m, meta.seed, meta.placement), (0.0, 0, None));
}

#[test]
fn a_bad_key_is_named() {
    let mut m = soft_log_record();
    m.insert("boundaries".into(), "periodic,periodic,mirror".into());
    let e = RunMetadata::from_map(&m).unwrap_err();
    assert_eq!(e.key, "boundaries");
    assert!(e.to_string().contains("'mirror'"), "{e}");
    m.remove("boundaries");
    assert_eq!(RunMetadata::from_map(&m).unwrap_err().to_string(), "run metadata key 'boundaries': missing");
    let mut m = soft_log_record();
    m.insert("box_m".into(), "1,2".into());
    assert!(RunMetadata::from_map(&m).unwrap_err().to_string().contains("not three comma-separated values"));
}

#[test]
fn run_end_records_round_trip() {
    let soft = map(&[("kernels", "scalar"), ("sim_time_s", "0.05999992000063999"), ("status", "complete"), ("steps", "150001")]);
    let event = map(&[
        ("collisions_per_particle_per_s", "670.7784431137725"),
        ("engine", "event"),
        ("events", "131639"),
        ("events_per_s", "2514011.25"),
        ("pair_collisions", "33606"),
        ("sim_time_s", "0.09999999999999999"),
        ("status", "complete"),
        ("steps", "600"),
        ("tc_elastic_collisions", "5455"),
    ]);
    let unstable = map(&[("error", "numerical instability at t = 6.1e-4 s (step 1527): overlap"), ("sim_time_s", "0.0006108"), ("status", "unstable"), ("steps", "1527")]);
    for m in [soft, event, unstable] {
        let end = RunEnd::from_map(&m).unwrap();
        assert_eq!(end.to_map(), m);
        assert_eq!(RunEnd::from_map(&end.to_map()).unwrap(), end);
    }
    let e = RunEnd::from_map(&map(&[("status", "exploded")])).unwrap_err();
    assert_eq!(e.key, "status");
}
