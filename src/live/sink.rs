//! [`LiveSink`]: the recording sink, wrapped; every call goes to it
//! unchanged, and thinned copies of the messages go to the live server.

use super::{LiveOptions, LiveServer};
use granlog_sim::error::Result;
use crate::record::Sink;
use std::collections::{BTreeMap, HashMap};
use std::time::{Duration, Instant};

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
