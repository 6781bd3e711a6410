//! Live view: the run's channels served over the Foxglove WebSocket protocol
//! (`foxglove.websocket.v1`), so that Foxglove or Lichtblick can watch a run
//! while it goes.
//!
//! Only the server side of the protocol that a viewer needs: `serverInfo`,
//! `advertise` (each channel with the FileDescriptorSet the log embeds),
//! `subscribe`/`unsubscribe`, and binary `messageData` (opcode 1). No
//! capabilities (no client publishing, parameters, services or time).
//!
//! The run never waits for a viewer. [`LiveSink`] hands a copy of a message
//! to the server thread only when the channel is due (at most
//! [`LiveOptions::max_rate_hz`] messages a second of wall time per channel),
//! through a queue bounded in bytes; a message that does not fit is dropped.
//! Each client has its own bounded queue, so a client that stalls loses
//! messages instead of holding anything up. The server keeps the latest
//! message of each channel (the last [`LOG_HISTORY`] of `/log`) and sends
//! them at subscription: a client joining mid-run sees the current state at
//! once.
//!
//! The log on disk is untouched: [`LiveSink`] forwards every call to the
//! sink it wraps, unchanged and in order.

use crate::error::Result;
use crate::record::Sink;
use futures_util::{SinkExt, StreamExt};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::Message as WsMessage;
use tokio_tungstenite::tungstenite::handshake::server::{Request, Response};
use tokio_tungstenite::tungstenite::http::HeaderValue;

/// The WebSocket subprotocol of the Foxglove WebSocket protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Default address of `granlog run --live`.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";
/// `/log` lines kept for a client that joins later (one message for every other channel).
pub const LOG_HISTORY: usize = 32;
/// Opcode of a binary `messageData` frame.
const OP_MESSAGE_DATA: u8 = 1;

/// Errors of the live server.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error("live view: cannot listen on {addr}: {cause}")]
    Bind { addr: String, cause: std::io::Error },
    #[error("live view: {0}")]
    Runtime(std::io::Error),
}

/// Settings of the live server.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// Most messages per second of wall time on one channel (`/log` is never thinned).
    pub max_rate_hz: f64,
    /// Bytes of messages on their way from the run to the server thread; past
    /// that, messages are dropped.
    pub queue_bytes: usize,
    /// Frames waiting for one client; past that, that client's frames are dropped.
    pub client_queue_frames: usize,
}

impl Default for LiveOptions {
    fn default() -> Self {
        // 30 snapshots a second is what a 3D panel draws smoothly; the
        // queues hold a few frames of the 23 000-particle long cell (about
        // 1.1 MB a /particles message).
        LiveOptions { max_rate_hz: 30.0, queue_bytes: 32 << 20, client_queue_frames: 64 }
    }
}

/// Counters of the live server, for tests and the end-of-run line.
#[derive(Debug, Default)]
pub struct LiveCounters {
    /// Messages handed to the server thread.
    pub published: AtomicU64,
    /// Messages dropped because the run-to-server queue was full.
    pub dropped_queue: AtomicU64,
    /// Frames dropped because a client's queue was full.
    pub dropped_client: AtomicU64,
    /// Frames queued for clients.
    pub sent: AtomicU64,
    /// Clients that connected.
    pub clients: AtomicU64,
}

#[derive(Debug, Clone)]
struct ChannelInfo {
    id: u32,
    topic: String,
    schema_name: String,
    /// Base64 of the FileDescriptorSet.
    schema_b64: String,
}

enum HubEvent {
    Advertise(ChannelInfo),
    Message { channel: u32, log_time_ns: u64, data: Arc<Vec<u8>> },
    Connected { client: u64, tx: mpsc::Sender<WsMessage> },
    Subscribe { client: u64, subs: Vec<(u32, u32)> },
    Unsubscribe { client: u64, ids: Vec<u32> },
    Disconnected { client: u64 },
    Shutdown,
}

/// A running live server: a thread with a single-threaded tokio runtime.
/// Dropping it closes the connections (after at most about a second of
/// sending what the clients' queues hold) and ends the thread.
pub struct LiveServer {
    events: mpsc::UnboundedSender<HubEvent>,
    in_flight_bytes: Arc<AtomicUsize>,
    queue_bytes: usize,
    next_channel: u32,
    local_addr: SocketAddr,
    counters: Arc<LiveCounters>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl LiveServer {
    /// Listens on `addr` (port 0 picks a free port, see [`Self::local_addr`]).
    pub fn start(addr: &str, opts: &LiveOptions) -> Result<Self, LiveError> {
        let listener =
            std::net::TcpListener::bind(addr).map_err(|cause| LiveError::Bind { addr: addr.to_string(), cause })?;
        let local_addr = listener.local_addr().map_err(LiveError::Runtime)?;
        listener.set_nonblocking(true).map_err(LiveError::Runtime)?;
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .enable_time()
            .build()
            .map_err(LiveError::Runtime)?;
        let (events, rx) = mpsc::unbounded_channel();
        let in_flight_bytes = Arc::new(AtomicUsize::new(0));
        let counters = Arc::new(LiveCounters::default());
        let hub = Hub {
            events: events.clone(),
            in_flight_bytes: in_flight_bytes.clone(),
            counters: counters.clone(),
            client_queue_frames: opts.client_queue_frames.max(1),
            channels: BTreeMap::new(),
            latest: HashMap::new(),
            clients: HashMap::new(),
        };
        let thread = std::thread::Builder::new()
            .name("granlog-live".into())
            .spawn(move || {
                rt.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => {
                            eprintln!("granlog: live view stopped: {e}");
                            return;
                        }
                    };
                    let mut tasks = tokio::task::JoinSet::new();
                    hub.run(listener, rx, &mut tasks).await;
                    // Let the clients' writers send what is queued (the run's
                    // last messages), but never hold the process for long.
                    let _ = tokio::time::timeout(Duration::from_secs(1), async {
                        while tasks.join_next().await.is_some() {}
                    })
                    .await;
                });
            })
            .map_err(LiveError::Runtime)?;
        Ok(LiveServer {
            events,
            in_flight_bytes,
            queue_bytes: opts.queue_bytes,
            next_channel: 1,
            local_addr,
            counters,
            thread: Some(thread),
        })
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    pub fn counters(&self) -> &LiveCounters {
        &self.counters
    }

    /// Announces a protobuf channel; returns its live channel id.
    pub fn advertise(&mut self, topic: &str, schema_name: &str, descriptor_set: &[u8]) -> u32 {
        let id = self.next_channel;
        self.next_channel += 1;
        let info = ChannelInfo {
            id,
            topic: topic.to_string(),
            schema_name: schema_name.to_string(),
            schema_b64: data_encoding::BASE64.encode(descriptor_set),
        };
        // The server thread only ends when this handle is dropped.
        let _ = self.events.send(HubEvent::Advertise(info));
        id
    }

    /// Hands a copy of `data` to the server thread, unless the queue is
    /// full; returns whether it was queued. Never blocks.
    pub fn publish(&self, channel: u32, log_time_ns: u64, data: &[u8]) -> bool {
        self.queue_bytes_free(data.len()) && self.send_message(channel, log_time_ns, data.to_vec())
    }

    fn queue_bytes_free(&self, n: usize) -> bool {
        if self.in_flight_bytes.load(Ordering::Relaxed) + n > self.queue_bytes {
            self.counters.dropped_queue.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        true
    }

    fn send_message(&self, channel: u32, log_time_ns: u64, data: Vec<u8>) -> bool {
        let n = data.len();
        self.in_flight_bytes.fetch_add(n, Ordering::Relaxed);
        self.counters.published.fetch_add(1, Ordering::Relaxed);
        let _ = self.events.send(HubEvent::Message { channel, log_time_ns, data: Arc::new(data) });
        true
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        let _ = self.events.send(HubEvent::Shutdown);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct ClientState {
    tx: mpsc::Sender<WsMessage>,
    /// Subscription id of each subscribed channel.
    subs: HashMap<u32, u32>,
}

/// A message kept for late subscribers: (log time ns, payload).
type Cached = (u64, Arc<Vec<u8>>);

struct Hub {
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
    async fn run(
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

/// Thinning state of one channel of a [`LiveSink`].
struct LiveChannel {
    live_id: u32,
    /// False for `/log`: every line is sent.
    thinned: bool,
    last_sent: Option<Instant>,
    /// The newest message not sent yet (it was not due): sent once due, so
    /// that the viewer always ends on a channel's latest message.
    pending: Option<(u64, Vec<u8>)>,
}

/// A [`Sink`] that records into `inner` exactly as without it, and hands
/// the messages, thinned, to a [`LiveServer`].
pub struct LiveSink<S: Sink> {
    inner: S,
    server: LiveServer,
    /// By the inner sink's channel id.
    channels: HashMap<u16, LiveChannel>,
    min_interval: Duration,
    any_pending: bool,
}

impl<S: Sink> LiveSink<S> {
    pub fn new(inner: S, server: LiveServer, opts: &LiveOptions) -> Self {
        let min_interval =
            if opts.max_rate_hz > 0.0 { Duration::from_secs_f64(1.0 / opts.max_rate_hz) } else { Duration::ZERO };
        LiveSink { inner, server, channels: HashMap::new(), min_interval, any_pending: false }
    }

    pub fn server(&self) -> &LiveServer {
        &self.server
    }

    /// The wrapped sink and the server (which closes when dropped).
    pub fn into_parts(self) -> (S, LiveServer) {
        (self.inner, self.server)
    }

    /// Sends the pending messages that are due (all of them if `all`).
    fn send_pending(&mut self, now: Instant, all: bool) {
        let mut left = false;
        for ch in self.channels.values_mut() {
            if ch.pending.is_none() {
                continue;
            }
            let due = all || ch.last_sent.is_none_or(|t| now.duration_since(t) >= self.min_interval);
            if due {
                if let Some((t, data)) = ch.pending.take() {
                    if self.server.queue_bytes_free(data.len()) {
                        self.server.send_message(ch.live_id, t, data);
                        ch.last_sent = Some(now);
                    }
                }
            } else {
                left = true;
            }
        }
        self.any_pending = left;
    }
}

impl<S: Sink> Sink for LiveSink<S> {
    fn add_channel(&mut self, topic: &str, schema_name: &str) -> Result<u16> {
        let id = self.inner.add_channel(topic, schema_name)?;
        let live_id = self.server.advertise(topic, schema_name, crate::schema::descriptor_set(schema_name));
        // Every /log line is kept: there are few, and each says something.
        let thinned = topic != crate::schema::topic::LOG;
        self.channels.insert(id, LiveChannel { live_id, thinned, last_sent: None, pending: None });
        Ok(id)
    }
    fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> Result<()> {
        self.inner.write(channel, sequence, log_time_ns, data)?;
        let now = Instant::now();
        if let Some(ch) = self.channels.get_mut(&channel) {
            let due = !ch.thinned || ch.last_sent.is_none_or(|t| now.duration_since(t) >= self.min_interval);
            if due {
                if self.server.publish(ch.live_id, log_time_ns, data) {
                    ch.last_sent = Some(now);
                }
                ch.pending = None;
            } else {
                // Reuse the pending buffer: no allocation per message.
                let mut buf = ch.pending.take().map(|(_, b)| b).unwrap_or_default();
                buf.clear();
                buf.extend_from_slice(data);
                ch.pending = Some((log_time_ns, buf));
                self.any_pending = true;
            }
        }
        if self.any_pending {
            self.send_pending(now, false);
        }
        Ok(())
    }
    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        self.inner.metadata(name, values)
    }
    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<()> {
        self.inner.attachment(name, media_type, data)
    }
    fn flush(&mut self) -> Result<()> {
        if self.any_pending {
            self.send_pending(Instant::now(), false);
        }
        self.inner.flush()
    }
    fn finish(&mut self) -> Result<()> {
        // The run's last state goes out whatever the thinning.
        self.send_pending(Instant::now(), true);
        self.inner.finish()
    }
}

pub mod probe;
