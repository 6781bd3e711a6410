//! The live view (`granlog run --live`): the Foxglove WebSocket protocol as a
//! viewer speaks it, the current state for a client that joins late, a
//! stalled client that cannot hold the run up, and a log that is the same
//! byte for byte with and without the live view.

mod common;
use granlog::live::probe::probe;
use granlog::live::{LiveOptions, LiveServer, LiveSink};
use granlog::record::{McapSink, Sink};
use granlog::schema::{self, foxglove as fg, v1};
use prost::Message;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::time::{Duration, Instant};

fn server() -> LiveServer {
    LiveServer::start("127.0.0.1:0", &LiveOptions::default()).expect("listen")
}

fn url(s: &LiveServer) -> String {
    format!("ws://{}", s.local_addr())
}

#[test]
fn a_client_that_joins_late_gets_the_latest_message_of_each_channel_at_once() {
    let mut s = server();
    let schema_name = schema::schema_name("/points").unwrap();
    let points = s.advertise("/points", schema_name, schema::descriptor_set(schema_name));
    let log = s.advertise("/log", "foxglove.Log", schema::descriptor_set("foxglove.Log"));
    for k in 0..3u64 {
        assert!(s.publish(points, 1000 + k, &[k as u8; 10]));
        assert!(s.publish(log, 2000 + k, &[9, k as u8]));
    }
    // Let the server thread take them before the client connects.
    std::thread::sleep(Duration::from_millis(200));
    let r = probe(&url(&s), Duration::from_secs(5), Some("/points")).expect("probe");
    assert_eq!(r.subprotocol.as_deref(), Some(granlog::live::SUBPROTOCOL));
    assert!(r.server_name.as_deref().unwrap().starts_with("granlog"));
    let p = &r.topics["/points"];
    assert_eq!(p.schema_name, "foxglove.PointCloud");
    let descriptor = data_encoding::BASE64.decode(p.schema_b64.as_bytes()).unwrap();
    assert_eq!(descriptor, schema::descriptor_set("foxglove.PointCloud"), "the log's own schema");
    // Only the latest /points, at once.
    assert_eq!((p.messages, p.last_log_time_ns), (1, Some(1002)));
    assert_eq!(p.last_payload, vec![2u8; 10]);
    assert!(p.first_message_s.unwrap() < 1.0, "{:?}", p.first_message_s);
    // Every /log line so far (subscription order puts /log after /points,
    // so it may not have arrived before the probe stopped; ask again).
    let r = probe(&url(&s), Duration::from_secs(5), None).expect("probe");
    assert_eq!(r.topics["/log"].messages, 3);
    assert_eq!(r.topics["/points"].messages, 1);
}

#[test]
fn a_stalled_client_never_blocks_the_run_and_loses_messages_instead() {
    use granlog::live::probe::ProbeError;
    let mut s = server();
    let ch = s.advertise("/particles", "granlog.v1.Particles", schema::DESCRIPTOR_SET);
    // A client that subscribes and then never reads.
    let stream = std::net::TcpStream::connect(s.local_addr()).unwrap();
    let (mut ws, _) = tokio_tungstenite::tungstenite::client(url(&s), stream)
        .map_err(|e| ProbeError::Protocol(e.to_string()))
        .unwrap();
    loop {
        let m = ws.read().unwrap();
        if m.to_text().is_ok_and(|t| t.contains("\"advertise\"")) {
            break;
        }
    }
    let sub = serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ch}]});
    ws.send(tokio_tungstenite::tungstenite::Message::text(sub.to_string())).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    // 2 GB offered; the client's socket takes a few MB.
    let big = vec![1u8; 1 << 20];
    let t = Instant::now();
    for k in 0..2000 {
        s.publish(ch, k, &big);
    }
    let publish_s = t.elapsed().as_secs_f64();
    let c = s.counters();
    let dropped = c.dropped_queue.load(std::sync::atomic::Ordering::Relaxed)
        + c.dropped_client.load(std::sync::atomic::Ordering::Relaxed);
    assert!(dropped > 1000, "a stalled client must lose messages, dropped {dropped}");
    assert!(publish_s < 10.0, "publishing took {publish_s} s");
    let t = Instant::now();
    drop(s);
    assert!(t.elapsed() < Duration::from_secs(5), "closing took {:?}", t.elapsed());
    drop(ws);
}

/// Every call a run makes on its sink, to replay into other sinks.
#[derive(Default)]
struct CallLog {
    calls: Vec<Call>,
}

enum Call {
    Channel(String, String),
    Write(u16, u32, u64, Vec<u8>),
    Metadata(String, BTreeMap<String, String>),
    Attachment(String, String, Vec<u8>),
    Flush,
    Finish,
}

impl Sink for CallLog {
    fn add_channel(&mut self, topic: &str, schema_name: &str) -> granlog_sim::Result<u16> {
        let n = self.calls.iter().filter(|c| matches!(c, Call::Channel(..))).count();
        self.calls.push(Call::Channel(topic.into(), schema_name.into()));
        Ok(n as u16 + 1)
    }
    fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> granlog_sim::Result<()> {
        self.calls.push(Call::Write(channel, sequence, log_time_ns, data.to_vec()));
        Ok(())
    }
    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> granlog_sim::Result<()> {
        self.calls.push(Call::Metadata(name.into(), values.clone()));
        Ok(())
    }
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> granlog_sim::Result<()> {
        self.calls.push(Call::Attachment(name.into(), media_type.into(), data.to_vec()));
        Ok(())
    }
    fn flush(&mut self) -> granlog_sim::Result<()> {
        self.calls.push(Call::Flush);
        Ok(())
    }
    fn finish(&mut self) -> granlog_sim::Result<()> {
        self.calls.push(Call::Finish);
        Ok(())
    }
}

fn replay(calls: &[Call], sink: &mut dyn Sink, pace: Duration) {
    for c in calls {
        match c {
            Call::Channel(t, s) => {
                sink.add_channel(t, s).unwrap();
            }
            Call::Write(ch, seq, t, d) => {
                sink.write(*ch, *seq, *t, d).unwrap();
                std::thread::sleep(pace);
            }
            Call::Metadata(n, v) => sink.metadata(n, v).unwrap(),
            Call::Attachment(n, m, d) => sink.attachment(n, m, d).unwrap(),
            Call::Flush => sink.flush().unwrap(),
            Call::Finish => sink.finish().unwrap(),
        }
    }
}

fn quick() -> granlog::config::RunConfig {
    common::cfg(
        "small-cell",
        &[
            "contact.contact_time_s=1e-4",
            "run.duration_s=0.06",
            "sampling.snapshot_interval_s=0.01",
            "viewer.level=full",
        ],
    )
}

#[test]
fn the_log_is_byte_for_byte_the_same_with_the_live_view_and_a_client() {
    // One run's calls, chunk boundaries included, replayed into a plain
    // MCAP sink and into a live sink with a subscribed client: the run's
    // wall-clock parts (flush times, /stats.steps_per_wall_s) are then the
    // same for both, and only the live view differs.
    let (_, calls) = granlog::run::run_config(quick(), CallLog::default()).unwrap();
    assert!(calls.calls.iter().filter(|c| matches!(c, Call::Flush)).count() >= 1);
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("plain.mcap"), dir.path().join("live.mcap"));
    replay(&calls.calls, &mut McapSink::create(&a, false).unwrap(), Duration::ZERO);

    let s = server();
    let u = url(&s);
    let client = std::thread::spawn(move || probe(&u, Duration::from_secs(30), None).unwrap());
    std::thread::sleep(Duration::from_millis(300));
    let mut live = LiveSink::new(McapSink::create(&b, false).unwrap(), s, &LiveOptions::default());
    // Paced so that the thinning both sends and holds back messages.
    replay(&calls.calls, &mut live, Duration::from_micros(300));
    let (_, server) = live.into_parts();
    drop(server);
    let report = client.join().unwrap();
    assert!(report.closed_by_server);

    let (plain, with_live) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(plain.len() > 10_000);
    assert!(plain == with_live, "the log differs with --live ({} and {} bytes)", plain.len(), with_live.len());

    // The client saw the run, decodably, and ended on its last state.
    let points = &report.topics["/points"];
    assert!(points.messages >= 1);
    let cloud = fg::PointCloud::decode(&points.last_payload[..]).unwrap();
    assert_eq!(cloud.data.len(), cloud.point_stride as usize * quick().n_particles);
    let last_points = calls
        .calls
        .iter()
        .filter_map(|c| match c {
            Call::Write(ch, _, t, _) if *ch == channel_of(&calls.calls, "/points") => Some(*t),
            _ => None,
        })
        .next_back();
    assert_eq!(points.last_log_time_ns, last_points, "the live view ends on the run's last /points");
    let log = fg::Log::decode(&report.topics["/log"].last_payload[..]).unwrap();
    assert!(log.message.contains("run complete"), "{}", log.message);
    for t in ["/particles", "/stats", "/plates", "/scene", "/tf", "/tf_static"] {
        assert!(report.topics[t].messages >= 1, "{t} never arrived");
    }
}

fn channel_of(calls: &[Call], topic: &str) -> u16 {
    let k = calls
        .iter()
        .filter_map(|c| match c {
            Call::Channel(t, _) => Some(t),
            _ => None,
        })
        .position(|t| t == topic)
        .unwrap();
    k as u16 + 1
}

/// (topic, log time, bytes) of every message, /stats.steps_per_wall_s
/// zeroed (the one field that measures the machine), with the metadata and
/// attachments.
/// (topic, log time, payload) of each message.
type Messages = Vec<(String, u64, Vec<u8>)>;

fn physical(path: &std::path::Path) -> (Messages, Vec<String>) {
    let bytes = std::fs::read(path).unwrap();
    let mut msgs = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let data = if m.channel.topic == "/stats" {
            let mut s = v1::Stats::decode(&m.data[..]).unwrap();
            s.steps_per_wall_s = 0.0;
            s.encode_to_vec()
        } else {
            m.data.to_vec()
        };
        msgs.push((m.channel.topic.clone(), m.log_time, data));
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut other = Vec::new();
    for (i, _) in summary.metadata_indexes.iter().enumerate() {
        let mut md = mcap::read::metadata(&bytes, &summary.metadata_indexes[i]).unwrap();
        // The kernels' trial timings are facts of the moment, not of the run.
        md.metadata.remove("kernels");
        other.push(format!("{}: {:?}", md.name, md.metadata));
    }
    for a in &summary.attachment_indexes {
        let att = mcap::read::attachment(&bytes, a).unwrap();
        other.push(format!("{} {} {}", att.name, att.media_type, att.data.len()));
    }
    (msgs, other)
}

#[test]
fn granlog_run_live_serves_the_run_and_records_the_same_log() {
    let dir = tempfile::tempdir().unwrap();
    let sets = ["contact.contact_time_s=1e-4", "sampling.snapshot_interval_s=0.01"];
    let args = |out: &std::path::Path| {
        let mut a: Vec<String> =
            vec!["run".into(), "--preset".into(), "small-cell".into(), "--duration".into(), "0.3".into()];
        for s in sets {
            a.push("--set".into());
            a.push(s.into());
        }
        a.extend(["--quiet".into(), "--output".into(), out.display().to_string()]);
        a
    };
    let (plain, live) = (dir.path().join("plain.mcap"), dir.path().join("live.mcap"));
    let st = std::process::Command::new(common::bin()).args(args(&plain)).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));

    let mut child = std::process::Command::new(common::bin())
        .args(args(&live))
        .args(["--live", "127.0.0.1:0"])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let addr = loop {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "no live address printed");
        if let Some(i) = line.find("ws://") {
            break line[i..].split_whitespace().next().unwrap().to_string();
        }
    };
    let report = probe(&addr, Duration::from_secs(120), None).expect("probe");
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    assert!(child.wait().unwrap().success());
    assert!(report.closed_by_server, "the server closes when the run ends");
    let cloud = fg::PointCloud::decode(&report.topics["/points"].last_payload[..]).unwrap();
    assert_eq!(cloud.data.len(), cloud.point_stride as usize * common::cfg("small-cell", &[]).n_particles);
    assert_eq!(physical(&plain), physical(&live), "the recorded messages differ with --live");
}

#[test]
fn a_taken_port_is_refused_before_the_output_is_created() {
    let s = server();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let st = std::process::Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.01", "--quiet", "--live"])
        .arg(s.local_addr().to_string())
        .arg("--output")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("cannot listen"), "{}", String::from_utf8_lossy(&st.stderr));
    assert!(!out.exists());
}
