//! Restart files: `granlog run --checkpoint-every SECONDS` writes one, and
//! `granlog run --resume FILE --output NEW.mcap` continues the run into a
//! new log segment whose messages are byte-identical to the uninterrupted
//! run's (except `/stats.steps_per_wall_s`, which measures the machine).
//!
//! Checkpoints are taken in *simulated* time, at the first window end at or
//! after each multiple of SECONDS, so that where they fall is deterministic
//! and the observer's window accumulators are empty there (they restart
//! exactly). A checkpoint holds the resolved config (as the TOML that
//! `granlog config` prints), the whole [`SimState`] and the positions of the
//! last neighbour-list build, so the resumed run rebuilds its lists at the
//! same steps and even `/stats.neighbour_rebuilds` continues unchanged.
//!
//! File format (little endian): [`MAGIC`], u32 format version
//! ([`FORMAT_VERSION`]), u64 payload length, payload (postcard of
//! [`Payload`]), u32 CRC-32 of the payload. Written atomically: a temporary
//! file is written, fsynced and renamed over the previous checkpoint, so a
//! kill at any moment leaves the last good checkpoint in place.

use crate::config::{self, RunConfig};
use crate::event::EventSim;
use crate::event::snapshot::EngineState;
use crate::error::{Error, Result};
use crate::schema::atomic::write_atomic;
use crate::record::RecorderState;
use crate::run::RunHooks;
use crate::state::SimState;
use crate::step::Simulation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const MAGIC: &[u8; 19] = b"granlog-checkpoint\n";
/// Version 2 added the event engine's state; version 1 files (soft runs)
/// still read.
pub const FORMAT_VERSION: u32 = 2;
const HEADER_LEN: usize = MAGIC.len() + 4 + 8;
/// Refuse checkpoints claiming more than this (≈ 50 M particles).
const MAX_PAYLOAD: u64 = 8 << 30;

/// What a checkpoint holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Payload {
    pub granlog_version: String,
    /// The resolved config as `granlog config` prints it.
    pub config_toml: String,
    pub state: SimState,
    /// Positions at the last neighbour-list build.
    pub neighbour_ref: [Vec<f64>; 3],
    /// The log the checkpointed run was writing.
    pub log: String,
    /// What the recorder remembers (the viewer's overlap warnings).
    pub recorder: RecorderState,
    /// The event engine's whole state (delayed states, cells, pending
    /// events); None for a soft run.
    pub event: Option<EngineState>,
}

/// A version 1 payload (soft runs only).
#[derive(Deserialize)]
struct PayloadV1 {
    granlog_version: String,
    config_toml: String,
    state: SimState,
    neighbour_ref: [Vec<f64>; 3],
    log: String,
    recorder: RecorderState,
}

/// Serializes a checkpoint of `sim` and the recorder state `rec`.
pub fn encode(sim: &Simulation, rec: RecorderState, log: &Path) -> Result<Vec<u8>> {
    let nl = &sim.ws.neighbours;
    let payload = Payload {
        granlog_version: env!("CARGO_PKG_VERSION").to_string(),
        config_toml: config::to_toml(&sim.cfg)?,
        state: sim.state.clone(),
        neighbour_ref: [nl.ref_x.to_vec(), nl.ref_y.to_vec(), nl.ref_z.to_vec()],
        log: log.display().to_string(),
        recorder: rec,
        event: None,
    };
    frame(&payload)
}

/// Serializes a checkpoint of the event engine `sim` (at a window's end).
pub(crate) fn encode_event(sim: &EventSim, rec: RecorderState, log: &Path) -> Result<Vec<u8>> {
    let snap = sim.snapshot();
    let payload = Payload {
        granlog_version: env!("CARGO_PKG_VERSION").to_string(),
        config_toml: config::to_toml(&sim.cfg)?,
        state: snap.state.clone(),
        neighbour_ref: [Vec::new(), Vec::new(), Vec::new()],
        log: log.display().to_string(),
        recorder: rec,
        event: Some(snap),
    };
    frame(&payload)
}

fn frame(payload: &Payload) -> Result<Vec<u8>> {
    let body = postcard::to_stdvec(payload).map_err(|source| Error::Encode { what: "checkpoint", source })?;
    let mut out = Vec::with_capacity(HEADER_LEN + body.len() + 4);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
    Ok(out)
}

/// Parses checkpoint bytes; `path` names them in errors.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Payload> {
    let bad = |message: String| Error::BadCheckpoint { path: path.to_path_buf(), message };
    if bytes.is_empty() {
        return Err(bad("empty file".into()));
    }
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(bad("not a granlog checkpoint (bad magic bytes)".into()));
    }
    if bytes.len() < HEADER_LEN {
        return Err(bad(format!("truncated: {} bytes, the header alone is {HEADER_LEN}", bytes.len())));
    }
    let version = u32::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 4].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION && version != 1 {
        return Err(bad(format!("checkpoint format version {version}; this granlog reads versions 1 to {FORMAT_VERSION}")));
    }
    let len = u64::from_le_bytes(bytes[MAGIC.len() + 4..HEADER_LEN].try_into().expect("8 bytes"));
    let available = (bytes.len() - HEADER_LEN) as u64;
    if len > MAX_PAYLOAD || len.saturating_add(4) != available {
        return Err(bad(format!(
            "truncated or padded: header says {len} payload bytes + 4 CRC bytes, the file has {available} after the header"
        )));
    }
    let body = &bytes[HEADER_LEN..HEADER_LEN + len as usize];
    let saved = u32::from_le_bytes(bytes[HEADER_LEN + len as usize..].try_into().expect("4 bytes"));
    let calculated = crc32fast::hash(body);
    if saved != calculated {
        return Err(bad(format!("CRC mismatch (saved {saved:08x}, computed {calculated:08x}): the file is corrupt")));
    }
    let malformed = |e: postcard::Error| bad(format!("malformed payload: {e}"));
    if version == 1 {
        let p: PayloadV1 = postcard::from_bytes(body).map_err(malformed)?;
        let PayloadV1 { granlog_version, config_toml, state, neighbour_ref, log, recorder } = p;
        return Ok(Payload { granlog_version, config_toml, state, neighbour_ref, log, recorder, event: None });
    }
    let p: Payload = postcard::from_bytes(body).map_err(malformed)?;
    Ok(p)
}

pub fn read(path: &Path) -> Result<Payload> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.len() > MAX_PAYLOAD + HEADER_LEN as u64 + 4 {
        return Err(Error::BadCheckpoint { path: path.to_path_buf(), message: format!("{} bytes is too large", meta.len()) });
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode(path, &bytes)
}

/// A run continued from a checkpoint.
pub struct Resumed {
    pub sim: Simulation,
    pub recorder: RecorderState,
    pub checkpoint: PathBuf,
    pub payload_log: String,
}

/// Rebuilds the simulation of a checkpoint. `sets` are applied to the
/// checkpoint's config (only run.duration_s and run.threads may differ
/// without changing the physics; the CLI allows just those).
pub fn resume(path: &Path, sets: &[String]) -> Result<Resumed> {
    let p = read(path)?;
    let bad = |message: String| Error::BadCheckpoint { path: path.to_path_buf(), message };
    if p.granlog_version != env!("CARGO_PKG_VERSION") {
        eprintln!(
            "granlog: warning: {} was written by granlog {}, this is {}; the continuation may differ from the original run",
            path.display(),
            p.granlog_version,
            env!("CARGO_PKG_VERSION")
        );
    }
    if p.event.is_some() {
        return Err(bad("an event-engine checkpoint; resume it with the event engine".into()));
    }
    let raw = config::load_str(&p.config_toml, path, sets)?;
    let cfg: RunConfig = config::resolve(raw)?;
    let n = cfg.n_particles;
    let s = &p.state;
    let arrays = [&s.particles.x, &s.particles.y, &s.particles.z, &s.particles.vx, &s.particles.vy, &s.particles.vz];
    let forces = [&s.particles.fx, &s.particles.fy, &s.particles.fz];
    let refs = p.neighbour_ref.iter();
    if arrays.iter().chain(forces.iter()).map(|a| a.len()).chain(refs.map(|a| a.len())).any(|len| len != n) {
        return Err(bad(format!("state arrays do not all have the config's {n} particles")));
    }
    if arrays.iter().chain(forces.iter()).any(|a| a.iter().any(|v| !v.is_finite())) {
        return Err(bad("state holds non-finite positions, velocities or forces".into()));
    }
    if s.step == 0 {
        return Err(bad("state is at step 0; start a new run instead".into()));
    }
    if s.step >= cfg.steps_total {
        return Err(Error::config(
            "run.duration_s",
            format!(
                "the checkpoint is at t = {} s (step {}), at or past the end of the run ({} s); give a longer --duration",
                s.step as f64 * cfg.dt_s,
                s.step,
                cfg.steps_total as f64 * cfg.dt_s
            ),
        ));
    }
    let mut ids: Vec<u32> = s.particles.id.clone();
    if ids.is_empty() {
        ids = (0..n as u32).collect();
    }
    let mut seen = vec![false; n];
    if ids.len() != n || ids.iter().any(|&i| (i as usize) >= n || std::mem::replace(&mut seen[i as usize], true)) {
        return Err(bad("particle ids are not a permutation of 0..N".into()));
    }
    let [rx, ry, rz] = p.neighbour_ref;
    let sim = Simulation::resume(cfg, p.state, [&rx, &ry, &rz]).map_err(|e| bad(e.to_string()))?;
    if sim.state.particles.id != ids {
        return Err(bad("storage order changed while restoring".into()));
    }
    Ok(Resumed { sim, recorder: p.recorder, checkpoint: path.to_path_buf(), payload_log: p.log })
}

/// An event-engine run continued from a checkpoint.
pub struct ResumedEvent {
    pub sim: EventSim,
    pub recorder: RecorderState,
    pub checkpoint: PathBuf,
    pub payload_log: String,
}

/// Whether the checkpoint at `path` is an event engine's.
pub fn is_event(path: &Path) -> Result<bool> {
    Ok(read(path)?.event.is_some())
}

/// Rebuilds the event engine of a checkpoint, exactly as it was (its
/// pending events included), so the continuation is bit-identical. `sets`
/// as for [`resume`].
pub fn resume_event(path: &Path, sets: &[String]) -> Result<ResumedEvent> {
    let p = read(path)?;
    let bad = |message: String| Error::BadCheckpoint { path: path.to_path_buf(), message };
    if p.granlog_version != env!("CARGO_PKG_VERSION") {
        eprintln!("granlog: warning: {} was written by granlog {}, this is {}; the continuation may differ", path.display(), p.granlog_version, env!("CARGO_PKG_VERSION"));
    }
    let Some(snap) = p.event else { return Err(bad("a soft-engine checkpoint, not an event engine's".into())) };
    let cfg: RunConfig = config::resolve(config::load_str(&p.config_toml, path, sets)?)?;
    if cfg.engine != config::EngineKind::Event {
        return Err(Error::config("--engine", "an event-engine checkpoint continues with the event engine only"));
    }
    let step = snap.state.step;
    if step == 0 {
        return Err(bad("state is at step 0; start a new run instead".into()));
    }
    if step >= cfg.steps_total {
        let (t, end) = (step as f64 * cfg.dt_s, cfg.steps_total as f64 * cfg.dt_s);
        return Err(Error::config("run.duration_s", format!("the checkpoint is at t = {t} s (observation {step}), at or past the end of the run ({end} s); give a longer --duration")));
    }
    let sim = EventSim::from_snapshot(cfg, snap).map_err(|e| bad(e.to_string()))?;
    Ok(ResumedEvent { sim, recorder: p.recorder, checkpoint: path.to_path_buf(), payload_log: p.log })
}

/// Default checkpoint path for a log: `RUN.mcap` → `RUN.mcap.ckpt`.
pub fn default_path(log: &Path) -> PathBuf {
    let mut s = log.as_os_str().to_owned();
    s.push(".ckpt");
    PathBuf::from(s)
}

/// Where a resumed run took up its predecessor (the `resumed_*` metadata keys).
#[derive(Debug, Clone, PartialEq)]
pub struct ResumedAt {
    /// The checkpoint read.
    pub checkpoint: PathBuf,
    /// The log the checkpoint was written beside.
    pub log: String,
    pub step: u64,
    pub time_s: f64,
}

/// Run hooks that write checkpoints and label resumed segments.
pub struct Hooks {
    /// Where checkpoints go, and every how many steps (0: never).
    pub path: Option<PathBuf>,
    pub every_steps: u64,
    pub every_s: f64,
    pub log: PathBuf,
    pub resumed: Option<ResumedAt>,
    /// Recorder state to restore in a resumed run.
    pub restore: Option<RecorderState>,
    /// Checkpoints written so far.
    pub written: u64,
    pub failures: u64,
    /// Whether the checkpoint file is named in the log's `run` metadata
    /// (false for sweep tasks, whose logs must not depend on where the
    /// sweep directory lies).
    pub in_metadata: bool,
}

impl Hooks {
    /// Hooks for a run writing `log`. `every_s` > 0 turns checkpoints on.
    /// An existing checkpoint file is refused unless `force`.
    pub fn new(cfg: &RunConfig, log: &Path, every_s: Option<f64>, path: Option<PathBuf>, force: bool) -> Result<Self> {
        let (path, every_steps, every_s) = match every_s {
            None => {
                if path.is_some() {
                    return Err(Error::config("--checkpoint", "needs --checkpoint-every SECONDS"));
                }
                (None, 0, 0.0)
            }
            Some(e) => {
                if !(e.is_finite() && e > 0.0) {
                    return Err(Error::config("--checkpoint-every", format!("{e} must be a finite number of simulated seconds > 0")));
                }
                let steps = ((e / cfg.dt_s).round() as u64).max(1);
                let path = path.unwrap_or_else(|| default_path(log));
                if path == log {
                    return Err(Error::config("--checkpoint", "the checkpoint file must differ from --output"));
                }
                if path.exists() && !force {
                    return Err(Error::OutputExists(path));
                }
                (Some(path), steps, e)
            }
        };
        Ok(Hooks {
            path,
            every_steps,
            every_s,
            log: log.to_path_buf(),
            resumed: None,
            restore: None,
            written: 0,
            failures: 0,
            in_metadata: true,
        })
    }

    pub fn resumed_from(mut self, r: &Resumed) -> Self {
        self.resumed = Some(ResumedAt { checkpoint: r.checkpoint.clone(), log: r.payload_log.clone(), step: r.sim.state.step, time_s: r.sim.time_s() });
        self.restore = Some(r.recorder);
        self
    }

    pub fn resumed_from_event(mut self, r: &ResumedEvent) -> Self {
        self.resumed = Some(ResumedAt { checkpoint: r.checkpoint.clone(), log: r.payload_log.clone(), step: r.sim.state.step, time_s: r.sim.time_s() });
        self.restore = Some(r.recorder);
        self
    }

    /// Whether an event run writes a checkpoint at this observation (a
    /// window's end).
    pub(crate) fn event_checkpoint_due(&self, sim: &EventSim) -> bool {
        self.path.is_some() && self.due(sim.state.step, sim.cfg.steps_per_window)
    }

    /// Writes the event run's checkpoint if due (call at a window's end,
    /// after its messages, as the soft run does).
    pub(crate) fn event_window_end(&mut self, sim: &EventSim, rec: RecorderState) {
        let Some(path) = &self.path else { return };
        if !self.due(sim.state.step, sim.cfg.steps_per_window) {
            return;
        }
        match encode_event(sim, rec, &self.log).and_then(|b| Ok(write_atomic(path, &b, true)?)) {
            Ok(()) => self.written += 1,
            Err(e) => {
                self.failures += 1;
                eprintln!("granlog: warning: checkpoint at observation {} not written: {e}", sim.state.step);
            }
        }
    }

    fn due(&self, step: u64, steps_per_window: u64) -> bool {
        // Due at the first window end at or after each multiple of every_steps.
        self.every_steps > 0 && step % self.every_steps < steps_per_window
    }
}

impl Hooks {
    fn metadata_keys(&self, meta: &mut BTreeMap<String, String>) {
        if let (Some(p), true) = (&self.path, self.in_metadata) {
            meta.insert("checkpoint_file".into(), p.display().to_string());
            meta.insert("checkpoint_every_s".into(), format!("{}", self.every_s));
        }
        if let Some(r) = &self.resumed {
            meta.insert("resumed_from_checkpoint".into(), r.checkpoint.display().to_string());
            meta.insert("resumed_from_log".into(), r.log.clone());
            meta.insert("resumed_at_step".into(), r.step.to_string());
            meta.insert("resumed_at_time_s".into(), format!("{}", r.time_s));
        }
    }
}

impl RunHooks<EventSim> for Hooks {
    fn run_metadata(&mut self, meta: &mut BTreeMap<String, String>) {
        self.metadata_keys(meta);
    }
    fn recorder_state(&mut self) -> Option<RecorderState> {
        self.restore.take()
    }
    fn checkpoint_due(&self, sim: &EventSim) -> bool {
        self.event_checkpoint_due(sim)
    }
    fn window_end(&mut self, sim: &EventSim, rec: RecorderState) {
        self.event_window_end(sim, rec);
    }
}

impl RunHooks for Hooks {
    fn run_metadata(&mut self, meta: &mut BTreeMap<String, String>) {
        self.metadata_keys(meta);
    }

    fn recorder_state(&mut self) -> Option<RecorderState> {
        self.restore.take()
    }

    fn checkpoint_due(&self, sim: &Simulation) -> bool {
        self.path.is_some() && self.due(sim.state.step, sim.cfg.steps_per_window)
    }

    fn window_end(&mut self, sim: &Simulation, rec: RecorderState) {
        let Some(path) = &self.path else { return };
        if !self.due(sim.state.step, sim.cfg.steps_per_window) {
            return;
        }
        // A failed checkpoint must not cost the run: the previous checkpoint
        // stays intact (atomic rename), and the user is told.
        match encode(sim, rec, &self.log).and_then(|b| Ok(write_atomic(path, &b, true)?)) {
            Ok(()) => self.written += 1,
            Err(e) => {
                self.failures += 1;
                eprintln!("granlog: warning: checkpoint at step {} not written: {e}", sim.state.step);
            }
        }
    }
}
