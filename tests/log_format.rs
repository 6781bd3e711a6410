//! The log as a file format: plate kinematics on /wall, determinism, an MCAP
//! round trip through the streaming reader, metadata and the config attachment.

mod common;
use granlog::config;
use granlog::record::{Channels, McapSink, MemorySink, Recorder};
use granlog::replay::LogReader;
use granlog::schema::{self, v1};
use granlog::step::Simulation;
use std::f64::consts::TAU;
use std::time::Duration;

/// Small, soft and short: a few drive periods in well under a second.
fn quick(extra: &[&str]) -> granlog::config::RunConfig {
    let mut sets = vec!["contact.contact_time_s=1e-4", "run.duration_s=0.06", "sampling.snapshot_interval_s=0.02"];
    sets.extend_from_slice(extra);
    common::cfg("small-cell", &sets)
}

#[test]
fn wall_messages_follow_the_drive() {
    let cfg = quick(&[]);
    let (a, f, gap) = (2.1 * cfg.diameter_m, 60.0, cfg.box_m[2]);
    let sink = common::run_memory(cfg);
    let walls: Vec<v1::Wall> = common::decode(&sink, "/wall");
    assert!(walls.len() > 50);
    for w in &walls {
        let wt = TAU * f * w.time_s;
        assert!((w.plate_z_m - a * wt.sin()).abs() < 1e-12 * a.max(1.0), "z at t = {}", w.time_s);
        assert!((w.plate_velocity_m_per_s - a * TAU * f * wt.cos()).abs() < 1e-9);
        assert!(w.phase_rad >= 0.0 && w.phase_rad < TAU);
        assert!((w.phase_rad - wt.rem_euclid(TAU)).abs() < 1e-9);
        assert!((w.top_z_m - w.bottom_z_m - gap).abs() < 1e-15);
    }
    // Γ = A ω² / g = 18.6 at A = 2.1 d, 60 Hz (docs/physics.md §1).
    let gamma = a * (TAU * f).powi(2) / 9.81;
    assert!((gamma - 18.56).abs() < 0.05, "Γ = {gamma}");
}

#[test]
fn particles_stay_between_the_moving_plates() {
    let cfg = quick(&[]);
    let d = cfg.diameter_m;
    let gap = cfg.box_m[2];
    let drive = cfg.drive.unwrap();
    let sink = common::run_memory(cfg);
    let snaps: Vec<v1::Particles> = common::decode(&sink, "/particles");
    assert!(snaps.len() >= 3);
    for s in &snaps {
        let bottom = drive.at(s.time_s).z_m;
        for &z in &s.z_m {
            // Overlap with a plate stays far below the 20% instability limit.
            assert!(z > bottom + 0.3 * d && z < bottom + gap - 0.3 * d, "z = {z} at t = {}", s.time_s);
        }
    }
}

#[test]
fn same_seed_gives_identical_messages_and_threads_do_not_matter() {
    // 5012 particles fill 10 chunks, enough for the pool to split the work
    // (MIN_PARALLEL_CHUNKS), so two threads really run in parallel.
    let sets = ["particles.volume_fraction=0.2", "run.duration_s=0.02", "cell.size_d=[40.0,20.0,16.4]"];
    let serial = [sets[0], sets[1], sets[2], "run.threads=1"];
    let one = common::physical_bytes(&common::run_memory(quick(&serial)));
    let again = common::physical_bytes(&common::run_memory(quick(&serial)));
    assert_eq!(one, again, "same config and seed differ");
    let two_threads = common::physical_bytes(&common::run_memory(quick(&[sets[0], sets[1], sets[2], "run.threads=2"])));
    assert_eq!(one, two_threads, "thread count changed the physics");
    let other_seed = common::physical_bytes(&common::run_memory(quick(&[sets[0], sets[1], sets[2], "run.seed=2"])));
    assert_ne!(one, other_seed, "the seed has no effect");
}

#[test]
fn mcap_round_trip_keeps_every_message_metadata_and_the_config() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let cfg = quick(&[]);
    let memory = common::run_memory(cfg.clone());
    let sink = McapSink::create(&path, false).unwrap();
    let channels = granlog::run::default_channels(&cfg);
    let rec = Recorder::new(sink, channels, Duration::from_secs(2)).unwrap();
    granlog::run::run(Simulation::new(cfg.clone()).unwrap(), rec, &mut |_, _, _| {}).unwrap();

    let mut reader = LogReader::open(&path).unwrap();
    let mut read = Vec::new();
    let outcome = reader
        .read(|m| {
            assert_eq!(m.channel.message_encoding, "protobuf");
            assert_eq!(Some(m.channel.schema_name.as_str()), schema::schema_name(&m.channel.topic));
            read.push((m.channel.topic.clone(), m.log_time_ns, m.data.to_vec()));
            Ok(())
        })
        .unwrap();
    assert!(outcome.finished, "{outcome:?}");
    let strip = |v: &[(String, u64, Vec<u8>)]| -> Vec<(String, u64)> { v.iter().map(|(t, l, _)| (t.clone(), *l)).collect() };
    let mem: Vec<_> = common::physical_bytes(&memory);
    assert_eq!(strip(&read), strip(&mem));
    for ((t, _, a), (_, _, b)) in read.iter().zip(&mem) {
        if t != "/stats" {
            assert_eq!(a, b, "{t} bytes differ");
        }
    }
    // Every schema record carries its full descriptor set (the granlog set;
    // a Foxglove viewer schema's own file and imports).
    for (name, encoding, data) in reader.schemas.values() {
        assert_eq!(encoding, "protobuf");
        assert_eq!(&data[..], schema::descriptor_set(name), "{name}");
        if name.starts_with("granlog.") {
            assert_eq!(&data[..], schema::DESCRIPTOR_SET, "{name}");
        }
    }
    let run = &reader.metadata["run"];
    for key in [
        "granlog_version", "preset", "seed", "n_particles", "diameter_m", "mass_kg", "restitution",
        "contact_time_s", "dt_s", "box_m", "volume_fraction", "amplitude_m", "frequency_hz", "threads",
        "git_commit", "host_cpu", "host_l2",
    ] {
        assert!(run.contains_key(key), "metadata key {key} missing");
    }
    assert_eq!(run["n_particles"], cfg.n_particles.to_string());
    let box_m: Vec<f64> = run["box_m"].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(box_m, cfg.box_m.to_vec());
    assert_eq!(reader.metadata["run_end"]["status"], "complete");
    let (name, media, data) = &reader.attachments[0];
    assert_eq!((name.as_str(), media.as_str()), ("config.toml", "application/toml"));
    let file = dir.path().join("back.toml");
    std::fs::write(&file, data).unwrap();
    let back = config::resolve(config::load(None, Some(&file), &[]).unwrap()).unwrap();
    assert_eq!(back.raw, cfg.raw, "config.toml does not reproduce the run config");
}

#[test]
fn stats_only_recording_writes_no_other_topic() {
    let cfg = quick(&[]);
    let channels = Channels { particles: false, wall: false, profiles: false, interface: false, viewer: false };
    let rec = Recorder::new(MemorySink::default(), channels, Duration::from_secs(2)).unwrap();
    let (_, sink) = granlog::run::run(Simulation::new(cfg).unwrap(), rec, &mut |_, _, _| {}).unwrap();
    assert!(sink.finished);
    assert!(sink.messages.iter().all(|m| m.topic == "/stats"));
    assert!(sink.messages.len() >= 3);
}

#[test]
fn info_shows_storage_rates_attachment_sizes_and_readable_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let out = std::process::Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.05", "--set", "contact.contact_time_s=1e-4", "--quiet", "--output"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info = granlog::replay::info::info(&path).unwrap();
    let s = info.storage.as_ref().expect("a finished log has a summary");
    assert_eq!(s.compression, vec!["zstd".to_string()]);
    assert!(s.chunks >= 1 && s.chunk_bytes_compressed > 0 && s.chunk_bytes_compressed < s.chunk_bytes_uncompressed);
    let wall = info.topics.iter().find(|t| t.topic == "/wall").unwrap();
    assert!(wall.payload_bytes > 0 && (wall.rate_hz.unwrap() - 960.0).abs() < 20.0, "{:?}", wall.rate_hz);
    let plates = info.topics.iter().find(|t| t.topic == "/plates").unwrap();
    assert!(plates.rate_hz.unwrap() <= 61.0, "{:?}", plates.rate_hz);
    assert_eq!(info.attachment_sizes.len(), 1);
    assert!(info.attachment_sizes[0].bytes > 100);
    // Channel metadata names the units.
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for c in summary.channels.values() {
        assert!(c.metadata.get("units").is_some_and(|u| !u.is_empty()), "{} has no units", c.topic);
    }
    let text = std::process::Command::new(common::bin()).arg("info").arg(&path).output().unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("compression zstd"), "{text}");
    assert!(!text.contains("99999999") && !text.contains("00000000001"), "unrounded floats:\n{text}");
}

#[test]
fn profiles_carry_bin_centres_and_stats_the_temperature_in_nj() {
    let sink = common::run_memory(quick(&[]));
    for d in common::decode::<v1::Density>(&sink, "/density") {
        for p in [d.fine.unwrap(), d.coarse.unwrap()] {
            assert_eq!(p.bin_centers_m.len(), p.phi.len());
            assert_eq!(p.bin_centers_m.len() + 1, p.bin_edges_m.len());
            for (k, c) in p.bin_centers_m.iter().enumerate() {
                assert!(p.bin_edges_m[k] < *c && *c < p.bin_edges_m[k + 1]);
            }
        }
    }
    for p in common::decode::<v1::Pressure>(&sink, "/pressure") {
        assert_eq!(p.bin_centers_m.len(), p.p_bin_pa.len());
    }
    let stats = common::stats(&sink);
    assert!(stats.iter().any(|s| s.temperature_j > 0.0));
    for s in stats {
        assert_eq!(s.temperature_nj, s.temperature_j * 1e9);
        assert_eq!(s.temperature_z_nj, s.temperature_z_j * 1e9);
    }
}
