//! A minimal Foxglove WebSocket client: connects, subscribes to every
//! advertised channel and counts what arrives. For tests, the benchmarks
//! and the CI check of the live view (`examples/live_client.rs`).

use super::{OP_MESSAGE_DATA, SUBPROTOCOL};
use futures_util::{SinkExt, StreamExt};
use std::collections::{BTreeMap, HashMap};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message as WsMessage;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;

#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    #[error("live probe: {0}")]
    Ws(#[from] tokio_tungstenite::tungstenite::Error),
    #[error("live probe: {0}")]
    Io(#[from] std::io::Error),
    #[error("live probe: {0}")]
    Protocol(String),
}

/// What arrived on one topic.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct TopicReport {
    pub schema_name: String,
    pub messages: u64,
    pub bytes: u64,
    /// From the start of the connection to the first message, s.
    pub first_message_s: Option<f64>,
    /// Log time of the first and the last message, ns.
    pub first_log_time_ns: Option<u64>,
    pub last_log_time_ns: Option<u64>,
    /// The last payload (protobuf), not serialized.
    #[serde(skip)]
    pub last_payload: Vec<u8>,
    /// Base64 FileDescriptorSet the channel was advertised with.
    #[serde(skip)]
    pub schema_b64: String,
}

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ProbeReport {
    /// Subprotocol the server accepted.
    pub subprotocol: Option<String>,
    pub server_name: Option<String>,
    /// From the start of the connection to the handshake's end, s.
    pub connected_s: f64,
    /// From the start of the connection to the first advertise, s.
    pub advertised_s: Option<f64>,
    /// Time listened after the handshake, s.
    pub listened_s: f64,
    /// True when the server closed the connection (the run ended).
    pub closed_by_server: bool,
    pub topics: BTreeMap<String, TopicReport>,
}

/// Connects to `url`, subscribes to every channel and listens for
/// `duration` (or until the server closes, or, with `until_topic`, until
/// that topic's first message).
pub fn probe(url: &str, duration: Duration, until_topic: Option<&str>) -> Result<ProbeReport, ProbeError> {
    let rt = tokio::runtime::Builder::new_current_thread().enable_io().enable_time().build()?;
    rt.block_on(probe_async(url, duration, until_topic))
}

/// What the probe knows while it listens.
struct Listener {
    start: Instant,
    report: ProbeReport,
    /// Subscription id → topic.
    subs: HashMap<u32, String>,
    next_sub: u32,
}

impl Listener {
    /// A text (JSON) message: the server's name, or an advertise, answered
    /// by the subscribe message returned.
    fn on_text(&mut self, text: &str) -> Result<Option<WsMessage>, ProbeError> {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| ProbeError::Protocol(format!("bad JSON: {e}")))?;
        match v["op"].as_str() {
            Some("serverInfo") => self.report.server_name = v["name"].as_str().map(String::from),
            Some("advertise") => {
                self.report.advertised_s.get_or_insert(self.start.elapsed().as_secs_f64());
                let mut list = Vec::new();
                for c in v["channels"].as_array().into_iter().flatten() {
                    let (Some(id), Some(topic)) = (c["id"].as_u64(), c["topic"].as_str()) else {
                        return Err(ProbeError::Protocol(format!("bad channel {c}")));
                    };
                    let t = self.report.topics.entry(topic.to_string()).or_default();
                    t.schema_name = c["schemaName"].as_str().unwrap_or_default().to_string();
                    t.schema_b64 = c["schema"].as_str().unwrap_or_default().to_string();
                    self.subs.insert(self.next_sub, topic.to_string());
                    list.push(serde_json::json!({"id": self.next_sub, "channelId": id}));
                    self.next_sub += 1;
                }
                let op = serde_json::json!({"op": "subscribe", "subscriptions": list});
                return Ok(Some(WsMessage::text(op.to_string())));
            }
            _ => {}
        }
        Ok(None)
    }

    /// A binary message (message data: op, subscription, log time, payload),
    /// counted on its topic; its topic, to see if it is the one awaited.
    fn on_binary(&mut self, b: &[u8]) -> Result<Option<&str>, ProbeError> {
        if b.len() < 13 || b[0] != OP_MESSAGE_DATA {
            return Ok(None);
        }
        let sub = u32::from_le_bytes(b[1..5].try_into().expect("4 bytes"));
        let log_time = u64::from_le_bytes(b[5..13].try_into().expect("8 bytes"));
        let Some(topic) = self.subs.get(&sub) else {
            return Err(ProbeError::Protocol(format!("message for unknown subscription {sub}")));
        };
        let t = self.report.topics.entry(topic.clone()).or_default();
        t.messages += 1;
        t.bytes += (b.len() - 13) as u64;
        t.first_message_s.get_or_insert(self.start.elapsed().as_secs_f64());
        t.first_log_time_ns.get_or_insert(log_time);
        t.last_log_time_ns = Some(log_time);
        t.last_payload = b[13..].to_vec();
        Ok(Some(topic.as_str()))
    }
}

async fn probe_async(url: &str, duration: Duration, until_topic: Option<&str>) -> Result<ProbeReport, ProbeError> {
    let start = Instant::now();
    let mut req = url.into_client_request()?;
    req.headers_mut().insert("sec-websocket-protocol", HeaderValue::from_static(SUBPROTOCOL));
    let config = WebSocketConfig::default().max_message_size(None).max_frame_size(None);
    let (ws, resp) = tokio_tungstenite::connect_async_with_config(req, Some(config), true).await?;
    let report = ProbeReport {
        subprotocol: resp.headers().get("sec-websocket-protocol").and_then(|v| v.to_str().ok()).map(String::from),
        connected_s: start.elapsed().as_secs_f64(),
        ..Default::default()
    };
    let mut l = Listener { start, report, subs: HashMap::new(), next_sub: 0 };
    let (mut write, mut read) = ws.split();
    let listen_from = Instant::now();
    let deadline = tokio::time::Instant::now() + duration;
    loop {
        let msg = match tokio::time::timeout_at(deadline, read.next()).await {
            Err(_) => break,
            Ok(None) => {
                l.report.closed_by_server = true;
                break;
            }
            Ok(Some(Err(e))) => {
                use tokio_tungstenite::tungstenite::Error as E;
                if matches!(e, E::ConnectionClosed | E::AlreadyClosed | E::Protocol(_) | E::Io(_)) {
                    l.report.closed_by_server = true;
                    break;
                }
                return Err(e.into());
            }
            Ok(Some(Ok(m))) => m,
        };
        match msg {
            WsMessage::Text(t) => {
                if let Some(reply) = l.on_text(t.as_str())? {
                    write.send(reply).await?;
                }
            }
            WsMessage::Binary(b) => {
                let topic = l.on_binary(&b)?;
                if topic.is_some() && topic == until_topic {
                    break;
                }
            }
            WsMessage::Close(_) => {
                l.report.closed_by_server = true;
                break;
            }
            _ => {}
        }
    }
    let mut report = l.report;
    report.listened_s = listen_from.elapsed().as_secs_f64();
    let _ = write.close().await;
    Ok(report)
}
