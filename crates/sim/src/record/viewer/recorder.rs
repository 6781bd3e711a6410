//! The [`Recorder`]'s viewer calls: what a run hands the recorder, written
//! on the viewer channels through [`Viewer`].

use super::{FRAME_CELL, FRAME_PLATES, FRAME_WORLD, LogLevel, Viewer};
use crate::config::{Boundary, RunConfig};
use crate::error::Result;
use crate::record::{Recorder, Sink};
use crate::state::Particles;

/// Viewer side of the [`Recorder`]: each call is a no-op without a viewer.
impl<S: Sink> Recorder<S> {
    fn with_viewer(&mut self, f: impl FnOnce(&mut Viewer, &mut Self) -> Result<()>) -> Result<()> {
        let Some(mut v) = self.viewer.take() else { return Ok(()) };
        let before = self.sequence;
        let r = f(&mut v, self);
        v.messages += u64::from(self.sequence.wrapping_sub(before));
        self.viewer = Some(v);
        r
    }

    /// Messages written on the viewer channels so far.
    pub fn viewer_messages(&self) -> u64 {
        self.viewer.as_ref().map_or(0, |v| v.messages)
    }

    /// Registers the viewer channels of `cfg` (none if the recorder's
    /// [`crate::record::Channels`] exclude them) and writes the start of the
    /// viewer record: the /log start line, the `world` → `cell` transform and
    /// the initial plates (and scene at level full).
    pub(crate) fn start_viewer(&mut self, cfg: &RunConfig, step: u64, time_s: f64, plate_z_m: f64, p: &Particles) -> Result<()> {
        if !self.viewer_allowed {
            return Ok(());
        }
        self.viewer = Viewer::register(cfg, &mut self.sink, self.time_origin_ns)?;
        let Some(ids) = self.viewer.as_ref().map(|v| v.ids) else { return Ok(()) };
        let verb = if step == 0 { "started" } else { "resumed" };
        let text = format!(
            "run {verb} at t = {time_s:.6} s (step {step}): preset {}, {} particles, d = {} m, phi = {:.4}, \
             restitution {}, dt = {:.3e} s, {} steps, seed {}, viewer {}",
            cfg.preset_name(),
            cfg.n_particles,
            cfg.diameter_m,
            cfg.volume_fraction,
            cfg.raw.contact.restitution,
            cfg.dt_s,
            cfg.steps_total,
            cfg.seed,
            cfg.raw.viewer.level.name(),
        );
        self.with_viewer(|_, rec| {
            rec.put(ids.log, time_s, &Viewer::log_message(time_s, rec.time_origin_ns, LogLevel::Info, text))?;
            rec.put(ids.tf_static, time_s, &Viewer::transform(time_s, rec.time_origin_ns, FRAME_WORLD, FRAME_CELL, 0.0))
        })?;
        self.viewer_plates(time_s, plate_z_m)?;
        if ids.scene.is_some() {
            self.scene(time_s, p)?;
        }
        Ok(())
    }

    fn viewer_plates(&mut self, time_s: f64, plate_z_m: f64) -> Result<()> {
        self.with_viewer(|v, rec| {
            v.last_plates_s = time_s;
            let driven = v.boundaries[2] == Boundary::Plates;
            let (zb, zt) = if driven { (plate_z_m, plate_z_m + v.box_m[2]) } else { (0.0, v.box_m[2]) };
            rec.put(v.ids.plates, time_s, &v.plates_message(time_s, zb, zt))?;
            if driven {
                rec.put(v.ids.tf, time_s, &Viewer::transform(time_s, v.origin_ns, FRAME_CELL, FRAME_PLATES, plate_z_m))?;
            }
            Ok(())
        })
    }

    pub(in crate::record) fn viewer_points(&mut self, time_s: f64, p: &Particles) -> Result<()> {
        self.with_viewer(|v, rec| {
            v.last_frame_s = time_s;
            let m = v.points_message(time_s, p);
            let r = rec.put(v.ids.points, time_s, &m);
            v.recycle(m);
            r
        })
    }

    pub(in crate::record) fn viewer_wall(&mut self, msg: &crate::schema::v1::Wall) -> Result<()> {
        if self.viewer.as_ref().is_some_and(|v| v.wants_plates(msg.time_s)) {
            self.viewer_plates(msg.time_s, msg.plate_z_m)?;
        }
        Ok(())
    }

    /// The run's last state on the viewer channels (/points, /scene at level
    /// full, /plates), unless the last snapshot was at `time_s` already:
    /// a viewer then ends on the end of the run, however short.
    pub(crate) fn final_viewer_frame(&mut self, time_s: f64, plate_z_m: f64, p: &Particles) -> Result<()> {
        let Some(v) = self.viewer.as_ref() else { return Ok(()) };
        if v.last_frame_s >= time_s {
            return Ok(());
        }
        let scene = v.ids.scene.is_some();
        self.viewer_points(time_s, p)?;
        if scene {
            self.scene(time_s, p)?;
        }
        if self.viewer.as_ref().is_some_and(|v| v.last_plates_s < time_s) {
            self.viewer_plates(time_s, plate_z_m)?;
        }
        Ok(())
    }

    pub(in crate::record) fn viewer_stats(&mut self, msg: &crate::schema::v1::Stats) -> Result<()> {
        self.with_viewer(|v, rec| match v.overlap_warning(msg) {
            Some(log) => rec.put(v.ids.log, msg.time_s, &log),
            None => Ok(()),
        })
    }

    /// True when `step` is due a /scene update.
    pub fn wants_scene(&self, step: u64) -> bool {
        self.viewer.as_ref().is_some_and(|v| v.wants_scene(step))
    }

    /// The /scene interval in steps, 0 when /scene is not written.
    pub(crate) fn scene_every_steps(&self) -> u64 {
        self.viewer.as_ref().map_or(0, |v| v.scene_every_steps())
    }

    pub fn scene(&mut self, time_s: f64, p: &Particles) -> Result<()> {
        self.with_viewer(|v, rec| match v.ids.scene {
            Some(ch) => {
                v.last_frame_s = time_s;
                rec.put(ch, time_s, &v.scene_message(time_s, p))
            }
            None => Ok(()),
        })
    }

    /// A /log line (no-op without viewer channels).
    pub fn log(&mut self, time_s: f64, level: LogLevel, text: String) -> Result<()> {
        self.with_viewer(|v, rec| rec.put(v.ids.log, time_s, &Viewer::log_message(time_s, v.origin_ns, level, text)))
    }
}
