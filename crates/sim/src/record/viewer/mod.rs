//! Channels for log viewers (Foxglove, Lichtblick, Rerun), in the published
//! Foxglove schemas so that a log opens with particles in 3D and no plugin:
//!
//! - `/points` (`foxglove.PointCloud`) at every /particles snapshot: x, y, z
//!   and `speed_m_per_s` of each particle, frame `cell`.
//! - `/plates` (`foxglove.SceneUpdate`) at every /wall message: the plates
//!   and end walls as thin boxes, and the cell outline, moving with the drive.
//! - `/tf_static` (`foxglove.FrameTransform`): `world` → `cell` (identity,
//!   once at the start); `/tf`: `cell` → `plates` (the plate displacement,
//!   with /plates).
//! - /plates and /tf [`PLATES_HZ`] times per simulated second (a viewer
//!   needs no more), and at every /points or /scene time that has a
//!   /wall message, so that the plates drawn with a snapshot are the plates
//!   of that instant.
//! - At the end of a run, /points (and /scene) of the last step, unless a
//!   snapshot fell on it: a viewer ends on the run's end.
//! - `/log` (`foxglove.Log`): run start, warnings, end.
//! - `/scene` (`foxglove.SceneUpdate`, level full only) every
//!   `viewer.scene_interval_s`: one sphere of the true diameter per particle,
//!   coloured by speed or by local density.
//!
//! The frame `cell` is the simulation frame: x along the cell, z up, the
//! bottom plate's inner surface at z = 0 at drive phase 0, lengths in m.

use super::Sink;
use crate::config::{Boundary, Precision, RunConfig, SceneColor, ViewerLevel};
use crate::error::Result;
use crate::schema::foxglove as fg;
use crate::schema::{schema_name, topic};
use crate::state::Particles;

mod encode;
mod recorder;

use encode::{color8, identity, pose, rgba};
pub use encode::{fixed16_step, fixed16_steps, round_to, timestamp, turbo};

pub const FRAME_WORLD: &str = "world";
pub const FRAME_CELL: &str = "cell";
pub const FRAME_PLATES: &str = "plates";
/// `name` of every /log line.
pub const LOG_NAME: &str = "granlog";
/// Entity ids in /scene and /plates.
pub const ENTITY_PARTICLES: &str = "particles";
pub const ENTITY_CELL: &str = "cell";

/// Largest window overlap accepted without a /log warning, as a share of
/// the overlap at which a run is stopped (`integration.abort_overlap_d`).
pub const WARN_OVERLAP_SHARE: f64 = 0.5;

/// Upper end of the density colour scale (volume fraction); the liquid of
/// the paper's long cell sits near 0.2, its gas near 0.02.
pub const DENSITY_COLOR_MAX: f64 = 0.3;

pub use fg::log::Level as LogLevel;

/// /plates (and /tf) messages per simulated second, besides one at each
/// snapshot: 40 plus the default 20 snapshots a second keep the topic at
/// most 60 Hz, what a viewer draws (Foxglove and Lichtblick flag faster
/// topics). At a 60 Hz drive these samples are phase-locked (the plates
/// show one phase); /wall keeps every sample.
pub const PLATES_HZ: f64 = 40.0;

#[derive(Debug, Clone, Copy)]
struct Ids {
    points: u16,
    plates: u16,
    tf: u16,
    tf_static: u16,
    log: u16,
    scene: Option<u16>,
}

/// State of the viewer channels of one run.
pub struct Viewer {
    ids: Ids,
    box_m: [f64; 3],
    boundaries: [Boundary; 3],
    diameter_m: f64,
    particle_volume_m3: f64,
    precision: Precision,
    /// Per axis: fixed16 grid step (a power of two, m); 0 for float32/64.
    grid_m: [f64; 3],
    /// Grid step of speed_m_per_s in fixed16, m/s.
    speed_grid_m_per_s: f64,
    scene_color: SceneColor,
    scene_every_steps: u64,
    /// Speed at the top of the colour scale, m/s.
    speed_scale_m_per_s: f64,
    slab_width_m: f64,
    slab_counts: Vec<f64>,
    point_data: Vec<u8>,
    /// Storage slot of each particle id (storage is in cell order; the
    /// viewer channels, like /particles, list particles by id).
    slot_of_id: Vec<usize>,
    pub(super) worst_overlap_reported: f64,
    /// `integration.abort_overlap_d`, in d.
    abort_overlap_d: f64,
    /// Messages written on the viewer channels.
    messages: u64,
    /// Simulated time between two /wall messages, s.
    wall_interval_s: f64,
    /// Time of the last /plates message, and of the last /points or /scene.
    last_plates_s: f64,
    last_frame_s: f64,
    /// Log time of t = 0, ns since 1970 (`--start-time`; 0 without one).
    origin_ns: u64,
}

impl Viewer {
    /// Registers the viewer channels of `cfg.raw.viewer.level`; None when off.
    pub fn register(cfg: &RunConfig, sink: &mut impl Sink, origin_ns: u64) -> Result<Option<Viewer>> {
        let v = &cfg.raw.viewer;
        if v.level == ViewerLevel::Off {
            return Ok(None);
        }
        let mut reg = |t: &str| sink.add_channel(t, schema_name(t).expect("viewer topic has a schema"));
        let ids = Ids {
            points: reg(topic::POINTS)?,
            plates: reg(topic::PLATES)?,
            tf: reg(topic::TF)?,
            tf_static: reg(topic::TF_STATIC)?,
            log: reg(topic::LOG)?,
            scene: if v.level == ViewerLevel::Full && cfg.scene_every_steps > 0 { Some(reg(topic::SCENE)?) } else { None },
        };
        // A fixed scale keeps colours comparable across frames and runs: twice
        // the plate's peak speed when driven, else three times the initial
        // velocity spread (or the pair speed for a two-particle start).
        let speed_scale_m_per_s = match cfg.drive {
            Some(d) if d.amplitude_m > 0.0 => 2.0 * d.amplitude_m * 2.0 * std::f64::consts::PI * d.frequency_hz,
            _ => (3.0 * cfg.raw.init.velocity_std_m_per_s).max(cfg.raw.init.pair_speed_m_per_s),
        }
        .max(1e-6);
        let d = cfg.diameter_m;
        let slabs = ((cfg.box_m[0] / (5.0 * d)).round() as usize).max(1);
        Ok(Some(Viewer {
            ids,
            box_m: cfg.box_m,
            boundaries: cfg.boundaries,
            diameter_m: d,
            particle_volume_m3: std::f64::consts::PI * d.powi(3) / 6.0,
            precision: v.precision,
            grid_m: match v.precision {
                Precision::Fixed16 => fixed16_steps(cfg),
                _ => [0.0; 3],
            },
            speed_grid_m_per_s: fixed16_step(4.0 * speed_scale_m_per_s),
            scene_color: v.scene_color,
            scene_every_steps: cfg.scene_every_steps,
            speed_scale_m_per_s,
            slab_width_m: cfg.box_m[0] / slabs as f64,
            slab_counts: vec![0.0; slabs],
            point_data: Vec::new(),
            slot_of_id: Vec::new(),
            worst_overlap_reported: 0.0,
            abort_overlap_d: cfg.abort_overlap_d(),
            messages: 0,
            wall_interval_s: cfg.wall_every_steps as f64 * cfg.dt_s,
            last_plates_s: f64::NEG_INFINITY,
            last_frame_s: f64::NEG_INFINITY,
            origin_ns,
        }))
    }

    pub fn speed_scale_m_per_s(&self) -> f64 {
        self.speed_scale_m_per_s
    }

    /// True when the /wall message at `time_s` is also drawn: the first of
    /// each 1/[`PLATES_HZ`] s bin (a rule of the time alone, so that a
    /// resumed run picks the same ones), or at a snapshot's time.
    fn wants_plates(&self, time_s: f64) -> bool {
        if time_s <= self.last_plates_s {
            return false;
        }
        let bin = |t: f64| (t * PLATES_HZ + 1e-9).floor();
        time_s == self.last_frame_s || bin(time_s) != bin(time_s - self.wall_interval_s)
    }

    pub fn wants_scene(&self, step: u64) -> bool {
        self.ids.scene.is_some() && step.is_multiple_of(self.scene_every_steps)
    }

    /// The /scene interval in steps, 0 when /scene is not written.
    pub fn scene_every_steps(&self) -> u64 {
        if self.ids.scene.is_some() { self.scene_every_steps } else { 0 }
    }

    /// Bytes of one point in /points.
    pub fn point_stride(&self) -> usize {
        match self.precision {
            Precision::Float32 | Precision::Fixed16 => 16,
            Precision::Float64 => 28,
        }
    }

    pub fn points_message(&mut self, time_s: f64, p: &Particles) -> fg::PointCloud {
        use fg::packed_element_field::NumericType;
        let (coord, size) = match self.precision {
            Precision::Float32 | Precision::Fixed16 => (NumericType::Float32, 4u32),
            Precision::Float64 => (NumericType::Float64, 8u32),
        };
        let field = |name: &str, offset: u32, t: NumericType| fg::PackedElementField {
            name: name.to_string(),
            offset,
            r#type: t as i32,
        };
        let stride = self.point_stride();
        self.index_by_id(p);
        let mut data = std::mem::take(&mut self.point_data);
        data.clear();
        data.reserve(stride * p.len());
        for &i in &self.slot_of_id {
            let mut speed = (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]).sqrt();
            let [x, y, z] = self.position(p, i);
            match self.precision {
                // Grid values are exact in float32 (see fixed16_step).
                Precision::Float32 | Precision::Fixed16 => {
                    for c in [x, y, z] {
                        data.extend_from_slice(&(c as f32).to_le_bytes());
                    }
                }
                Precision::Float64 => {
                    for c in [x, y, z] {
                        data.extend_from_slice(&c.to_le_bytes());
                    }
                }
            }
            if self.precision == Precision::Fixed16 {
                speed = round_to(speed, self.speed_grid_m_per_s);
            }
            data.extend_from_slice(&(speed as f32).to_le_bytes());
        }
        fg::PointCloud {
            timestamp: Some(timestamp(time_s, self.origin_ns)),
            frame_id: FRAME_CELL.into(),
            pose: Some(pose(0.0, 0.0, 0.0)),
            point_stride: stride as u32,
            fields: vec![
                field("x", 0, coord),
                field("y", size, coord),
                field("z", 2 * size, coord),
                field("speed_m_per_s", 3 * size, NumericType::Float32),
            ],
            data,
        }
    }

    fn index_by_id(&mut self, p: &Particles) {
        self.slot_of_id.clear();
        self.slot_of_id.resize(p.len(), 0);
        for (k, &id) in p.id.iter().enumerate() {
            self.slot_of_id[id as usize] = k;
        }
    }

    /// Position of storage slot i at the configured precision.
    pub fn position(&self, p: &Particles, i: usize) -> [f64; 3] {
        let r = [p.x[i], p.y[i], p.z[i]];
        match self.precision {
            Precision::Float64 => r,
            Precision::Float32 => r.map(|c| c as f32 as f64),
            Precision::Fixed16 => [0, 1, 2].map(|a| round_to(r[a], self.grid_m[a])),
        }
    }

    /// Gives the point buffer back for reuse once the message is encoded.
    fn recycle(&mut self, m: fg::PointCloud) {
        self.point_data = m.data;
    }

    /// Plates (and end walls) as thin boxes with the cell outline between
    /// the plates' inner surfaces `bottom_z_m`..`top_z_m`.
    pub fn plates_message(&self, time_s: f64, bottom_z_m: f64, top_z_m: f64) -> fg::SceneUpdate {
        let [lx, ly, _] = self.box_m;
        let th = 0.5 * self.diameter_m;
        let (zb, zt) = (bottom_z_m, top_z_m);
        let (zc, lz) = (0.5 * (zb + zt), zt - zb);
        let wall_color = rgba(0.55, 0.55, 0.6, 0.35);
        let cube = |x: f64, y: f64, z: f64, sx: f64, sy: f64, sz: f64| fg::CubePrimitive {
            pose: Some(pose(x, y, z)),
            size: Some(fg::Vector3 { x: sx, y: sy, z: sz }),
            color: Some(wall_color),
        };
        let mut cubes = Vec::new();
        if self.boundaries[2] != Boundary::Periodic {
            cubes.push(cube(0.5 * lx, 0.5 * ly, zb - 0.5 * th, lx, ly, th));
            cubes.push(cube(0.5 * lx, 0.5 * ly, zt + 0.5 * th, lx, ly, th));
        }
        if self.boundaries[0] == Boundary::Walls {
            cubes.push(cube(-0.5 * th, 0.5 * ly, zc, th, ly, lz));
            cubes.push(cube(lx + 0.5 * th, 0.5 * ly, zc, th, ly, lz));
        }
        if self.boundaries[1] == Boundary::Walls {
            cubes.push(cube(0.5 * lx, -0.5 * th, zc, lx, th, lz));
            cubes.push(cube(0.5 * lx, ly + 0.5 * th, zc, lx, th, lz));
        }
        let corner = |i: usize| fg::Point3 {
            x: if i & 1 == 0 { 0.0 } else { lx },
            y: if i & 2 == 0 { 0.0 } else { ly },
            z: if i & 4 == 0 { zb } else { zt },
        };
        // The 12 edges: corner pairs that differ in exactly one bit.
        let mut points = Vec::with_capacity(24);
        for a in 0..8usize {
            for bit in [1usize, 2, 4] {
                if a & bit == 0 {
                    points.push(corner(a));
                    points.push(corner(a | bit));
                }
            }
        }
        let outline = fg::LinePrimitive {
            r#type: fg::line_primitive::Type::LineList as i32,
            pose: Some(pose(0.0, 0.0, 0.0)),
            thickness: 1.5,
            scale_invariant: true,
            points,
            color: Some(rgba(0.35, 0.35, 0.4, 1.0)),
            colors: Vec::new(),
            indices: Vec::new(),
        };
        fg::SceneUpdate {
            deletions: Vec::new(),
            entities: vec![fg::SceneEntity {
                timestamp: Some(timestamp(time_s, self.origin_ns)),
                frame_id: FRAME_CELL.into(),
                id: ENTITY_CELL.into(),
                cubes,
                lines: vec![outline],
                ..Default::default()
            }],
        }
    }

    pub fn transform(time_s: f64, origin_ns: u64, parent: &str, child: &str, z_m: f64) -> fg::FrameTransform {
        fg::FrameTransform {
            timestamp: Some(timestamp(time_s, origin_ns)),
            parent_frame_id: parent.into(),
            child_frame_id: child.into(),
            translation: Some(fg::Vector3 { x: 0.0, y: 0.0, z: z_m }),
            rotation: Some(identity()),
        }
    }

    pub fn log_message(time_s: f64, origin_ns: u64, level: LogLevel, text: String) -> fg::Log {
        fg::Log {
            timestamp: Some(timestamp(time_s, origin_ns)),
            level: level as i32,
            message: text,
            name: LOG_NAME.into(),
            file: String::new(),
            line: 0,
        }
    }

    /// Instantaneous volume fraction of each 5 d slab along x.
    fn slab_phi(&mut self, p: &Particles) {
        self.slab_counts.iter_mut().for_each(|c| *c = 0.0);
        let n = self.slab_counts.len();
        for &x in &p.x {
            let k = (x / self.slab_width_m).floor();
            let k = if k.is_nan() || k < 0.0 { 0 } else { (k as usize).min(n - 1) };
            self.slab_counts[k] += 1.0;
        }
        let scale = self.particle_volume_m3 / (self.slab_width_m * self.box_m[1] * self.box_m[2]);
        self.slab_counts.iter_mut().for_each(|c| *c *= scale);
    }

    pub fn scene_message(&mut self, time_s: f64, p: &Particles) -> fg::SceneUpdate {
        let d = self.diameter_m;
        let (by, max) = match self.scene_color {
            SceneColor::Speed => ("speed_m_per_s", self.speed_scale_m_per_s),
            SceneColor::Density => {
                self.slab_phi(p);
                ("phi_5d_slab", DENSITY_COLOR_MAX)
            }
        };
        let n_slabs = self.slab_counts.len();
        self.index_by_id(p);
        let spheres = self
            .slot_of_id
            .iter()
            .map(|&i| {
                let value = match self.scene_color {
                    SceneColor::Speed => (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]).sqrt(),
                    SceneColor::Density => {
                        let k = (p.x[i] / self.slab_width_m).floor();
                        let k = if k.is_nan() || k < 0.0 { 0 } else { (k as usize).min(n_slabs - 1) };
                        self.slab_counts[k]
                    }
                };
                let [x, y, z] = self.position(p, i);
                fg::SpherePrimitive {
                    pose: Some(pose(x, y, z)),
                    size: Some(fg::Vector3 { x: d, y: d, z: d }),
                    color: Some(color8(turbo(value / max))),
                }
            })
            .collect();
        let kv = |k: &str, v: String| fg::KeyValuePair { key: k.into(), value: v };
        fg::SceneUpdate {
            deletions: Vec::new(),
            entities: vec![fg::SceneEntity {
                timestamp: Some(timestamp(time_s, self.origin_ns)),
                frame_id: FRAME_CELL.into(),
                id: ENTITY_PARTICLES.into(),
                metadata: vec![
                    kv("color_by", by.into()),
                    kv("colormap", "turbo".into()),
                    kv("color_min", "0".into()),
                    kv("color_max", format!("{max}")),
                ],
                spheres,
                ..Default::default()
            }],
        }
    }

    /// A /log warning when the window's largest overlap reaches a new high
    /// above [`WARN_OVERLAP_SHARE`] of the abort overlap.
    pub fn overlap_warning(&mut self, stats: &crate::schema::v1::Stats) -> Option<fg::Log> {
        let f = stats.max_overlap_fraction;
        if !(f > WARN_OVERLAP_SHARE * self.abort_overlap_d && f > 1.25 * self.worst_overlap_reported) {
            return None;
        }
        self.worst_overlap_reported = f;
        Some(Self::log_message(
            stats.time_s,
            self.origin_ns,
            LogLevel::Warning,
            format!(
                "largest overlap {f:.3} d in the window ending at t = {:.6} s (the run stops at {} d); \
                 consider a longer contact_time_s or more steps_per_contact",
                stats.time_s,
                self.abort_overlap_d
            ),
        ))
    }
}
