//! Synthetic logs with known answers, shared by granlog-analysis's tests
//! and the root harness's tests/analysis_*.rs: the run metadata, a long
//! cell whose /pressure and /density channels carry a tanh profile about a
//! given interface, and AR(1) series. The logs are written with the mcap
//! crate and the schema's descriptors ([`LogWriter`]), not the simulator's
//! recorder: the analysis wing's tests never build the simulator.
#![allow(dead_code)]

use granlog_schema::math::numeric::Normal;
use granlog_schema::v1;
use prost::Message;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// An MCAP log as granlog writes it (protobuf channels with the embedded
/// descriptors and the channel metadata of granlog-schema), for logs made
/// by hand.
pub struct LogWriter {
    writer: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<String, u16>,
}

impl LogWriter {
    /// Creates (or replaces) the log at `path`.
    pub fn create(path: &Path) -> mcap::McapResult<LogWriter> {
        let file = BufWriter::new(File::create(path)?);
        let writer = mcap::WriteOptions::new().profile("").library("granlog tests").create(file)?;
        Ok(LogWriter { writer, schemas: BTreeMap::new() })
    }
    /// Registers a protobuf channel (and its schema, once); returns its id.
    pub fn add_channel(&mut self, topic: &str, schema_name: &str) -> mcap::McapResult<u16> {
        let schema_id = match self.schemas.get(schema_name) {
            Some(&id) => id,
            None => {
                let id = self.writer.add_schema(schema_name, "protobuf", granlog_schema::descriptor_set(schema_name))?;
                self.schemas.insert(schema_name.to_string(), id);
                id
            }
        };
        self.writer.add_channel(schema_id, topic, "protobuf", &granlog_schema::channel_metadata(topic))
    }
    pub fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> mcap::McapResult<()> {
        let header = mcap::records::MessageHeader { channel_id: channel, sequence, log_time: log_time_ns, publish_time: log_time_ns };
        self.writer.write_to_known_channel(&header, data)
    }
    pub fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> mcap::McapResult<()> {
        self.writer.write_metadata(&mcap::records::Metadata { name: name.to_string(), metadata: values.clone() })
    }
    /// Writes the summary and footer.
    pub fn finish(&mut self) -> mcap::McapResult<()> {
        self.writer.finish().map(drop)
    }
}

pub const D: f64 = 610e-6;
pub const PHI_L: f64 = 0.2;
pub const PHI_G: f64 = 0.02;
pub const WIDTH_D: f64 = 4.0;
pub const P_STAR: f64 = 12.0;
pub const WINDOW: f64 = 1.0 / 60.0;

/// Where an AR(1) path x ← a·x + ε starts.
pub enum Start {
    /// x_0 drawn from the stationary distribution, N(0, 1/(1 − a²)).
    Stationary,
    /// x_0 = 0 (no draw).
    Zero,
}

/// The AR(1) path x_0 ..= x_n (n + 1 values, n draws after the start).
pub fn ar1_path(n: usize, a: f64, start: Start, rng: &mut Normal) -> Vec<f64> {
    let mut x = match start {
        Start::Stationary => rng.sample() / (1.0 - a * a).sqrt(),
        Start::Zero => 0.0,
    };
    let mut path = Vec::with_capacity(n + 1);
    path.push(x);
    for _ in 0..n {
        x = a * x + rng.sample();
        path.push(x);
    }
    path
}

/// x_1 ..= x_n of [`ar1_path`]: the n values after the start.
pub fn ar1(n: usize, a: f64, start: Start, rng: &mut Normal) -> Vec<f64> {
    let mut path = ar1_path(n, a, start, rng);
    path.remove(0);
    path
}

/// The volume of one particle of diameter [`D`].
pub fn particle_volume() -> f64 {
    std::f64::consts::PI * D.powi(3) / 6.0
}

/// The `run` metadata of a synthetic log.
pub struct RunMeta<'a> {
    pub box_m: [f64; 3],
    pub phi_mean: f64,
    pub seed: u64,
    pub boundaries: &'a str,
    pub placement: &'a str,
    /// Also the simulator's settings a real run records (version, preset,
    /// restitution, contact time, time step, gravity); without them only
    /// what the readers need.
    pub settings: bool,
}

/// Creates the log at `path` (replacing it) with the run metadata `m`;
/// the particle number is that of `m.phi_mean` in `m.box_m`.
pub fn create_log(path: &Path, m: &RunMeta) -> LogWriter {
    let box_m = m.box_m;
    let n = (m.phi_mean * box_m[0] * box_m[1] * box_m[2] / particle_volume()).round();
    let mut sink = LogWriter::create(path).unwrap();
    let mut meta = BTreeMap::new();
    for (k, v) in [
        ("format_version", "1".to_string()),
        ("seed", format!("{}", m.seed)),
        ("n_particles", format!("{n}")),
        ("diameter_m", format!("{D}")),
        ("mass_kg", "2.97e-7".into()),
        ("box_m", format!("{},{},{}", box_m[0], box_m[1], box_m[2])),
        ("boundaries", m.boundaries.into()),
        ("volume_fraction", format!("{}", m.phi_mean)),
        ("amplitude_m", format!("{}", 2.1 * D)),
        ("frequency_hz", "60".into()),
        ("window_s", format!("{WINDOW}")),
        ("placement", m.placement.into()),
    ] {
        meta.insert(k.to_string(), v);
    }
    if m.settings {
        for (k, v) in [
            ("granlog_version", "test"),
            ("preset", "synthetic"),
            ("restitution", "0.8"),
            ("contact_time_s", "1e-4"),
            ("dt_s", "2e-6"),
            ("gravity_m_per_s2", "9.81"),
        ] {
            meta.insert(k.to_string(), v.to_string());
        }
    }
    sink.metadata("run", &meta).unwrap();
    sink
}

/// The box of a long cell `length_d` diameters long.
pub fn long_box(length_d: f64) -> [f64; 3] {
    [length_d * D, 10.0 * D, 16.4 * D]
}

/// φ(window k, x in d), in place of the tanh profile about the signal's centre.
pub type Profile = Box<dyn Fn(usize, f64) -> f64>;

/// How much a long-cell log records beyond the bulk pressure, the pressure
/// bins and the fine density profile.
#[derive(Clone, Copy, PartialEq)]
pub enum Detail {
    /// Also the simulator's settings in the metadata, the kinetic pressure
    /// per bin and the coarse density profile, as a real run does.
    Full,
    /// Only those.
    Minimal,
}

/// A long cell (walls at the ends in x, a slab start) of `windows` windows.
pub struct Synthetic {
    pub length_d: f64,
    pub phi_mean: f64,
    pub windows: usize,
    /// Interface centre (in d) and bulk pressure of window k.
    pub signal: Box<dyn Fn(usize) -> (f64, f64)>,
    /// φ(window k, x in d) in place of the tanh profile about the signal's centre.
    pub profile: Option<Profile>,
    pub detail: Detail,
}

/// Writes `s` to `path`: a liquid (φ_l) at low x, a gas (φ_g) at high x, a
/// uniform pressure; fine bins of 1 d, coarse ones of 5 d.
pub fn write_long(path: &Path, s: &Synthetic) {
    let full = s.detail == Detail::Full;
    let l = s.length_d * D;
    let meta = RunMeta { box_m: long_box(s.length_d), phi_mean: s.phi_mean, seed: 1, boundaries: "walls,periodic,plates", placement: "slab", settings: full };
    let mut sink = create_log(path, &meta);
    let cp = sink.add_channel("/pressure", "granlog.v1.Pressure").unwrap();
    let cd = sink.add_channel("/density", "granlog.v1.Density").unwrap();
    let nf = s.length_d.round() as usize;
    let nc = (s.length_d / 5.0).round() as usize;
    let fine_edges: Vec<f64> = (0..=nf).map(|k| k as f64 * l / nf as f64).collect();
    let coarse_edges: Vec<f64> = (0..=nc).map(|k| k as f64 * l / nc as f64).collect();
    let mut buf = Vec::new();
    for k in 0..s.windows {
        let t = (k + 1) as f64 * WINDOW;
        let (x0_d, p) = (s.signal)(k);
        let phi_at = |x: f64| match &s.profile {
            Some(f) => f(k, x / D),
            None => 0.5 * (PHI_L + PHI_G) - 0.5 * (PHI_L - PHI_G) * ((x / D - x0_d) / WIDTH_D).tanh(),
        };
        let fine: Vec<f64> = fine_edges.windows(2).map(|e| phi_at(0.5 * (e[0] + e[1]))).collect();
        let pb = vec![p; nc];
        let pr = v1::Pressure {
            time_s: t,
            window_s: WINDOW,
            p_pa: p,
            bin_edges_m: coarse_edges.clone(),
            pxx_pa: pb.clone(),
            pyy_pa: pb.clone(),
            pzz_pa: pb.clone(),
            p_bin_pa: pb.clone(),
            pxx_kinetic_pa: if full { pb.clone() } else { Vec::new() },
            ..Default::default()
        };
        let coarse = full.then(|| {
            let phi = coarse_edges.windows(2).map(|e| phi_at(0.5 * (e[0] + e[1]))).collect();
            v1::Profile { bin_edges_m: coarse_edges.clone(), phi, ..Default::default() }
        });
        let de = v1::Density { time_s: t, window_s: WINDOW, fine: Some(v1::Profile { bin_edges_m: fine_edges.clone(), phi: fine, ..Default::default() }), coarse };
        let ns = (t * 1e9).round() as u64;
        buf.clear();
        pr.encode(&mut buf).unwrap();
        sink.write(cp, 0, ns, &buf).unwrap();
        buf.clear();
        de.encode(&mut buf).unwrap();
        sink.write(cd, 0, ns, &buf).unwrap();
    }
    sink.finish().unwrap();
}

/// Deterministic standard normal for (seed, window, bin): a profile closure
/// is called per bin, so its noise is a function of its arguments.
pub fn hashed_normal(seed: u64, k: usize, x: f64) -> f64 {
    let mut z = seed ^ ((k as u64) << 32) ^ (x * 1e6).to_bits().rotate_left(17);
    let mut next = || {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut y = z;
        y = (y ^ (y >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        y = (y ^ (y >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((y ^ (y >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let (u, v) = (next().max(1e-300), next());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}
