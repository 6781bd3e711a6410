//! The end of an observation window: the accumulated sums as the
//! /pressure, /density, /interface and /stats messages, then a reset.

use super::{Observer, phases};
use crate::math::fit::{fit_tanh, interface_guess};
use crate::schema::v1;
use crate::config::RunConfig;
use crate::state::SimState;
use crate::step::Simulation;

/// Window means handed to the recorder.
pub struct WindowMessages {
    pub pressure: v1::Pressure,
    pub density: v1::Density,
    pub interface: Option<v1::Interface>,
    pub stats: v1::Stats,
}

fn tensor(t: [f64; 6], scale: f64) -> v1::PressureTensor {
    v1::PressureTensor {
        xx_pa: t[0] * scale,
        yy_pa: t[1] * scale,
        zz_pa: t[2] * scale,
        xy_pa: t[3] * scale,
        xz_pa: t[4] * scale,
        yz_pa: t[5] * scale,
    }
}

impl Observer {
    /// Window means as messages; resets the accumulators.
    pub(crate) fn finish_window(&mut self, sim: &Simulation, steps_per_wall_s: f64) -> WindowMessages {
        self.finish_window_at(&sim.cfg, &sim.state, sim.time_s(), steps_per_wall_s)
    }

    /// [`finish_window`](Self::finish_window) of a run in `state` at `time_s`.
    pub(crate) fn finish_window_at(&mut self, cfg: &RunConfig, state: &SimState, time_s: f64, steps_per_wall_s: f64) -> WindowMessages {
        let window_s = self.steps as f64 * cfg.dt_s;
        let obs = self.observations.max(1) as f64;
        if let Some(c) = self.collisional.take() {
            self.add_collisional(c, obs, window_s);
        }
        let pressure = self.pressure(time_s, window_s, obs);
        let vp = self.particle_volume;
        let fine_phi: Vec<f64> = self.fine_count_sum.iter().map(|c| c * vp / (self.bin_volume_fine * obs)).collect();
        let coarse_phi: Vec<f64> = self.coarse_count_sum.iter().map(|c| c * vp / (self.bin_volume_coarse * obs)).collect();
        let mut interface = self.walls_x.then(|| self.interface(time_s, &fine_phi));
        if let Some(i) = interface.as_mut() {
            phases::fill_bulk_means(i, &self.coarse.edges, &pressure.p_bin_pa, &coarse_phi, cfg.diameter_m);
        }
        let density = v1::Density {
            time_s,
            window_s,
            fine: Some(v1::Profile {
                bin_edges_m: self.fine.edges.clone(),
                bin_centers_m: centers(&self.fine.edges),
                phi: fine_phi,
            }),
            coarse: Some(v1::Profile {
                bin_edges_m: self.coarse.edges.clone(),
                bin_centers_m: centers(&self.coarse.edges),
                phi: coarse_phi,
            }),
        };
        let stats = self.stats(cfg, state, time_s, steps_per_wall_s);
        self.reset(state.step);
        WindowMessages { pressure, density, interface, stats }
    }

    /// The window's /pressure: the whole cell's tensors and the coarse bins'.
    fn pressure(&self, time_s: f64, window_s: f64, obs: f64) -> v1::Pressure {
        let inv_vo = 1.0 / (self.volume * obs);
        let whole = {
            let mut t = [0.0; 6];
            for c in 0..6 {
                t[c] = self.kinetic_sum[c] + self.contact_sum[c];
            }
            t
        };
        let nb = self.coarse.n;
        let bin_scale = 1.0 / (self.bin_volume_coarse * obs);
        let mut pxx = Vec::with_capacity(nb);
        let mut pyy = Vec::with_capacity(nb);
        let mut pzz = Vec::with_capacity(nb);
        let mut pb = Vec::with_capacity(nb);
        let mut pxx_kin = Vec::with_capacity(nb);
        for b in 0..nb {
            let k = self.bin_kinetic_sum[b];
            let c = self.bin_contact_sum[b];
            let (xx, yy, zz) = ((k[0] + c[0]) * bin_scale, (k[1] + c[1]) * bin_scale, (k[2] + c[2]) * bin_scale);
            pxx.push(xx);
            pyy.push(yy);
            pzz.push(zz);
            pb.push(0.5 * (xx + yy));
            pxx_kin.push(k[0] * bin_scale);
        }
        let whole_t = tensor(whole, inv_vo);
        v1::Pressure {
            time_s,
            window_s,
            p_pa: 0.5 * (whole_t.xx_pa + whole_t.yy_pa),
            whole_cell: Some(whole_t),
            whole_cell_kinetic: Some(tensor(self.kinetic_sum, inv_vo)),
            whole_cell_contact: Some(tensor(self.contact_sum, inv_vo)),
            bin_edges_m: self.coarse.edges.clone(),
            bin_centers_m: centers(&self.coarse.edges),
            pxx_pa: pxx,
            pyy_pa: pyy,
            pzz_pa: pzz,
            p_bin_pa: pb,
            pxx_kinetic_pa: pxx_kin,
        }
    }

    /// The window's /stats: means over its observations and steps, and the
    /// state's counters.
    fn stats(&self, cfg: &RunConfig, state: &SimState, time_s: f64, steps_per_wall_s: f64) -> v1::Stats {
        let steps = self.steps.max(1) as f64;
        let obs = self.observations.max(1) as f64;
        let wall_area = cfg.box_m[1] * cfg.box_m[2];
        let t = self.temperature_sum.map(|s| s / obs);
        v1::Stats {
            step: state.step,
            time_s,
            temperature_j: (t[0] + t[1] + t[2]) / 3.0,
            temperature_x_j: t[0],
            temperature_y_j: t[1],
            temperature_z_j: t[2],
            temperature_nj: (t[0] + t[1] + t[2]) / 3.0 * 1e9,
            temperature_z_nj: t[2] * 1e9,
            kinetic_energy_j: self.last.kinetic_j,
            potential_energy_j: self.last.potential_j,
            elastic_energy_j: self.last.elastic_j,
            injected_energy_j: state.injected_j,
            dissipated_energy_j: state.dissipated_j,
            contacts: self.last.contacts,
            neighbour_rebuilds: state.neighbour_rebuilds,
            steps_per_wall_s,
            end_wall_low_pa: self.end_wall_low_sum / (steps * wall_area),
            end_wall_high_pa: self.end_wall_high_sum / (steps * wall_area),
            max_overlap_fraction: self.max_overlap / cfg.diameter_m,
            mean_contacts: self.contacts_sum / obs,
            contact_steps_past_0p1_d: self.deep_contacts_x2[0] / 2,
            contact_steps_past_0p2_d: self.deep_contacts_x2[1] / 2,
            // Counted by the event engine, which fills them in.
            events: None,
            pair_collisions: None,
            tc_elastic_collisions: None,
        }
    }

    /// /stats at t = 0 from one observation of the initial state.
    pub(crate) fn initial_stats(&mut self, sim: &Simulation) -> v1::Stats {
        self.observe(sim);
        let msgs = self.finish_window(sim, 0.0);
        v1::Stats { end_wall_low_pa: 0.0, end_wall_high_pa: 0.0, max_overlap_fraction: 0.0, ..msgs.stats }
    }

    /// A hard-sphere window's collisional sums, scaled so that the
    /// per-observation means of `finish_window_at` give Σ r Δp / τ_w, and
    /// the end walls' impulses as the per-step force sums would.
    fn add_collisional(&mut self, c: super::Collisional, obs: f64, window_s: f64) {
        let per_obs = obs / window_s.max(f64::MIN_POSITIVE);
        for k in 0..6 {
            self.contact_sum[k] += c.virial[k] * per_obs;
        }
        for (sum, b) in self.bin_contact_sum.iter_mut().zip(&c.bins) {
            for k in 0..3 {
                sum[k] += b[k] * per_obs;
            }
        }
        let per_step = self.steps as f64 / window_s.max(f64::MIN_POSITIVE);
        self.end_wall_low_sum += c.end_wall_impulse[0] * per_step;
        self.end_wall_high_sum += c.end_wall_impulse[1] * per_step;
    }

    fn reset(&mut self, step: u64) {
        self.observations = 0;
        self.steps = 0;
        self.kinetic_sum = [0.0; 6];
        self.contact_sum = [0.0; 6];
        self.bin_kinetic_sum.iter_mut().for_each(|x| *x = [0.0; 3]);
        self.bin_contact_sum.iter_mut().for_each(|x| *x = [0.0; 3]);
        self.fine_count_sum.iter_mut().for_each(|x| *x = 0.0);
        self.coarse_count_sum.iter_mut().for_each(|x| *x = 0.0);
        self.temperature_sum = [0.0; 3];
        self.contacts_sum = 0.0;
        self.end_wall_low_sum = 0.0;
        self.end_wall_high_sum = 0.0;
        self.max_overlap = 0.0;
        self.deep_contacts_x2 = [0; 2];
        self.window_started_step = step;
    }

    /// Threshold crossings of the smoothed 1 d profile, and a tanh fit when
    /// there is a single interface.
    fn interface(&mut self, time_s: f64, phi: &[f64]) -> v1::Interface {
        let centers = self.fine.centers();
        let n = phi.len();
        let (threshold, plateau) =
            interface_guess(&centers, phi, 2, 5.0 * self.fine.width, 0.5 * self.fine.edges[n], &mut self.smooth, &mut self.cross);
        let fit = if self.cross.len() == 1 && plateau.phi_liquid > plateau.phi_gas { fit_tanh(&centers, phi, plateau) } else { None };
        let f = fit.unwrap_or(plateau);
        v1::Interface {
            time_s,
            position_m: self.cross.clone(),
            threshold_phi: threshold,
            phi_liquid: f.phi_liquid,
            phi_gas: f.phi_gas,
            width_m: f.width,
            center_m: f.center,
            liquid_at_low_x: f.liquid_at_low_x,
            fit_converged: fit.is_some(),
            ..Default::default() // bulk means: phases::fill_bulk_means
        }
    }
}

/// Midpoints of consecutive bin edges.
fn centers(edges: &[f64]) -> Vec<f64> {
    edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}
