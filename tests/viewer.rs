//! Viewer channels and layouts, checked against freshly recorded logs: the
//! log is decoded with the schemas it carries, as a viewer would.

use granlog::config::{self, RunConfig};
use granlog::record::viewer::{self, FRAME_CELL, FRAME_PLATES, FRAME_WORLD};
use granlog::record::{McapSink, MemorySink};
use granlog::replay::LogReader;
use granlog::schema::{foxglove as fg, topic, v1};
use prost::Message;
use prost_reflect::{DescriptorPool, DynamicMessage, ReflectMessage, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn cfg(preset: &str, sets: &[&str]) -> RunConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    config::resolve(config::load(Some(preset), None, &sets).expect("config")).expect("resolve")
}

/// A 140 d long cell, slab start at phi = 0.11 (the interface near the
/// middle, so that both bulks lie beyond the broad interface), soft
/// contacts, two drive periods.
fn tiny_long_cell() -> RunConfig {
    cfg(
        "long-cell",
        &[
            "cell.size_d=[140,6,16.4]",
            "particles.volume_fraction=0.11",
            "contact.contact_time_s=1e-4",
            "init.placement=slab",
            "run.duration_s=0.0334",
            "sampling.snapshot_interval_s=0.01",
            "viewer.level=full",
            "viewer.scene_interval_s=0.01",
        ],
    )
}

/// Schema name, its FileDescriptorSet bytes, and the messages of one topic.
type TopicRecord = (String, Vec<u8>, Vec<Vec<u8>>);

struct Recorded {
    topics: BTreeMap<String, TopicRecord>,
}

/// The tiny long-cell run, recorded once for all tests of this file.
fn long_cell_log() -> &'static Recorded {
    static LOG: std::sync::OnceLock<Recorded> = std::sync::OnceLock::new();
    LOG.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        record_to_file(tiny_long_cell(), dir.path()).1
    })
}

fn record_to_file(cfg: RunConfig, dir: &Path) -> (PathBuf, Recorded) {
    let path = dir.join("run.mcap");
    let sink = McapSink::create(&path, false).expect("create");
    granlog::run::run_config(cfg, sink).expect("run");
    let mut reader = LogReader::open(&path).expect("open");
    let mut msgs: BTreeMap<String, (String, Vec<Vec<u8>>)> = BTreeMap::new();
    let outcome = reader
        .read(|m| {
            msgs.entry(m.channel.topic.clone()).or_insert_with(|| (m.channel.schema_name.clone(), Vec::new())).1.push(m.data.to_vec());
            Ok(())
        })
        .expect("read");
    assert!(outcome.finished);
    let by_name: BTreeMap<String, Vec<u8>> = reader.schemas.values().map(|(n, _, d)| (n.clone(), d.clone())).collect();
    let topics = msgs.into_iter().map(|(t, (schema, m))| (t, (schema.clone(), by_name[&schema].clone(), m))).collect();
    (path, Recorded { topics })
}

/// Every string in a layout that starts with '/', and every object key that does.
fn layout_paths(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) if s.starts_with('/') => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| layout_paths(x, out)),
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                if k.starts_with('/') {
                    out.push(k.clone());
                }
                layout_paths(x, out);
            }
        }
        _ => {}
    }
}

enum Seg {
    Field(String),
    /// `{field==true}`: keeps the messages whose boolean field has that value.
    Filter(String, bool),
    Index(usize),
    Slice,
}

fn parse_segments(rest: &str) -> Vec<Seg> {
    let mut segs = Vec::new();
    let mut s = rest;
    while !s.is_empty() {
        if let Some(r) = s.strip_prefix('{') {
            let end = r.find('}').expect("closing brace");
            let (field, value) = r[..end].split_once("==").expect("a filter is field==value");
            segs.push(Seg::Filter(field.to_string(), value.parse().expect("a boolean filter value")));
            s = &r[end + 1..];
        } else if let Some(r) = s.strip_prefix('.') {
            let end = r.find(['.', '[', '{']).unwrap_or(r.len());
            segs.push(Seg::Field(r[..end].to_string()));
            s = &r[end..];
        } else if let Some(r) = s.strip_prefix('[') {
            let end = r.find(']').expect("closing bracket");
            let inner = &r[..end];
            segs.push(if inner.contains(':') { Seg::Slice } else { Seg::Index(inner.parse().expect("index")) });
            s = &r[end + 1..];
        } else {
            panic!("cannot parse message path rest '{rest}'");
        }
    }
    segs
}

fn kind(v: &Value) -> String {
    match v {
        Value::Message(m) => format!("message {}", m.descriptor().full_name()),
        Value::List(l) => format!("list of {}", l.len()),
        other => format!("{other:?}"),
    }
}

/// Numeric leaves the path selects in one message; Err if a field is not in the schema.
fn resolve(msg: &DynamicMessage, segs: &[Seg]) -> Result<usize, String> {
    let mut cur: Vec<Value> = vec![Value::Message(msg.clone())];
    for seg in segs {
        let mut next = Vec::new();
        for v in &cur {
            match (seg, v) {
                (Seg::Field(name), Value::Message(m)) => {
                    let f = m.descriptor().get_field_by_name(name).ok_or_else(|| format!("no field '{name}' in {}", m.descriptor().full_name()))?;
                    next.push(m.get_field(&f).into_owned());
                }
                (Seg::Filter(name, want), Value::Message(m)) => {
                    let f = m.descriptor().get_field_by_name(name).ok_or_else(|| format!("no field '{name}' to filter on in {}", m.descriptor().full_name()))?;
                    match m.get_field(&f).as_bool() {
                        Some(b) if b == *want => next.push(v.clone()),
                        Some(_) => {}
                        None => return Err(format!("filter field '{name}' is not a boolean")),
                    }
                }
                (Seg::Index(i), Value::List(l)) => next.extend(l.get(*i).cloned()),
                (Seg::Slice, Value::List(l)) => next.extend(l.iter().cloned()),
                (_, other) => return Err(format!("cannot apply a path segment to {}", kind(other))),
            }
        }
        cur = next;
    }
    let numeric = |v: &Value| {
        matches!(v, Value::F64(_) | Value::F32(_) | Value::I32(_) | Value::I64(_) | Value::U32(_) | Value::U64(_) | Value::Bool(_) | Value::EnumNumber(_))
    };
    if let Some(bad) = cur.iter().find(|v| !numeric(v)) {
        return Err(format!("path ends in a non-numeric value ({})", kind(bad)));
    }
    Ok(cur.len())
}

fn layouts() -> Vec<(String, serde_json::Value)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("viewer-config");
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .expect("viewer-config")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| (p.display().to_string(), serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).expect("layout JSON")))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn every_layout_path_exists_in_a_fresh_log() {
    let rec = long_cell_log();
    let all = layouts();
    assert!(all.iter().any(|(n, _)| n.ends_with("run.json")) && all.iter().any(|(n, _)| n.ends_with("coexistence.json")));
    // The small-cell layout plots nothing that a small cell (no end walls) lacks.
    let (_, small) = all.iter().find(|(n, _)| n.ends_with("run-small.json")).expect("run-small.json");
    assert!(!small.to_string().contains("/interface"), "run-small.json names /interface");
    let mut checked = 0;
    for (name, layout) in &all {
        assert!(layout["configById"].is_object() && !layout["layout"].is_null(), "{name}: not a layout");
        let mut paths = Vec::new();
        layout_paths(&layout["configById"], &mut paths);
        assert!(!paths.is_empty(), "{name} names no topic");
        for path in paths {
            // The topic is the longest recorded topic the path starts with.
            let (topic, (schema, fds, msgs)) = rec
                .topics
                .iter()
                .filter(|(t, _)| {
                    path == **t || path.starts_with(&format!("{t}.")) || path.starts_with(&format!("{t}[")) || path.starts_with(&format!("{t}{{"))
                })
                .max_by_key(|(t, _)| t.len())
                .unwrap_or_else(|| panic!("{name}: '{path}' names no recorded topic; topics: {:?}", rec.topics.keys()));
            assert!(!msgs.is_empty());
            let segs = parse_segments(&path[topic.len()..]);
            if segs.is_empty() {
                // A topic name (3D panel topics, the log panel): recorded, with messages.
                checked += 1;
                continue;
            }
            let pool = DescriptorPool::decode(fds.as_slice()).expect("schema record decodes");
            let desc = pool.get_message_by_name(schema).expect("schema names its message");
            let mut leaves = 0;
            for m in msgs {
                let dm = DynamicMessage::decode(desc.clone(), m.as_slice()).expect("message decodes");
                leaves += resolve(&dm, &segs).unwrap_or_else(|e| panic!("{name}: '{path}': {e}"));
            }
            assert!(leaves > 0, "{name}: '{path}' selects no value in any of {} messages", msgs.len());
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} paths checked");

    // The per-phase bulk fields the coexistence layout plots are filled.
    let last = v1::Interface::decode(rec.topics[topic::INTERFACE].2.last().unwrap().as_slice()).unwrap();
    let d = tiny_long_cell().diameter_m;
    assert!(last.bulk_margin_m >= 5.0 * d - 1e-15, "{last:?}");
    assert!(last.pressure_liquid_pa > 0.0 && last.pressure_gas_pa > 0.0, "{last:?}");
    assert!(last.bulk_phi_liquid > 2.0 * last.bulk_phi_gas, "slab start keeps a liquid: {last:?}");
}

#[test]
fn foxglove_schema_records_carry_their_imports() {
    let rec = long_cell_log();
    let mut seen = 0;
    for (t, (schema, fds, _)) in &rec.topics {
        if !schema.starts_with("foxglove.") {
            continue;
        }
        seen += 1;
        // Decoding links every import, so this fails on a missing file.
        let pool = DescriptorPool::decode(fds.as_slice()).unwrap_or_else(|e| panic!("{t}: {e}"));
        assert!(pool.get_message_by_name(schema).is_some(), "{t}");
        let files: Vec<String> = pool.files().map(|f| f.name().to_string()).collect();
        assert!(files.iter().any(|f| f == "google/protobuf/timestamp.proto"), "{t}: {files:?}");
        assert!(files.iter().all(|f| f.starts_with("foxglove/") || f.starts_with("google/protobuf/")), "{t}: {files:?}");
        assert!(pool.get_message_by_name("granlog.v1.Particles").is_none(), "{t}: only its own set");
    }
    assert_eq!(seen, 6, "/points /plates /scene /tf /tf_static /log");
}

fn memory_run(cfg: RunConfig) -> MemorySink {
    granlog::run::run_config(cfg, MemorySink::default()).expect("run").1
}

fn decoded<M: Message + Default>(sink: &MemorySink, t: &str) -> Vec<(u64, M)> {
    sink.messages.iter().filter(|m| m.topic == t).map(|m| (m.log_time_ns, M::decode(m.data.as_slice()).expect(t))).collect()
}

fn ts_ns(ts: &Option<prost_types::Timestamp>) -> u64 {
    let ts = ts.as_ref().expect("timestamp set");
    ts.seconds as u64 * 1_000_000_000 + ts.nanos as u64
}

#[test]
fn viewer_levels_select_channels() {
    let base = ["particles.count=60", "contact.contact_time_s=1e-4", "run.duration_s=0.004", "sampling.snapshot_interval_s=0.002"];
    let topics = |level: &str| {
        let mut sets = base.to_vec();
        let l = format!("viewer.level={level}");
        sets.push(&l);
        sets.push("viewer.scene_interval_s=0.002");
        let (summary, sink) = granlog::run::run_config(cfg("small-cell", &sets), MemorySink::default()).expect("run");
        assert_eq!(summary.messages, sink.messages.len() as u64, "level {level}: the summary counts every message");
        let mut t: Vec<String> = sink.topics.iter().map(|(t, _)| t.clone()).collect();
        t.sort();
        t
    };
    let viewer_topics = [topic::POINTS, topic::PLATES, topic::TF, topic::TF_STATIC, topic::LOG, topic::SCENE];
    let off = topics("off");
    assert!(viewer_topics.iter().all(|v| !off.iter().any(|t| t == v)), "{off:?}");
    let light = topics("light");
    assert!(viewer_topics[..5].iter().all(|v| light.iter().any(|t| t == v)), "{light:?}");
    assert!(!light.iter().any(|t| t == topic::SCENE));
    let full = topics("full");
    assert!(viewer_topics.iter().all(|v| full.iter().any(|t| t == v)), "{full:?}");
    assert_eq!(full.len(), off.len() + 6);
    // The default is light.
    assert_eq!(cfg("small-cell", &[]).raw.viewer.level, config::ViewerLevel::Light);
}

/// Largest rounding error of coordinate `c` on axis `a` at `precision`,
/// in a cell of `extent`.
fn coordinate_tol(precision: &str, extent: [f64; 3], a: usize, c: f64) -> f64 {
    match precision {
        "float64" => 0.0,
        "float32" => c.abs() * 2f64.powi(-24),
        _ => extent[a] / 65535.0,
    }
}

/// /points against the /particles snapshots: timestamps, frame, pose,
/// fields, and each coordinate and speed within its rounding. The largest
/// coordinate error relative to the extent.
fn check_points(precision: &str, particles: &[(u64, v1::Particles)], points: &[(u64, fg::PointCloud)], extent: [f64; 3], amp: f64) -> f64 {
    let f32_coords = precision != "float64";
    let tol = |a: usize, c: f64| coordinate_tol(precision, extent, a, c);
    let mut max_err = 0f64;
    for ((tp, p), (tq, q)) in particles.iter().zip(points) {
        assert_eq!(tp, tq);
        assert_eq!(ts_ns(&q.timestamp), *tq, "timestamp = log time");
        assert_eq!(q.frame_id, FRAME_CELL);
        let pose = q.pose.as_ref().expect("pose set");
        let pos = pose.position.as_ref().expect("position set");
        assert_eq!((pos.x, pos.y, pos.z), (0.0, 0.0, 0.0));
        let o = pose.orientation.as_ref().expect("orientation set");
        assert_eq!((o.x, o.y, o.z, o.w), (0.0, 0.0, 0.0, 1.0));
        let names: Vec<&str> = q.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["x", "y", "z", "speed_m_per_s"]);
        let stride = q.point_stride as usize;
        assert_eq!(stride, if f32_coords { 16 } else { 28 });
        assert_eq!(q.data.len(), stride * p.x_m.len());
        let read = |i: usize, field: usize| -> f64 {
            let f = &q.fields[field];
            let at = i * stride + f.offset as usize;
            match fg::packed_element_field::NumericType::try_from(f.r#type).unwrap() {
                fg::packed_element_field::NumericType::Float32 => f32::from_le_bytes(q.data[at..at + 4].try_into().unwrap()) as f64,
                fg::packed_element_field::NumericType::Float64 => f64::from_le_bytes(q.data[at..at + 8].try_into().unwrap()),
                t => panic!("unexpected type {t:?}"),
            }
        };
        for i in 0..p.x_m.len() {
            for (a, src) in [&p.x_m, &p.y_m, &p.z_m].iter().enumerate() {
                let err = (read(i, a) - src[i]).abs();
                assert!(err <= tol(a, src[i]), "{precision}: particle {i} axis {a}: error {err:e}");
                max_err = max_err.max(err / extent[a]);
            }
            let v = (p.vx_m_per_s[i].powi(2) + p.vy_m_per_s[i].powi(2) + p.vz_m_per_s[i].powi(2)).sqrt();
            let v_tol = if precision == "fixed16" { 4.0 * 2.0 * amp * 2.0 * std::f64::consts::PI * 60.0 / 65535.0 } else { 1e-6 * v.max(1e-6) };
            assert!((read(i, 3) - v).abs() <= v_tol, "speed of {i}");
        }
    }
    max_err
}

/// /scene: one sphere of diameter `d` per particle, at the snapshot's
/// positions (rounded alike), colours on 8 bits.
fn check_scenes(precision: &str, sink: &MemorySink, particles: &[(u64, v1::Particles)], extent: [f64; 3], d: f64) {
    let tol = |a: usize, c: f64| coordinate_tol(precision, extent, a, c);
    let scenes: Vec<(u64, fg::SceneUpdate)> = decoded(sink, topic::SCENE);
    assert_eq!(scenes.len(), 3);
    for (t, s) in &scenes {
        let (_, p) = particles.iter().find(|(tp, _)| tp == t).expect("scene at a snapshot time");
        let e = &s.entities[0];
        assert_eq!((e.id.as_str(), e.frame_id.as_str()), (viewer::ENTITY_PARTICLES, FRAME_CELL));
        assert_eq!(e.spheres.len(), p.x_m.len());
        for (i, sp) in e.spheres.iter().enumerate() {
            let pos = sp.pose.as_ref().unwrap().position.as_ref().unwrap();
            for (a, (got, src)) in [(pos.x, p.x_m[i]), (pos.y, p.y_m[i]), (pos.z, p.z_m[i])].into_iter().enumerate() {
                assert!((got - src).abs() <= tol(a, src), "{precision}: sphere {i} axis {a}");
            }
            let col = sp.color.as_ref().unwrap();
            assert!([col.r, col.g, col.b, col.a].iter().all(|c| (c * 255.0 - (c * 255.0).round()).abs() < 1e-9));
            assert_eq!(sp.pose.as_ref().unwrap().orientation.as_ref().unwrap().w, 1.0);
            let size = sp.size.as_ref().unwrap();
            assert_eq!((size.x, size.y, size.z), (d, d, d));
        }
    }
}

/// world → cell once on /tf_static; /plates and /tf follow /wall, at 40 per
/// simulated second and at every snapshot time, never twice at one time.
fn check_plates(sink: &MemorySink, particles: &[(u64, v1::Particles)]) {
    let statics: Vec<(u64, fg::FrameTransform)> = decoded(sink, topic::TF_STATIC);
    assert_eq!(statics.len(), 1);
    assert_eq!((statics[0].1.parent_frame_id.as_str(), statics[0].1.child_frame_id.as_str()), (FRAME_WORLD, FRAME_CELL));
    let walls: Vec<(u64, v1::Wall)> = decoded(sink, topic::WALL);
    let plates: Vec<(u64, fg::SceneUpdate)> = decoded(sink, topic::PLATES);
    let tfs: Vec<(u64, fg::FrameTransform)> = decoded(sink, topic::TF);
    assert!(walls.len() > 5);
    assert!(tfs.iter().all(|(_, f)| (f.parent_frame_id.as_str(), f.child_frame_id.as_str()) == (FRAME_CELL, FRAME_PLATES)));
    for times in [plates.iter().map(|p| p.0).collect::<Vec<_>>(), tfs.iter().map(|p| p.0).collect()] {
        assert!(times.windows(2).all(|w| w[1] > w[0]), "one message per time: {times:?}");
        assert!(times.len() as f64 <= 0.01 * viewer::PLATES_HZ + 1.0 + particles.len() as f64, "{} plates", times.len());
    }
    assert!(plates.len() < walls.len(), "thinned: {} plates for {} /wall", plates.len(), walls.len());
    for (t, _) in particles {
        if walls.iter().any(|(tw, _)| tw == t) {
            assert!(plates.iter().any(|(tp, _)| tp == t), "plates at the snapshot time {t}");
        }
    }
    for (t, w) in &walls {
        let Some((_, pl)) = plates.iter().rfind(|(tp, _)| tp == t) else { continue };
        let cubes = &pl.entities[0].cubes;
        let (b, top) = (&cubes[0], &cubes[1]);
        let inner = |c: &fg::CubePrimitive, sign: f64| c.pose.as_ref().unwrap().position.as_ref().unwrap().z + sign * 0.5 * c.size.as_ref().unwrap().z;
        assert!((inner(b, 1.0) - w.bottom_z_m).abs() < 1e-15 && (inner(top, -1.0) - w.top_z_m).abs() < 1e-15);
        let (_, tf) = tfs.iter().rfind(|(tp, f)| tp == t && f.child_frame_id == FRAME_PLATES).expect("plates frame");
        assert_eq!(tf.translation.as_ref().unwrap().z, w.plate_z_m);
        assert_eq!(tf.rotation.as_ref().unwrap().w, 1.0);
    }
}

#[test]
fn viewer_messages_match_the_simulation_record() {
    for precision in ["float32", "float64", "fixed16"] {
        let pt = format!("viewer.precision={precision}");
        let c = cfg(
            "small-cell",
            &[
                "contact.contact_time_s=1e-4",
                "run.duration_s=0.01",
                "sampling.snapshot_interval_s=0.005",
                "viewer.level=full",
                "viewer.scene_interval_s=0.005",
                &pt,
            ],
        );
        let d = c.diameter_m;
        // Extent each coordinate may take: the cell, a diameter beyond each
        // wall, and the drive amplitude along z.
        let amp = c.drive.map_or(0.0, |dr| dr.amplitude_m);
        let extent = [c.box_m[0] + 2.0 * d, c.box_m[1] + 2.0 * d, c.box_m[2] + 2.0 * amp + 2.0 * d];
        let sink = memory_run(c);
        let particles: Vec<(u64, v1::Particles)> = decoded(&sink, topic::PARTICLES);
        let points: Vec<(u64, fg::PointCloud)> = decoded(&sink, topic::POINTS);
        assert_eq!(particles.len(), 3);
        assert_eq!(points.len(), particles.len(), "one /points per snapshot");
        let max_err = check_points(precision, &particles, &points, extent, amp);
        match precision {
            "float64" => assert_eq!(max_err, 0.0),
            // The rounding is real, and of the size the option promises.
            "fixed16" => assert!(max_err > 0.1 / 65535.0, "{max_err:e}"),
            _ => assert!(max_err > 0.0 && max_err < 1e-7),
        }
        check_scenes(precision, &sink, &particles, extent, d);
        check_plates(&sink, &particles);
        let logs: Vec<(u64, fg::Log)> = decoded(&sink, topic::LOG);
        assert!(logs[0].1.message.starts_with("run started") && logs[0].1.level == fg::log::Level::Info as i32);
        assert!(logs.last().unwrap().1.message.starts_with("run complete"));
    }
}

#[test]
fn turbo_runs_from_dark_blue_through_green_to_dark_red() {
    let (lo, mid, hi) = (viewer::turbo(0.0), viewer::turbo(0.5), viewer::turbo(1.0));
    assert!(lo.b > lo.r && lo.b > lo.g && lo.r + lo.g + lo.b < 0.6, "{lo:?}");
    assert!(mid.g > 0.9 && mid.g > mid.r && mid.g > mid.b, "{mid:?}");
    assert!(hi.r > 0.4 && hi.r > 5.0 * hi.g && hi.r > 5.0 * hi.b, "{hi:?}");
    assert_eq!(viewer::turbo(f64::NAN), lo);
    assert_eq!(viewer::turbo(7.0), hi);
    assert_eq!(viewer::turbo(-1.0), lo);
    // Every channel stays in [0, 1] along the map.
    for k in 0..=100 {
        let c = viewer::turbo(k as f64 / 100.0);
        assert!([c.r, c.g, c.b].iter().all(|v| (0.0..=1.0).contains(v)), "{k}: {c:?}");
    }
}

#[test]
fn fixed16_step_is_a_power_of_two_spanning_at_most_65535_steps() {
    for range in [1e-3, 0.0122, 0.2818, 0.29, 1.0, 65535.0] {
        let s = viewer::fixed16_step(range);
        assert_eq!(s.log2().fract(), 0.0, "{range}: {s} not a power of two");
        let steps = range / s;
        assert!(steps <= 65535.0 && steps > 65535.0 / 2.0, "{range}: {steps} steps");
        // Grid values stay exact in float32 up to 2^17 steps.
        let v = viewer::round_to(0.7 * range, s);
        assert_eq!(v as f32 as f64, v);
    }
}

#[test]
fn a_run_ends_with_a_viewer_frame_at_its_end() {
    // 0.012 s with snapshots every 0.005 s: the last snapshot is at 0.01 s.
    let c = cfg(
        "small-cell",
        &["contact.contact_time_s=1e-4", "run.duration_s=0.012", "sampling.snapshot_interval_s=0.005", "viewer.level=full", "viewer.scene_interval_s=0.005"],
    );
    let end_ns = granlog::record::log_time_ns(c.steps_total as f64 * c.dt_s);
    let sink = memory_run(c);
    let particles: Vec<(u64, v1::Particles)> = decoded(&sink, topic::PARTICLES);
    assert!(particles.last().unwrap().0 < end_ns, "/particles keeps its schedule");
    for t in [topic::POINTS, topic::SCENE, topic::PLATES] {
        let times: Vec<u64> = sink.messages.iter().filter(|m| m.topic == t).map(|m| m.log_time_ns).collect();
        assert_eq!(times.last(), Some(&end_ns), "{t} ends at the run's end");
        assert!(times.windows(2).all(|w| w[1] > w[0]), "{t}: {times:?}");
    }
}
