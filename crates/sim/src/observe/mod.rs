//! Observers: read the state, accumulate window averages, and fill the
//! messages of /pressure, /density, /interface and /stats at each window end
//! (`window.rs`). They never mutate the simulation.

use crate::config::Boundary;
use crate::physics::contact::{elastic_energy, normal_force_stepped};
use crate::physics::walls;
use crate::step::Simulation;
use crate::step::forces::ForceTotals;

mod bins;
pub mod phases;
mod window;

pub use bins::Bins;
pub(crate) use bins::share_along_segment;
use crate::step::bins::bin_index;
use multiversion::multiversion;
pub use window::WindowMessages;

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
    /// Collisional part of a hard-sphere window (event engine), handed in
    /// before `finish_window_at`; None for soft runs.
    collisional: Option<Collisional>,
}

/// What an event-driven window adds to /pressure and the end walls: the
/// sums of r_ij,α Δp_ij,β over its collisions (whole cell, and shared
/// between the 5 d bins along the line of centres), and the impulses on
/// the low-x and high-x end walls, N s.
#[derive(Debug, Clone, Default)]
pub struct Collisional {
    pub virial: [f64; 6],
    pub bins: Vec<[f64; 3]>,
    pub end_wall_impulse: [f64; 2],
}

impl Observer {
    pub fn new(sim: &Simulation) -> Self {
        Self::for_run(&sim.cfg, sim.state.step)
    }

    /// An observer of a run of `cfg` whose first window starts at `step`.
    pub fn for_run(cfg: &crate::config::RunConfig, step: u64) -> Self {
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
            window_started_step: step,
            last: Instant::default(),
            collisional: None,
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
        let g = &sim.geom;
        let (kin, v2, zsum) = self.kinetic_part(cfg, p);
        self.contact_part(sim, g, kin, v2, zsum)
    }

    /// An observation of hard spheres (event engine): the kinetic part
    /// only, since no two spheres overlap; the collisional part comes in
    /// per window (`set_collisional`).
    pub fn observe_hard(&mut self, cfg: &crate::config::RunConfig, p: &crate::state::Particles) -> bool {
        let (kin, v2, zsum) = self.kinetic_part(cfg, p);
        self.add_observation(cfg, p.len(), kin, [0.0; 6], 0.0, 0, v2, zsum)
    }

    /// Hands in the collisional sums of the window about to finish.
    pub fn set_collisional(&mut self, c: Collisional) {
        self.collisional = Some(c);
    }

    /// The kinetic pass of an observation: per 5 d bin sums, the kinetic
    /// tensor with each bin's mean velocity removed (also added to the
    /// bins' window sums), Σ v² and Σ z.
    fn kinetic_part(&mut self, cfg: &crate::config::RunConfig, p: &crate::state::Particles) -> ([f64; 6], f64, f64) {
        let m = cfg.mass_kg;
        let n = p.len();

        // Kinetic part, with the mean velocity of each 5 d bin removed.
        self.bin_n.iter_mut().for_each(|x| *x = 0.0);
        self.bin_v.iter_mut().for_each(|x| *x = [0.0; 3]);
        self.bin_vv.iter_mut().for_each(|x| *x = [0.0; 6]);
        self.bin_contact.iter_mut().for_each(|x| *x = [0.0; 3]);
        let (x, z, vx, vy, vz) = (&p.x[..n], &p.z[..n], &p.vx[..n], &p.vy[..n], &p.vz[..n]);
        self.fine_counts.clear();
        self.fine_counts.resize(self.fine.n, 0);
        let zsum = kinetic_sums(
            [x, z],
            [vx, vy, vz],
            [self.coarse.index_scale(), self.fine.index_scale()],
            KineticBins { n: &mut self.bin_n, v: &mut self.bin_v, vv: &mut self.bin_vv, fine_counts: &mut self.fine_counts },
        );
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
        (kin, v2, zsum)
    }

    /// The contact part of a soft observation, then its sums.
    fn contact_part(&mut self, sim: &Simulation, g: &crate::step::Geometry, kin: [f64; 6], v2: f64, zsum: f64) -> bool {
        let cfg = &sim.cfg;
        let p = &sim.state.particles;
        let n = p.len();

        // Contact virial, each pair once (j > i), shared between the bins
        // its segment crosses; elastic energy of overlaps and walls.
        let d = cfg.diameter_m;
        let r = 0.5 * d;
        let mut vir = [0.0; 6];
        let mut elastic = 0.0;
        let mut contacts = 0u64;
        // The pairs the last force pass found in contact, on these positions.
        for (i, j) in sim.contact_pairs() {
            let ([dx, dy, dz], dist) = g.separation([p.x[i], p.y[i], p.z[i]], [p.x[j], p.y[j], p.z[j]]);
            debug_assert!(dist <= d, "contact pair {i}, {j} not in contact");
            // Divided, where the force pass multiplies by 1/dist: the two
            // normals differ in the last bit, and /pressure has always used
            // this one (changing it would change the logs' bits).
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

        self.add_observation(cfg, n, kin, vir, elastic, contacts, v2, zsum)
    }

    /// Adds one observation's tensors and counts to the window sums.
    #[allow(clippy::too_many_arguments)]
    fn add_observation(
        &mut self,
        cfg: &crate::config::RunConfig,
        n: usize,
        kin: [f64; 6],
        vir: [f64; 6],
        elastic: f64,
        contacts: u64,
        v2: f64,
        zsum: f64,
    ) -> bool {
        let m = cfg.mass_kg;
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
            // See `kinetic_sums` for why this covers the positions too.
            finite: kinetic_j.is_finite() && zsum.is_finite(),
        };
        self.last.finite
    }
}

/// What the kinetic pass of an observation adds to: per 5 d bin the
/// particle count and the sums of v and of its products, and the
/// particles per fine bin.
struct KineticBins<'a> {
    n: &'a mut [f64],
    v: &'a mut [[f64; 3]],
    vv: &'a mut [[f64; 6]],
    fine_counts: &'a mut [u32],
}

/// The kinetic pass of `Observer::observe`: adds every particle to its
/// bins and returns the sum of z (for the potential energy).
///
/// The observation's finiteness test needs no sums of x and y: from a
/// finite state (which `run` checks at its start) a position can only
/// become non-finite through a velocity that is non-finite or whose square
/// overflows, in the step that moves it; a non-finite velocity stays so
/// (v + hF with F finite or not is never finite again), so the kinetic
/// energy of that observation is already non-finite. The sum of z, needed
/// anyway, is tested too.
///
/// Compiled for AVX2 too and picked at run time, like the step's streaming
/// loops: the same IEEE operations in the same order, so the same bits,
/// while VEX's three-operand forms drop the register copies that the
/// SSE2 build needs around every min, max and multiply.
#[multiversion(targets("x86_64+avx2"))]
fn kinetic_sums([x, z]: [&[f64]; 2], [vx, vy, vz]: [&[f64]; 3], [coarse, fine]: [(f64, usize); 2], out: KineticBins) -> f64 {
    let n = x.len();
    let (z, vx, vy, vz) = (&z[..n], &vx[..n], &vy[..n], &vz[..n]);
    let KineticBins { n: bin_n, v: bin_v, vv: bin_vv, fine_counts } = out;
    let coarse_of = |x: f64| bin_index(x * coarse.0, coarse.1);
    let fine_of = |x: f64| bin_index(x * fine.0, fine.1);
    let mut zsum = 0.0;
    // Storage is in cell order, x slowest, so particles come in runs of
    // one bin (about ten here): sums stay in registers within a run.
    let mut i = 0;
    while i < n {
        let b = coarse_of(x[i]);
        // An integer count (exact as f64 at the run's end, like the float sum).
        let (mut count, mut sv, mut svv) = (0u32, [0.0; 3], [0.0; 6]);
        while i < n && coarse_of(x[i]) == b {
            let (ux, uy, uz) = (vx[i], vy[i], vz[i]);
            count += 1;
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
            // Integer counts: no branch on the bin changing, which it
            // does at almost every particle (cells interleave the bins).
            fine_counts[fine_of(x[i])] += 1;
            i += 1;
        }
        bin_n[b] += count as f64;
        (0..3).for_each(|c| bin_v[b][c] += sv[c]);
        (0..6).for_each(|c| bin_vv[b][c] += svv[c]);
    }
    zsum
}
