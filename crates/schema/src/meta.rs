//! The log's `run` and `run_end` metadata records (docs/log-format.md) as
//! types: the simulator writes them with `to_map`, every reader parses them
//! with `from_map`, so the keys have one owner.
//!
//! MCAP metadata is a flat map of strings. Numbers are written as Rust's
//! `Display` writes them, the shortest text that parses back to the same
//! value, so a record read and written again is the same bytes. Keys this
//! build does not know (a checkpointed run's `resumed_from_*`, keys of a
//! newer granlog) are kept in `extra` and written back unchanged.

use std::collections::BTreeMap;
use std::fmt::Display;
use std::str::FromStr;

pub use crate::schema::{RUN_END_METADATA, RUN_METADATA};

/// A key that is missing or does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("run metadata key '{key}': {why}")]
pub struct MetaError {
    pub key: String,
    pub why: String,
}

macro_rules! names {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $v:ident = $s:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "kebab-case")]
        pub enum $name { $($(#[$vm])* $v),+ }
        impl $name {
            pub const NAMES: &'static [&'static str] = &[$($s),+];
            /// The name in config files and log metadata.
            pub fn name(self) -> &'static str {
                match self { $($name::$v => $s),+ }
            }
        }
        impl FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s { $($s => Ok($name::$v),)+ _ => Err(format!("'{s}' is not one of {}", Self::NAMES.join(", "))) }
            }
        }
        impl Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

names!(
    /// What bounds the cell along one axis.
    Boundary {
        /// Periodic images along this axis.
        Periodic = "periodic",
        /// Static soft walls at both ends (same ε as pair contacts).
        Walls = "walls",
        /// Vibrating plates (z only): both move together as A sin(2π f t).
        Plates = "plates",
    }
);

names!(
    /// How the particles are placed at t = 0.
    Placement {
        /// Random non-overlapping positions filling the cell uniformly.
        Random = "random",
        /// A dense slab at the low-x end at `slab_phi_liquid`, the rest gas at
        /// the density that conserves N (a phase-separated start for long cells).
        Slab = "slab",
        /// Two spheres on the x axis through the cell centre, approaching head-on.
        Pair = "pair",
        /// One sphere above the bottom plate moving down (plate restitution).
        Drop = "drop",
        /// The last /particles snapshot of the log `init.start_log` (for example
        /// a steady state from an earlier run); `particles.count` must match.
        Log = "log",
    }
);

names!(
    /// Which viewer channels a run writes.
    #[derive(Default)]
    ViewerLevel {
        /// No viewer channels.
        Off = "off",
        /// /points at every snapshot, /plates, /tf and /log.
        #[default]
        Light = "light",
        /// Light plus /scene: every particle as a sphere of its true diameter.
        Full = "full",
    }
);

/// The keys only an event-engine log has (`engine = event`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EventKeys {
    pub tc_time_s: f64,
    pub observe_interval_s: f64,
}

/// Where a run was made: facts of the build and the host, not of the
/// physics (the analyzers' duplicate-run check ignores them).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// The commit granlog was built from (`-dirty`, `unknown`).
    pub git_commit: String,
    pub host_cpu: String,
    /// CPU 0's L2 cache as sysfs gives it (`1024K`).
    pub host_l2: String,
}

/// The wall-clock time of t = 0 (`run --start-time`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StartTime {
    /// RFC 3339, UTC.
    pub start_time: String,
    /// ns since 1970; every log time is this plus the simulated time.
    pub start_time_ns: u64,
}

/// The `run` record. The fields a reader has always needed are required;
/// the others are optional or NaN when absent, so that old logs and the
/// minimal logs of the tests still parse.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunMetadata {
    pub granlog_version: String,
    pub format_version: u32,
    pub preset: String,
    pub seed: u64,
    pub n_particles: usize,
    pub diameter_m: f64,
    pub mass_kg: f64,
    pub restitution: f64,
    /// Written only when it differs from `restitution`.
    pub wall_restitution: Option<f64>,
    pub contact_time_s: f64,
    pub wall_contact_time_s: Option<f64>,
    /// The soft step, or the event engine's observation interval.
    pub dt_s: f64,
    pub box_m: [f64; 3],
    pub boundaries: [Boundary; 3],
    pub volume_fraction: f64,
    pub amplitude_m: f64,
    pub frequency_hz: f64,
    pub gravity_m_per_s2: f64,
    pub pair_stiffness_n_per_m: Option<f64>,
    pub pair_damping_kg_per_s: Option<f64>,
    pub wall_damping_kg_per_s: Option<f64>,
    pub window_s: f64,
    pub duration_s: f64,
    pub placement: Option<Placement>,
    pub threads: Option<usize>,
    pub viewer: Option<ViewerLevel>,
    /// Present in event-engine logs only: soft logs have no `engine` key.
    pub event: Option<EventKeys>,
    /// The contact search the run starts with and its trials (a fact of the host).
    pub kernels: Option<String>,
    pub provenance: Option<Provenance>,
    pub start: Option<StartTime>,
    /// Every other key, as written.
    pub extra: BTreeMap<String, String>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Complete,
    /// Stopped by an instability; the log holds everything before it.
    Unstable,
    /// Written by `granlog recover` for a run that never wrote its own.
    Recovered,
}

impl RunStatus {
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Complete => "complete",
            RunStatus::Unstable => "unstable",
            RunStatus::Recovered => "recovered",
        }
    }
}

impl FromStr for RunStatus {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "complete" => Ok(RunStatus::Complete),
            "unstable" => Ok(RunStatus::Unstable),
            "recovered" => Ok(RunStatus::Recovered),
            _ => Err(format!("'{s}' is not complete, unstable or recovered")),
        }
    }
}

/// The event engine's counts in `run_end` (since t = 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EventEnd {
    pub events: u64,
    pub pair_collisions: u64,
    pub tc_elastic_collisions: u64,
    /// 2 × pair collisions / (N × simulated time of this run).
    pub collisions_per_particle_per_s: f64,
    /// Per wall second: a fact of the host.
    pub events_per_s: f64,
}

/// The `run_end` record.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunEnd {
    pub status: RunStatus,
    pub steps: Option<u64>,
    pub sim_time_s: Option<f64>,
    /// The final kernel choice, with the whole-step trial's figures (soft engine).
    pub kernels: Option<String>,
    pub event: Option<EventEnd>,
    /// Why the run stopped, when it did not complete.
    pub error: Option<String>,
    pub extra: BTreeMap<String, String>,
}

/// Writes typed values as strings, removing from a map the keys it reads.
struct Keys(BTreeMap<String, String>);

impl Keys {
    fn bad(key: &str, why: impl Into<String>) -> MetaError {
        MetaError { key: key.into(), why: why.into() }
    }
    fn opt<T: FromStr>(&mut self, key: &str, what: &str) -> Result<Option<T>, MetaError> {
        match self.0.remove(key) {
            None => Ok(None),
            Some(s) => s.trim().parse().map(Some).map_err(|_| Self::bad(key, format!("'{s}' is not {what}"))),
        }
    }
    fn req<T: FromStr>(&mut self, key: &str, what: &str) -> Result<T, MetaError> {
        self.opt(key, what)?.ok_or_else(|| Self::bad(key, "missing"))
    }
    fn num(&mut self, key: &str) -> Result<Option<f64>, MetaError> {
        self.opt(key, "a number")
    }
    fn text(&mut self, key: &str) -> Option<String> {
        self.0.remove(key)
    }
    fn triple<T: FromStr>(&mut self, key: &str, what: &str) -> Result<[T; 3], MetaError> {
        let s = self.0.remove(key).ok_or_else(|| Self::bad(key, "missing"))?;
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let [a, b, c] = parts[..] else {
            return Err(Self::bad(key, format!("'{s}' is not three comma-separated values")));
        };
        let one = |p: &str| p.parse::<T>().map_err(|_| Self::bad(key, format!("'{p}' is not {what}")));
        Ok([one(a)?, one(b)?, one(c)?])
    }
}

/// Builds a map from typed values.
#[derive(Default)]
struct Writer(BTreeMap<String, String>);

impl Writer {
    fn put(&mut self, key: &str, v: impl Display) {
        self.0.insert(key.to_string(), v.to_string());
    }
    fn put_opt(&mut self, key: &str, v: Option<impl Display>) {
        if let Some(v) = v {
            self.put(key, v);
        }
    }
    fn put_triple(&mut self, key: &str, v: &[impl Display; 3]) {
        self.put(key, format!("{},{},{}", v[0], v[1], v[2]));
    }
}

impl RunMetadata {
    /// The flat string map of the `run` record.
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut w = Writer::default();
        w.put("granlog_version", &self.granlog_version);
        w.put("format_version", self.format_version);
        w.put("preset", &self.preset);
        w.put("seed", self.seed);
        w.put("n_particles", self.n_particles);
        w.put("diameter_m", self.diameter_m);
        w.put("mass_kg", self.mass_kg);
        w.put("restitution", self.restitution);
        w.put_opt("wall_restitution", self.wall_restitution);
        w.put("contact_time_s", self.contact_time_s);
        w.put_opt("wall_contact_time_s", self.wall_contact_time_s);
        w.put("dt_s", self.dt_s);
        w.put_triple("box_m", &self.box_m);
        w.put_triple("boundaries", &self.boundaries);
        w.put("volume_fraction", self.volume_fraction);
        w.put("amplitude_m", self.amplitude_m);
        w.put("frequency_hz", self.frequency_hz);
        w.put("gravity_m_per_s2", self.gravity_m_per_s2);
        w.put_opt("pair_stiffness_n_per_m", self.pair_stiffness_n_per_m);
        w.put_opt("pair_damping_kg_per_s", self.pair_damping_kg_per_s);
        w.put_opt("wall_damping_kg_per_s", self.wall_damping_kg_per_s);
        w.put("window_s", self.window_s);
        w.put("duration_s", self.duration_s);
        w.put_opt("placement", self.placement);
        w.put_opt("threads", self.threads);
        w.put_opt("viewer", self.viewer);
        if let Some(e) = &self.event {
            w.put("engine", "event");
            w.put("tc_time_s", e.tc_time_s);
            w.put("observe_interval_s", e.observe_interval_s);
        }
        w.put_opt("kernels", self.kernels.as_ref());
        if let Some(p) = &self.provenance {
            w.put("git_commit", &p.git_commit);
            w.put("host_cpu", &p.host_cpu);
            w.put("host_l2", &p.host_l2);
        }
        if let Some(s) = &self.start {
            w.put(crate::reader::START_TIME_NS, s.start_time_ns);
            w.put("start_time", &s.start_time);
        }
        let mut m = w.0;
        m.extend(self.extra.iter().map(|(k, v)| (k.clone(), v.clone())));
        m
    }

    /// Parses the `run` record. Besides the keys checked here a reader
    /// needs nothing; a missing optional number reads as NaN (or 0 for the
    /// drive and gravity, which a log without them did not have).
    pub fn from_map(map: &BTreeMap<String, String>) -> Result<RunMetadata, MetaError> {
        let mut k = Keys(map.clone());
        let event = match k.0.get("engine").map(String::as_str) {
            Some("event") => {
                k.0.remove("engine");
                Some(EventKeys { tc_time_s: k.req("tc_time_s", "a number")?, observe_interval_s: k.req("observe_interval_s", "a number")? })
            }
            _ => None,
        };
        let provenance = match (k.text("git_commit"), k.text("host_cpu"), k.text("host_l2")) {
            (None, None, None) => None,
            (g, c, l) => Some(Provenance { git_commit: g.unwrap_or_default(), host_cpu: c.unwrap_or_default(), host_l2: l.unwrap_or_default() }),
        };
        let start_time_ns: Option<u64> = k.opt(crate::reader::START_TIME_NS, "an integer")?;
        let start = start_time_ns.map(|ns| StartTime { start_time_ns: ns, start_time: k.text("start_time").unwrap_or_default() });
        let meta = RunMetadata {
            granlog_version: k.text("granlog_version").unwrap_or_default(),
            format_version: k.req("format_version", "an integer")?,
            preset: k.text("preset").unwrap_or_default(),
            seed: k.opt("seed", "an integer")?.unwrap_or(0),
            n_particles: k.req("n_particles", "an integer")?,
            diameter_m: k.req("diameter_m", "a number")?,
            mass_kg: k.req("mass_kg", "a number")?,
            restitution: k.num("restitution")?.unwrap_or(f64::NAN),
            wall_restitution: k.num("wall_restitution")?,
            contact_time_s: k.num("contact_time_s")?.unwrap_or(f64::NAN),
            wall_contact_time_s: k.num("wall_contact_time_s")?,
            dt_s: k.num("dt_s")?.unwrap_or(f64::NAN),
            box_m: k.triple("box_m", "a number")?,
            boundaries: k.triple("boundaries", "periodic, walls or plates")?,
            volume_fraction: k.req("volume_fraction", "a number")?,
            amplitude_m: k.num("amplitude_m")?.unwrap_or(0.0),
            frequency_hz: k.num("frequency_hz")?.unwrap_or(0.0),
            gravity_m_per_s2: k.num("gravity_m_per_s2")?.unwrap_or(0.0),
            pair_stiffness_n_per_m: k.num("pair_stiffness_n_per_m")?,
            pair_damping_kg_per_s: k.num("pair_damping_kg_per_s")?,
            wall_damping_kg_per_s: k.num("wall_damping_kg_per_s")?,
            window_s: k.req("window_s", "a number")?,
            duration_s: k.num("duration_s")?.unwrap_or(f64::NAN),
            placement: k.opt("placement", "a placement")?,
            threads: k.opt("threads", "an integer")?,
            viewer: k.opt("viewer", "off, light or full")?,
            event,
            kernels: k.text("kernels"),
            provenance,
            start,
            extra: BTreeMap::new(),
        };
        Ok(RunMetadata { extra: k.0, ..meta })
    }
}

impl RunEnd {
    /// The flat string map of the `run_end` record.
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut w = Writer::default();
        w.put("status", self.status.name());
        w.put_opt("steps", self.steps);
        w.put_opt("sim_time_s", self.sim_time_s);
        w.put_opt("kernels", self.kernels.as_ref());
        if let Some(e) = &self.event {
            w.put("engine", "event");
            w.put("events", e.events);
            w.put("pair_collisions", e.pair_collisions);
            w.put("tc_elastic_collisions", e.tc_elastic_collisions);
            w.put("collisions_per_particle_per_s", e.collisions_per_particle_per_s);
            w.put("events_per_s", e.events_per_s);
        }
        w.put_opt("error", self.error.as_ref());
        let mut m = w.0;
        m.extend(self.extra.iter().map(|(k, v)| (k.clone(), v.clone())));
        m
    }

    /// Parses the `run_end` record.
    pub fn from_map(map: &BTreeMap<String, String>) -> Result<RunEnd, MetaError> {
        let mut k = Keys(map.clone());
        let event = match k.0.get("engine").map(String::as_str) {
            Some("event") => {
                k.0.remove("engine");
                Some(EventEnd {
                    events: k.req("events", "an integer")?,
                    pair_collisions: k.req("pair_collisions", "an integer")?,
                    tc_elastic_collisions: k.req("tc_elastic_collisions", "an integer")?,
                    collisions_per_particle_per_s: k.req("collisions_per_particle_per_s", "a number")?,
                    events_per_s: k.req("events_per_s", "a number")?,
                })
            }
            _ => None,
        };
        let end = RunEnd {
            status: k.req("status", "a run status")?,
            steps: k.opt("steps", "an integer")?,
            sim_time_s: k.num("sim_time_s")?,
            kernels: k.text("kernels"),
            event,
            error: k.text("error"),
            extra: BTreeMap::new(),
        };
        Ok(RunEnd { extra: k.0, ..end })
    }
}

#[cfg(test)]
mod tests;
