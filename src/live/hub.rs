//! The server thread's side: the hub that advertises channels, keeps each
//! channel's latest message for late subscribers and fans messages out to
//! the clients' bounded queues, and one task per client connection.

use super::{ChannelInfo, HubEvent, LOG_HISTORY, LiveCounters, OP_MESSAGE_DATA, SUBPROTOCOL};
use futures_util::{SinkExt, StreamExt};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::Message as WsMessage;
use tokio_tungstenite::tungstenite::handshake::server::{Request, Response};
use tokio_tungstenite::tungstenite::http::HeaderValue;

struct ClientState {
    tx: mpsc::Sender<WsMessage>,
    /// Subscription id of each subscribed channel.
    subs: HashMap<u32, u32>,
}

/// A message kept for late subscribers: (log time ns, payload).
type Cached = (u64, Arc<Vec<u8>>);

pub(super) struct Hub {
    events: mpsc::UnboundedSender<HubEvent>,
    in_flight_bytes: Arc<AtomicUsize>,
    counters: Arc<LiveCounters>,
    client_queue_frames: usize,
    channels: BTreeMap<u32, ChannelInfo>,
    /// Latest messages of each channel (log time, payload), oldest first.
    latest: HashMap<u32, VecDeque<Cached>>,
    clients: HashMap<u64, ClientState>,
}

fn message_frame(subscription: u32, log_time_ns: u64, data: &[u8]) -> WsMessage {
    let mut f = Vec::with_capacity(13 + data.len());
    f.push(OP_MESSAGE_DATA);
    f.extend_from_slice(&subscription.to_le_bytes());
    f.extend_from_slice(&log_time_ns.to_le_bytes());
    f.extend_from_slice(data);
    WsMessage::binary(f)
}

fn advertise_json(channels: &[&ChannelInfo]) -> WsMessage {
    let list: Vec<_> = channels
        .iter()
        .map(|c| {
            serde_json::json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": "protobuf",
                "schemaName": c.schema_name,
                "schema": c.schema_b64,
                "schemaEncoding": "protobuf",
            })
        })
        .collect();
    WsMessage::text(serde_json::json!({"op": "advertise", "channels": list}).to_string())
}

impl Hub {
    pub(super) fn new(
        events: mpsc::UnboundedSender<HubEvent>,
        in_flight_bytes: Arc<AtomicUsize>,
        counters: Arc<LiveCounters>,
        client_queue_frames: usize,
    ) -> Self {
        Hub { events, in_flight_bytes, counters, client_queue_frames, channels: BTreeMap::new(), latest: HashMap::new(), clients: HashMap::new() }
    }

    pub(super) async fn run(
        mut self,
        listener: tokio::net::TcpListener,
        mut rx: mpsc::UnboundedReceiver<HubEvent>,
        tasks: &mut tokio::task::JoinSet<()>,
    ) {
        let mut next_client = 0u64;
        loop {
            tokio::select! {
                ev = rx.recv() => match ev {
                    None | Some(HubEvent::Shutdown) => break,
                    Some(ev) => self.handle(ev),
                },
                acc = listener.accept() => {
                    if let Ok((stream, _)) = acc {
                        next_client += 1;
                        self.counters.clients.fetch_add(1, Ordering::Relaxed);
                        tasks.spawn(serve_client(next_client, stream, self.events.clone(), self.client_queue_frames));
                    }
                }
            }
        }
        // Dropping the senders lets each writer send its queue and close.
        self.clients.clear();
    }

    fn handle(&mut self, ev: HubEvent) {
        match ev {
            HubEvent::Advertise(info) => {
                let msg = advertise_json(&[&info]);
                self.channels.insert(info.id, info);
                let ids: Vec<u64> = self.clients.keys().copied().collect();
                for c in ids {
                    self.send_control(c, msg.clone());
                }
            }
            HubEvent::Message { channel, log_time_ns, data } => {
                self.in_flight_bytes.fetch_sub(data.len(), Ordering::Relaxed);
                let depth = match self.channels.get(&channel) {
                    Some(c) if c.topic == crate::schema::topic::LOG => LOG_HISTORY,
                    _ => 1,
                };
                for client in self.clients.values() {
                    if let Some(&sub) = client.subs.get(&channel) {
                        match client.tx.try_send(message_frame(sub, log_time_ns, &data)) {
                            Ok(()) => self.counters.sent.fetch_add(1, Ordering::Relaxed),
                            Err(_) => self.counters.dropped_client.fetch_add(1, Ordering::Relaxed),
                        };
                    }
                }
                let q = self.latest.entry(channel).or_default();
                q.push_back((log_time_ns, data));
                while q.len() > depth {
                    q.pop_front();
                }
            }
            HubEvent::Connected { client, tx } => {
                let info = serde_json::json!({
                    "op": "serverInfo",
                    "name": concat!("granlog ", env!("CARGO_PKG_VERSION")),
                    "capabilities": [],
                    "supportedEncodings": [],
                    "metadata": {},
                    "sessionId": format!("{}-{}", std::process::id(), client),
                });
                self.clients.insert(client, ClientState { tx, subs: HashMap::new() });
                self.send_control(client, WsMessage::text(info.to_string()));
                if !self.channels.is_empty() {
                    let all: Vec<&ChannelInfo> = self.channels.values().collect();
                    let msg = advertise_json(&all);
                    self.send_control(client, msg);
                }
            }
            HubEvent::Subscribe { client, subs } => {
                let Some(state) = self.clients.get_mut(&client) else {
                    return;
                };
                for (sub, channel) in subs {
                    if !self.channels.contains_key(&channel) {
                        continue;
                    }
                    state.subs.insert(channel, sub);
                    // The current state at once: the cached latest messages.
                    for (t, data) in self.latest.get(&channel).into_iter().flatten() {
                        match state.tx.try_send(message_frame(sub, *t, data)) {
                            Ok(()) => self.counters.sent.fetch_add(1, Ordering::Relaxed),
                            Err(_) => self.counters.dropped_client.fetch_add(1, Ordering::Relaxed),
                        };
                    }
                }
            }
            HubEvent::Unsubscribe { client, ids } => {
                if let Some(state) = self.clients.get_mut(&client) {
                    state.subs.retain(|_, sub| !ids.contains(sub));
                }
            }
            HubEvent::Disconnected { client } => {
                self.clients.remove(&client);
            }
            HubEvent::Shutdown => {}
        }
    }

    /// A control message that the client cannot do without: a client whose
    /// queue cannot take it is disconnected (it may reconnect).
    fn send_control(&mut self, client: u64, msg: WsMessage) {
        if let Some(state) = self.clients.get(&client) {
            if state.tx.try_send(msg).is_err() {
                self.clients.remove(&client);
            }
        }
    }
}

/// The ops a client may send that this server acts on.
#[derive(serde::Deserialize)]
#[serde(tag = "op", rename_all = "camelCase")]
enum ClientOp {
    Subscribe {
        subscriptions: Vec<Subscription>,
    },
    #[serde(rename_all = "camelCase")]
    Unsubscribe {
        subscription_ids: Vec<u32>,
    },
}

#[derive(serde::Deserialize)]
#[serde(rename_all = "camelCase")]
struct Subscription {
    id: u32,
    channel_id: u32,
}

async fn serve_client(
    client: u64,
    stream: tokio::net::TcpStream,
    events: mpsc::UnboundedSender<HubEvent>,
    queue_frames: usize,
) {
    let _ = stream.set_nodelay(true);
    // Echo the Foxglove subprotocol when offered (viewers offer it; a plain
    // WebSocket client that does not is served the same way).
    let callback = |req: &Request, mut resp: Response| {
        let offered = req
            .headers()
            .get_all("sec-websocket-protocol")
            .iter()
            .filter_map(|v| v.to_str().ok())
            .any(|v| v.split(',').any(|p| p.trim() == SUBPROTOCOL));
        if offered {
            resp.headers_mut().insert("sec-websocket-protocol", HeaderValue::from_static(SUBPROTOCOL));
        }
        Ok(resp)
    };
    let Ok(ws) = tokio_tungstenite::accept_hdr_async(stream, callback).await else {
        return;
    };
    let (mut write, mut read) = ws.split();
    let (tx, mut rx) = mpsc::channel::<WsMessage>(queue_frames);
    if events.send(HubEvent::Connected { client, tx }).is_err() {
        return;
    }
    let writer = async {
        while let Some(m) = rx.recv().await {
            if write.send(m).await.is_err() {
                return;
            }
        }
        let _ = write.close().await;
    };
    let reader = async {
        while let Some(Ok(m)) = read.next().await {
            let text = match &m {
                WsMessage::Text(t) => t.as_str(),
                WsMessage::Close(_) => break,
                _ => continue,
            };
            // Ops this server does not offer are ignored, as the protocol asks.
            match serde_json::from_str::<ClientOp>(text) {
                Ok(ClientOp::Subscribe { subscriptions }) => {
                    let subs = subscriptions.into_iter().map(|s| (s.id, s.channel_id)).collect();
                    let _ = events.send(HubEvent::Subscribe { client, subs });
                }
                Ok(ClientOp::Unsubscribe { subscription_ids }) => {
                    let _ = events.send(HubEvent::Unsubscribe { client, ids: subscription_ids });
                }
                Err(_) => {}
            }
        }
    };
    // The writer ends when the hub drops this client (shutdown); the reader
    // when the client goes away.
    tokio::select! {
        _ = writer => {}
        _ = reader => {}
    }
    let _ = events.send(HubEvent::Disconnected { client });
}
