//! Observers: read the state, accumulate window averages, and fill the
//! messages of /pressure, /density, /interface and /stats at each window end.
//! They never mutate the simulation.

use crate::config::Boundary;
use crate::math::fit::{fit_tanh, interface_guess};
use crate::physics::contact::{elastic_energy, normal_force_stepped};
use crate::physics::walls;
use crate::schema::v1;
use crate::step::Simulation;
use crate::step::forces::ForceTotals;

pub mod phases;

/// Bins along x of width ≈ `target` that tile the cell.
#[derive(Debug, Clone)]
pub struct Bins {
    pub n: usize,
    pub width: f64,
    pub edges: Vec<f64>,
    inv_width: f64,
}

impl Bins {
    pub fn new(length: f64, target: f64) -> Self {
        let n = ((length / target).round() as usize).max(1);
        let width = length / n as f64;
        Bins { n, width, edges: (0..=n).map(|k| k as f64 * width).collect(), inv_width: 1.0 / width }
    }
    /// Bin of coordinate x; out-of-range (and NaN) coordinates go to the
    /// nearest end bin.
    #[inline]
    pub fn index(&self, x: f64) -> usize {
        crate::step::bins::bin_index(x * self.inv_width, self.n - 1)
    }
    /// `index` as a closure holding its two constants by value, for hot
    /// loops that also write through `&mut self` (which would otherwise make
    /// the compiler reload them for every particle).
    #[inline]
    pub fn indexer(&self) -> impl Fn(f64) -> usize + Copy {
        let (inv_width, last) = (self.inv_width, self.n - 1);
        move |x| crate::step::bins::bin_index(x * inv_width, last)
    }
    pub fn centers(&self) -> Vec<f64> {
        (0..self.n).map(|k| (k as f64 + 0.5) * self.width).collect()
    }
}

/// Adds `value` to the bins the segment [x0, x0 + dx] crosses, each in
/// proportion to the length of the segment inside it (method of planes).
/// On a periodic axis the segment may leave [0, L) and wraps around.
fn share_along_segment(bins: &Bins, periodic: bool, x0: f64, dx: f64, value: [f64; 3], out: &mut [[f64; 3]]) {
    let (a, b) = if dx >= 0.0 { (x0, x0 + dx) } else { (x0 + dx, x0) };
    let len = b - a;
    let place = |k: isize| -> usize {
        if periodic { k.rem_euclid(bins.n as isize) as usize } else { k.clamp(0, bins.n as isize - 1) as usize }
    };
    let ka = (a / bins.width).floor() as isize;
    let kb = (b / bins.width).floor() as isize;
    if ka == kb || len <= 0.0 {
        let k = place(ka);
        for c in 0..3 {
            out[k][c] += value[c];
        }
        return;
    }
    for k in ka..=kb {
        let lo = (k as f64 * bins.width).max(a);
        let hi = ((k + 1) as f64 * bins.width).min(b);
        let frac = (hi - lo).max(0.0) / len;
        let kk = place(k);
        for c in 0..3 {
            out[kk][c] += frac * value[c];
        }
    }
}

/// Instantaneous quantities from one observation.
#[derive(Debug, Clone, Copy, Default)]
struct Instant {
    kinetic_j: f64,
    potential_j: f64,
    elastic_j: f64,
    contacts: u64,
    finite: bool,
}

pub struct Observer {
    pub coarse: Bins,
    pub fine: Bins,
    periodic_x: bool,
    walls_x: bool,
    volume: f64,
    bin_volume_coarse: f64,
    bin_volume_fine: f64,
    particle_volume: f64,
    // Window accumulators.
    observations: u64,
    steps: u64,
    kinetic_sum: [f64; 6],
    contact_sum: [f64; 6],
    bin_kinetic_sum: Vec<[f64; 3]>,
    bin_contact_sum: Vec<[f64; 3]>,
    fine_count_sum: Vec<f64>,
    /// Scratch of one observation: particles per fine bin.
    fine_counts: Vec<u32>,
    coarse_count_sum: Vec<f64>,
    temperature_sum: [f64; 3],
    contacts_sum: f64,
    end_wall_low_sum: f64,
    end_wall_high_sum: f64,
    max_overlap: f64,
    deep_contacts_x2: [u64; 2],
    window_started_step: u64,
    last: Instant,
    // Per-observation scratch.
    bin_n: Vec<f64>,
    bin_v: Vec<[f64; 3]>,
    bin_vv: Vec<[f64; 6]>,
    bin_contact: Vec<[f64; 3]>,
    smooth: Vec<f64>,
    cross: Vec<f64>,
}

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
    pub fn new(sim: &Simulation) -> Self {
        let cfg = &sim.cfg;
        let d = cfg.diameter_m;
        let [lx, ly, lz] = cfg.box_m;
        let coarse = Bins::new(lx, 5.0 * d);
        let fine = Bins::new(lx, d);
        let nc = coarse.n;
        let nf = fine.n;
        Observer {
            periodic_x: cfg.boundaries[0] == Boundary::Periodic,
            walls_x: cfg.boundaries[0] == Boundary::Walls,
            volume: lx * ly * lz,
            bin_volume_coarse: coarse.width * ly * lz,
            bin_volume_fine: fine.width * ly * lz,
            particle_volume: std::f64::consts::PI * d.powi(3) / 6.0,
            observations: 0,
            steps: 0,
            kinetic_sum: [0.0; 6],
            contact_sum: [0.0; 6],
            bin_kinetic_sum: vec![[0.0; 3]; nc],
            bin_contact_sum: vec![[0.0; 3]; nc],
            fine_count_sum: vec![0.0; nf],
            fine_counts: Vec::with_capacity(nf),
            coarse_count_sum: vec![0.0; nc],
            temperature_sum: [0.0; 3],
            contacts_sum: 0.0,
            end_wall_low_sum: 0.0,
            end_wall_high_sum: 0.0,
            max_overlap: 0.0,
            deep_contacts_x2: [0; 2],
            window_started_step: sim.state.step,
            last: Instant::default(),
            bin_n: vec![0.0; nc],
            bin_v: vec![[0.0; 3]; nc],
            bin_vv: vec![[0.0; 6]; nc],
            bin_contact: vec![[0.0; 3]; nc],
            smooth: Vec::with_capacity(nf),
            cross: Vec::with_capacity(16),
            coarse,
            fine,
        }
    }

    /// Per-step totals of the force pass (end-wall forces, overlaps).
    #[inline]
    pub fn after_step(&mut self, t: &ForceTotals) {
        self.steps += 1;
        self.end_wall_low_sum += t.end_wall_low_n;
        self.end_wall_high_sum += t.end_wall_high_n;
        self.max_overlap = self.max_overlap.max(t.max_overlap_m);
        self.deep_contacts_x2[0] += t.deep_contacts_x2[0];
        self.deep_contacts_x2[1] += t.deep_contacts_x2[1];
    }

    /// Reads the state once. Returns false if positions or velocities are
    /// no longer finite.
    pub fn observe(&mut self, sim: &Simulation) -> bool {
        let cfg = &sim.cfg;
        let p = &sim.state.particles;
        let m = cfg.mass_kg;
        let n = p.len();
        let g = &sim.geom;

        // Kinetic part, with the mean velocity of each 5 d bin removed.
        self.bin_n.iter_mut().for_each(|x| *x = 0.0);
        self.bin_v.iter_mut().for_each(|x| *x = [0.0; 3]);
        self.bin_vv.iter_mut().for_each(|x| *x = [0.0; 6]);
        self.bin_contact.iter_mut().for_each(|x| *x = [0.0; 3]);
        // Storage is in cell order, x slowest, so particles come in runs of
        // one bin (about ten here): sums stay in registers within a run.
        let (x, y, z, vx, vy, vz) = (&p.x[..n], &p.y[..n], &p.z[..n], &p.vx[..n], &p.vy[..n], &p.vz[..n]);
        let (mut zsum, mut xsum) = (0.0, 0.0);
        let (coarse_of, fine_of) = (self.coarse.indexer(), self.fine.indexer());
        let (bin_n, bin_v, bin_vv) = (&mut self.bin_n[..], &mut self.bin_v[..], &mut self.bin_vv[..]);
        self.fine_counts.clear();
        self.fine_counts.resize(self.fine.n, 0);
        let fine_counts = &mut self.fine_counts[..];
        let mut i = 0;
        while i < n {
            let b = coarse_of(x[i]);
            let (mut count, mut sv, mut svv) = (0.0, [0.0; 3], [0.0; 6]);
            while i < n && coarse_of(x[i]) == b {
                let (ux, uy, uz) = (vx[i], vy[i], vz[i]);
                count += 1.0;
                sv[0] += ux;
                sv[1] += uy;
                sv[2] += uz;
                svv[0] += ux * ux;
                svv[1] += uy * uy;
                svv[2] += uz * uz;
                svv[3] += ux * uy;
                svv[4] += ux * uz;
                svv[5] += uy * uz;
                zsum += z[i];
                xsum += x[i] + y[i];
                // Integer counts: no branch on the bin changing, which it
                // does at almost every particle (cells interleave the bins).
                fine_counts[fine_of(x[i])] += 1;
                i += 1;
            }
            bin_n[b] += count;
            (0..3).for_each(|c| bin_v[b][c] += sv[c]);
            (0..6).for_each(|c| bin_vv[b][c] += svv[c]);
        }
        for (sum, &count) in self.fine_count_sum.iter_mut().zip(&self.fine_counts) {
            *sum += count as f64;
        }
        let v2: f64 = self.bin_vv.iter().map(|q| q[0] + q[1] + q[2]).sum();
        let mut kin = [0.0; 6];
        for b in 0..self.coarse.n {
            let nb = self.bin_n[b];
            self.coarse_count_sum[b] += nb;
            if nb < 2.0 {
                continue;
            }
            let u = self.bin_v[b].map(|s| s / nb);
            let q = self.bin_vv[b];
            // Unbiased: the bin mean removes one degree of freedom per axis.
            let corr = nb / (nb - 1.0);
            let kb = [
                m * (q[0] - nb * u[0] * u[0]) * corr,
                m * (q[1] - nb * u[1] * u[1]) * corr,
                m * (q[2] - nb * u[2] * u[2]) * corr,
                m * (q[3] - nb * u[0] * u[1]) * corr,
                m * (q[4] - nb * u[0] * u[2]) * corr,
                m * (q[5] - nb * u[1] * u[2]) * corr,
            ];
            for c in 0..6 {
                kin[c] += kb[c];
            }
            for c in 0..3 {
                self.bin_kinetic_sum[b][c] += kb[c];
            }
        }

        // Contact virial, each pair once (j > i), shared between the bins
        // its segment crosses; elastic energy of overlaps and walls.
        let d = cfg.diameter_m;
        let r = 0.5 * d;
        let d2 = d * d;
        let mut vir = [0.0; 6];
        let mut elastic = 0.0;
        let mut contacts = 0u64;
        // The pairs the last force pass found in contact, on these positions.
        for (i, j) in sim.contact_pairs() {
            let dx = g.min_image(0, p.x[i] - p.x[j]);
            let dy = g.min_image(1, p.y[i] - p.y[j]);
            let dz = g.min_image(2, p.z[i] - p.z[j]);
            let r2 = dx * dx + dy * dy + dz * dz;
            debug_assert!(r2 < d2, "contact pair {i}, {j} not in contact");
            let dist = r2.sqrt();
            let (nx, ny, nz) = (dx / dist, dy / dist, dz / dist);
            let xi = d - dist;
            let xi_dot = -((p.vx[i] - p.vx[j]) * nx + (p.vy[i] - p.vy[j]) * ny + (p.vz[i] - p.vz[j]) * nz);
            let f = normal_force_stepped(xi, xi_dot, cfg.dt_s, &cfg.pair);
            // r_ij,a F_ij,b with F_ij = f n along r_ij.
            let w = [f * dx * nx, f * dy * ny, f * dz * nz, f * dx * ny, f * dx * nz, f * dy * nz];
            for c in 0..6 {
                vir[c] += w[c];
            }
            share_along_segment(&self.coarse, self.periodic_x, p.x[j], dx, [w[0], w[1], w[2]], &mut self.bin_contact);
            elastic += elastic_energy(xi, &cfg.pair);
            contacts += 1;
        }
        for b in 0..self.coarse.n {
            for c in 0..3 {
                self.bin_contact_sum[b][c] += self.bin_contact[b][c];
            }
        }
        // Plate and wall overlaps, of the particles the force pass found
        // touching one (on these positions); the others would add +0.
        let overlap = |ov: f64| walls::wall_elastic_energy(ov, &cfg.wall);
        let (bottom, top) = (sim.plate.z_m, sim.plate.top_z_m(g.box_m[2]));
        for i in sim.touching_particles() {
            let pos = [p.x[i], p.y[i], p.z[i]];
            for a in 0..3 {
                if g.walls[a] {
                    let [lo, hi] = walls::static_wall_overlaps(pos[a], g.box_m[a], r);
                    elastic += overlap(lo);
                    elastic += overlap(hi);
                }
            }
            if g.plates {
                let [b, u] = walls::plate_overlaps(pos[2], bottom, top, r);
                elastic += overlap(b);
                elastic += overlap(u);
            }
        }

        for c in 0..6 {
            self.kinetic_sum[c] += kin[c];
            self.contact_sum[c] += vir[c];
        }
        let nf = n as f64;
        for c in 0..3 {
            self.temperature_sum[c] += kin[c] / nf;
        }
        self.contacts_sum += contacts as f64;
        self.observations += 1;
        let kinetic_j = 0.5 * m * v2;
        self.last = Instant {
            kinetic_j,
            potential_j: m * cfg.gravity_m_per_s2 * zsum,
            elastic_j: elastic,
            contacts,
            finite: kinetic_j.is_finite() && zsum.is_finite() && xsum.is_finite(),
        };
        self.last.finite
    }

    /// Window means as messages; resets the accumulators.
    pub fn finish_window(&mut self, sim: &Simulation, steps_per_wall_s: f64) -> WindowMessages {
        let cfg = &sim.cfg;
        let time_s = sim.time_s();
        let steps = self.steps.max(1) as f64;
        let window_s = self.steps as f64 * cfg.dt_s;
        let obs = self.observations.max(1) as f64;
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
        let pressure = v1::Pressure {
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
        };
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
        let wall_area = cfg.box_m[1] * cfg.box_m[2];
        let t = self.temperature_sum.map(|s| s / obs);
        let stats = v1::Stats {
            step: sim.state.step,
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
            injected_energy_j: sim.state.injected_j,
            dissipated_energy_j: sim.state.dissipated_j,
            contacts: self.last.contacts,
            neighbour_rebuilds: sim.state.neighbour_rebuilds,
            steps_per_wall_s,
            end_wall_low_pa: self.end_wall_low_sum / (steps * wall_area),
            end_wall_high_pa: self.end_wall_high_sum / (steps * wall_area),
            max_overlap_fraction: self.max_overlap / cfg.diameter_m,
            mean_contacts: self.contacts_sum / obs,
            contact_steps_past_0p1_d: self.deep_contacts_x2[0] / 2,
            contact_steps_past_0p2_d: self.deep_contacts_x2[1] / 2,
        };
        self.reset(sim.state.step);
        WindowMessages { pressure, density, interface, stats }
    }

    /// /stats at t = 0 from one observation of the initial state.
    pub fn initial_stats(&mut self, sim: &Simulation) -> v1::Stats {
        self.observe(sim);
        let msgs = self.finish_window(sim, 0.0);
        v1::Stats { end_wall_low_pa: 0.0, end_wall_high_pa: 0.0, max_overlap_fraction: 0.0, ..msgs.stats }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_sharing_conserves_and_splits() {
        let bins = Bins::new(10.0, 1.0);
        let mut out = vec![[0.0; 3]; bins.n];
        share_along_segment(&bins, false, 2.5, 1.0, [1.0, 2.0, 3.0], &mut out);
        assert!((out[2][0] - 0.5).abs() < 1e-12 && (out[3][0] - 0.5).abs() < 1e-12);
        let total: f64 = out.iter().map(|b| b[1]).sum();
        assert!((total - 2.0).abs() < 1e-12);
        // Periodic wrap: from 9.5 to 10.5 splits between the last and first bins.
        let mut out = vec![[0.0; 3]; bins.n];
        share_along_segment(&bins, true, 9.5, 1.0, [1.0, 0.0, 0.0], &mut out);
        assert!((out[9][0] - 0.5).abs() < 1e-12 && (out[0][0] - 0.5).abs() < 1e-12);
    }
}
