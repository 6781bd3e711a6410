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
//!
//! `sink.rs` holds the sink, `hub.rs` the server thread's hub and client
//! tasks; [`LiveServer`] here starts that thread and talks to it.

mod hub;
mod sink;

pub use sink::LiveSink;

use hub::Hub;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Duration;
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::Message as WsMessage;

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
        let hub = Hub::new(events.clone(), in_flight_bytes.clone(), counters.clone(), opts.client_queue_frames.max(1));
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

pub mod probe;
