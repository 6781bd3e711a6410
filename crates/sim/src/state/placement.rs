//! The seeded initial state (`init.placement`): particles placed at random
//! without overlap (uniformly, or a dense slab with gas beside it) with
//! Gaussian velocities, a head-on pair, one dropped sphere, or the last
//! snapshot of a log.

use super::{Particles, SimState};
use crate::config::{Boundary, Placement, RunConfig};
use crate::error::{Error, Result};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

/// Axis-aligned box available to particle centres.
struct Region {
    lo: [f64; 3],
    hi: [f64; 3],
}

/// Uniform grid of accepted centres, so each insertion checks O(1) others.
struct PlacementGrid {
    cell: f64,
    dims: [usize; 3],
    origin: [f64; 3],
    periodic: [bool; 3],
    box_m: [f64; 3],
    heads: Vec<Vec<u32>>,
}

impl PlacementGrid {
    fn new(cfg: &RunConfig, periodic: [bool; 3]) -> Self {
        let cell = cfg.diameter_m;
        let dims = [0, 1, 2].map(|a| ((cfg.box_m[a] / cell).floor() as usize).max(1));
        let cell_sizes = [0, 1, 2].map(|a| cfg.box_m[a] / dims[a] as f64);
        let cell = cell_sizes.iter().cloned().fold(f64::INFINITY, f64::min).max(cell);
        let dims = [0, 1, 2].map(|a| ((cfg.box_m[a] / cell).floor() as usize).max(1));
        PlacementGrid {
            cell,
            dims,
            origin: [0.0; 3],
            periodic,
            box_m: cfg.box_m,
            heads: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
        }
    }
    fn index(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|a| (((p[a] - self.origin[a]) / self.cell).floor().max(0.0) as usize).min(self.dims[a] - 1))
    }
    fn fits(&self, p: [f64; 3], placed: &[[f64; 3]], d2: f64) -> bool {
        let c = self.index(p);
        let range = |a: usize| -> Vec<usize> {
            let n = self.dims[a] as isize;
            let mut v: Vec<usize> = (-1..=1)
                .filter_map(|o| {
                    let i = c[a] as isize + o;
                    if self.periodic[a] { Some(i.rem_euclid(n) as usize) } else if i >= 0 && i < n { Some(i as usize) } else { None }
                })
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        for ix in range(0) {
            for iy in range(1) {
                for iz in range(2) {
                    for &j in &self.heads[(ix * self.dims[1] + iy) * self.dims[2] + iz] {
                        let q = placed[j as usize];
                        let mut r2 = 0.0;
                        for a in 0..3 {
                            let mut dx = p[a] - q[a];
                            if self.periodic[a] {
                                dx -= self.box_m[a] * (dx / self.box_m[a]).round();
                            }
                            r2 += dx * dx;
                        }
                        if r2 < d2 {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
    fn insert(&mut self, p: [f64; 3], id: u32) {
        let c = self.index(p);
        self.heads[(c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]].push(id);
    }
}

fn region_for(cfg: &RunConfig) -> Region {
    let r = cfg.radius_m();
    let mut lo = [0.0; 3];
    let mut hi = cfg.box_m;
    for a in 0..3 {
        if cfg.boundaries[a] != Boundary::Periodic {
            lo[a] += r;
            hi[a] -= r;
        }
    }
    Region { lo, hi }
}

/// Random sequential insertion of `count` centres into `region`; falls back to
/// a jittered cubic lattice when insertion jams.
fn place_in(
    cfg: &RunConfig,
    region: &Region,
    count: usize,
    rng: &mut ChaCha8Rng,
    grid: &mut PlacementGrid,
    placed: &mut Vec<[f64; 3]>,
) -> Result<()> {
    let start = placed.len();
    if insert_randomly(cfg, region, count, rng, grid, placed) {
        return Ok(());
    }
    // Jammed: restart this region on a lattice with spacing >= d.
    for id in start..placed.len() {
        let c = grid.index(placed[id]);
        let cell = &mut grid.heads[(c[0] * grid.dims[1] + c[1]) * grid.dims[2] + c[2]];
        cell.retain(|&j| j as usize != id);
    }
    placed.truncate(start);
    if place_on_lattice(cfg, region, count, rng, grid, placed) {
        return Ok(());
    }
    Err(Error::config(
        "particles.volume_fraction",
        format!(
            "{:.4} is too high to place {} particles in this cell without overlap",
            cfg.volume_fraction, cfg.n_particles
        ),
    ))
}

/// Random sequential insertion, up to 200 attempts per particle (and
/// 10 000 more): whether all `count` found room.
fn insert_randomly(
    cfg: &RunConfig,
    region: &Region,
    count: usize,
    rng: &mut ChaCha8Rng,
    grid: &mut PlacementGrid,
    placed: &mut Vec<[f64; 3]>,
) -> bool {
    let d2 = cfg.diameter_m * cfg.diameter_m;
    let start = placed.len();
    let max_attempts = 200 * count + 10_000;
    let mut attempts = 0;
    while placed.len() - start < count && attempts < max_attempts {
        attempts += 1;
        let p = [0, 1, 2].map(|a| region.lo[a] + rng.random::<f64>() * (region.hi[a] - region.lo[a]));
        if grid.fits(p, placed, d2) {
            grid.insert(p, placed.len() as u32);
            placed.push(p);
        }
    }
    placed.len() - start == count
}

/// `count` centres on random sites of the densest cubic lattice with room
/// for them at spacing >= d (shrunk 2 % at a time from the mean spacing),
/// each jittered within the margin: whether such a lattice exists.
fn place_on_lattice(
    cfg: &RunConfig,
    region: &Region,
    count: usize,
    rng: &mut ChaCha8Rng,
    grid: &mut PlacementGrid,
    placed: &mut Vec<[f64; 3]>,
) -> bool {
    let ext = [0, 1, 2].map(|a| region.hi[a] - region.lo[a]);
    let vol: f64 = ext.iter().product();
    let mut s = (vol / count as f64).cbrt();
    loop {
        let n_ax = [0, 1, 2].map(|a| {
            let periodic = cfg.boundaries[a] == Boundary::Periodic;
            if periodic { (ext[a] / s).floor() as usize } else { (ext[a] / s).floor() as usize + 1 }
        });
        if n_ax[0] * n_ax[1] * n_ax[2] >= count {
            let spacing = [0, 1, 2].map(|a| {
                let periodic = cfg.boundaries[a] == Boundary::Periodic;
                if periodic { ext[a] / n_ax[a] as f64 } else if n_ax[a] > 1 { ext[a] / (n_ax[a] - 1) as f64 } else { 0.0 }
            });
            let min_spacing = spacing.iter().zip(n_ax).filter(|(_, n)| *n > 1).map(|(s, _)| *s).fold(f64::INFINITY, f64::min);
            if min_spacing < cfg.diameter_m {
                return false;
            }
            let jitter = 0.5 * (min_spacing - cfg.diameter_m);
            let mut sites: Vec<[f64; 3]> = Vec::with_capacity(n_ax[0] * n_ax[1] * n_ax[2]);
            for i in 0..n_ax[0] {
                for j in 0..n_ax[1] {
                    for k in 0..n_ax[2] {
                        let idx = [i, j, k];
                        sites.push([0, 1, 2].map(|a| region.lo[a] + idx[a] as f64 * spacing[a]));
                    }
                }
            }
            // Seeded shuffle so the occupied sites are random.
            for i in (1..sites.len()).rev() {
                let j = (rng.random::<f64>() * (i + 1) as f64) as usize;
                sites.swap(i, j.min(i));
            }
            for mut p in sites.into_iter().take(count) {
                for (a, pa) in p.iter_mut().enumerate() {
                    let lo = region.lo[a];
                    let hi = region.hi[a];
                    *pa = (*pa + jitter * (2.0 * rng.random::<f64>() - 1.0)).clamp(lo, hi);
                }
                grid.insert(p, placed.len() as u32);
                placed.push(p);
            }
            return true;
        }
        s *= 0.98;
        if s < cfg.diameter_m {
            return false;
        }
    }
}

/// Positions and velocities of the last /particles snapshot of a log, with
/// z shifted to the plates' rest position (so the gap to each plate is kept).
fn start_from_log(cfg: &RunConfig, path: &std::path::Path) -> Result<Particles> {
    use crate::schema::{topic, v1};
    use prost::Message;
    let mut reader = crate::schema::reader::LogReader::open(path)?;
    let mut last: Option<v1::Particles> = None;
    let mut decode_error = None;
    reader.read(|m| {
        if m.channel.topic == topic::PARTICLES {
            match v1::Particles::decode(m.data) {
                Ok(p) => last = Some(p),
                Err(e) => decode_error = Some(e.to_string()),
            }
        }
        Ok(())
    })?;
    let bad = |msg: String| Error::config("init.start_log", format!("{}: {msg}", path.display()));
    if let Some(e) = decode_error {
        return Err(bad(format!("undecodable /particles message: {e}")));
    }
    let snap = last.ok_or_else(|| bad("no /particles snapshot".into()))?;
    let n = snap.x_m.len();
    if n != cfg.n_particles {
        return Err(bad(format!("snapshot has {n} particles, the config {} (set particles.count = {n})", cfg.n_particles)));
    }
    let arrays = [&snap.y_m, &snap.z_m, &snap.vx_m_per_s, &snap.vy_m_per_s, &snap.vz_m_per_s];
    if arrays.iter().any(|a| a.len() != n) {
        return Err(bad("snapshot arrays have different lengths".into()));
    }
    let plate_z = reader
        .metadata
        .get(crate::schema::RUN_METADATA)
        .and_then(|m| Some((m.get("amplitude_m")?.parse::<f64>().ok()?, m.get("frequency_hz")?.parse::<f64>().ok()?)))
        .map_or(0.0, |(a, f)| a * (std::f64::consts::TAU * f * snap.time_s).sin());
    let mut p = Particles::with_len(n);
    p.x.copy_from_slice(&snap.x_m);
    p.y.copy_from_slice(&snap.y_m);
    p.z.iter_mut().zip(&snap.z_m).for_each(|(z, s)| *z = s - plate_z);
    p.vx.copy_from_slice(&snap.vx_m_per_s);
    p.vy.copy_from_slice(&snap.vy_m_per_s);
    p.vz.copy_from_slice(&snap.vz_m_per_s);
    if p.x.iter().chain(&p.y).chain(&p.z).chain(&p.vx).chain(&p.vy).chain(&p.vz).any(|v| !v.is_finite()) {
        return Err(bad("non-finite values in the snapshot".into()));
    }
    Ok(p)
}

impl SimState {
    /// The seeded initial state described by `cfg.raw.init`.
    pub fn initial(cfg: &RunConfig) -> Result<SimState> {
        let n = cfg.n_particles;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let mut p = Particles::with_len(n);
        let init = &cfg.raw.init;
        let d = cfg.diameter_m;
        let centre = cfg.box_m.map(|l| 0.5 * l);
        match init.placement {
            Placement::Pair => {
                let half = 0.5 * (init.pair_gap_d * d + d);
                let v = 0.5 * init.pair_speed_m_per_s;
                for (i, s) in [(0usize, -1.0), (1, 1.0)] {
                    p.x[i] = centre[0] + s * half;
                    p.y[i] = centre[1];
                    p.z[i] = centre[2];
                    p.vx[i] = -s * v;
                }
            }
            Placement::Drop => {
                p.x[0] = centre[0];
                p.y[0] = centre[1];
                p.z[0] = cfg.radius_m() + 0.5 * d;
                p.vz[0] = -init.pair_speed_m_per_s;
            }
            Placement::Log => {
                let path = init.start_log.as_deref().unwrap_or_default();
                p = start_from_log(cfg, std::path::Path::new(path))?;
            }
            Placement::Random | Placement::Slab => {
                // Positions first, then velocities: the order of the draws.
                let n_slab = place_positions(cfg, &mut rng, &mut p)?;
                initial_velocities(cfg, &mut rng, &mut p, n_slab)?;
            }
        }
        Ok(SimState { particles: p, ..Default::default() })
    }
}

/// Random non-overlapping positions, uniform over the cell or as a slab
/// then gas; returns how many are in the slab (placed first).
fn place_positions(cfg: &RunConfig, rng: &mut ChaCha8Rng, p: &mut Particles) -> Result<usize> {
    let (n, init, d) = (cfg.n_particles, &cfg.raw.init, cfg.diameter_m);
    let periodic = cfg.boundaries.map(|b| b == Boundary::Periodic);
    let mut grid = PlacementGrid::new(cfg, periodic);
    let mut placed = Vec::with_capacity(n);
    let mut n_slab = 0usize;
    let full = region_for(cfg);
    if init.placement == Placement::Random {
        place_in(cfg, &full, n, rng, &mut grid, &mut placed)?;
    } else {
        let (pl, pg) = (init.slab_phi_liquid, init.slab_phi_gas);
        let lx = cfg.box_m[0];
        let slab_len = (cfg.volume_fraction - pg) * lx / (pl - pg);
        let area = cfg.box_m[1] * cfg.box_m[2];
        let v_p = std::f64::consts::PI * d.powi(3) / 6.0;
        let n_l = ((pl * area * slab_len / v_p).round() as usize).min(n);
        let mut slab = region_for(cfg);
        slab.hi[0] = slab.hi[0].min(slab.lo[0] + slab_len);
        let mut gas = region_for(cfg);
        gas.lo[0] = slab.hi[0];
        place_in(cfg, &slab, n_l, rng, &mut grid, &mut placed)?;
        n_slab = n_l;
        place_in(cfg, &gas, n - n_l, rng, &mut grid, &mut placed)?;
    }
    for (i, q) in placed.iter().enumerate() {
        p.x[i] = q[0];
        p.y[i] = q[1];
        p.z[i] = q[2];
    }
    Ok(n_slab)
}

/// Maxwellian velocities with zero total momentum: one σ, or the slab's
/// and the gas's (the first `n_slab` particles are the slab's).
fn initial_velocities(cfg: &RunConfig, rng: &mut ChaCha8Rng, p: &mut Particles, n_slab: usize) -> Result<()> {
    let (n, init) = (cfg.n_particles, &cfg.raw.init);
    let sigma = init.velocity_std_m_per_s;
    let per_phase = init.placement == Placement::Slab
        && (init.slab_velocity_std_liquid_m_per_s.is_some() || init.slab_velocity_std_gas_m_per_s.is_some());
    if per_phase {
        let s_l = init.slab_velocity_std_liquid_m_per_s.unwrap_or(sigma);
        let s_g = init.slab_velocity_std_gas_m_per_s.unwrap_or(sigma);
        for i in 0..n {
            let s = if i < n_slab { s_l } else { s_g };
            let z: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
            (p.vx[i], p.vy[i], p.vz[i]) = (s * z[0], s * z[1], s * z[2]);
        }
    } else if sigma > 0.0 {
        let normal = Normal::new(0.0, sigma).map_err(|e| Error::config_source("init.velocity_std_m_per_s", e))?;
        for i in 0..n {
            p.vx[i] = normal.sample(rng);
            p.vy[i] = normal.sample(rng);
            p.vz[i] = normal.sample(rng);
        }
    } else {
        return Ok(());
    }
    if n > 1 {
        for v in [&mut p.vx, &mut p.vy, &mut p.vz] {
            let mean = v.iter().sum::<f64>() / n as f64;
            v.iter_mut().for_each(|x| *x -= mean);
        }
    }
    Ok(())
}
