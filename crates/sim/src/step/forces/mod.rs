//! The force pass: pair contacts from the neighbour list, gravity, plates and
//! end walls, for one chunk of particles. Also accumulates the power injected
//! by the plates and dissipated in contacts, for the energy budget.
//!
//! The pairs (`pairs.rs`) are found and their forces computed per chunk
//! first; the per-particle stage here then sums each particle's force,
//! testing for plates and walls only in the blocks `simd/touching.rs` marks.

mod pairs;

pub use pairs::{ContactScratch, PairContact, SideContact, find_contacts, gather_sides, search_rows};

use super::geometry::Geometry;
use super::search::ContactSearch;
use crate::config::RunConfig;
use crate::physics::PlateState;
use crate::physics::contact::ContactCoeffs;
use crate::physics::walls::{self, WallContact};
use super::simd::touching::mark_touching;
use multiversion::multiversion;

/// Everything a force pass reads besides the particles.
pub struct ForceInputs<'a> {
    /// Half kick h = dt/2m: the dashpots see the predicted velocity
    /// v + h F_old (v the half-step velocity, F_old the last step's force),
    /// i.e. v(t) + dt a(t) (see `integrate`).
    pub half_dt_over_m: f64,
    /// False for the very first force pass, where v is the initial velocity
    /// itself and there is no previous force.
    pub predict: bool,
    pub geom: &'a Geometry,
    pub pair: ContactCoeffs,
    pub wall: ContactCoeffs,
    pub plate: PlateState,
    pub diameter_m: f64,
    pub weight_n: f64,
    pub dt_s: f64,
    /// Overlaps counted in `ForceTotals::deep_contacts`: 0.1 d and 0.2 d, m.
    pub deep_overlap_m: [f64; 2],
    /// The contact-search kernel (every one finds the same pairs).
    pub contact_search: ContactSearch,
}

impl<'a> ForceInputs<'a> {
    /// The inputs of a force pass of `cfg`'s run, with the plates at `plate`.
    pub fn new(cfg: &RunConfig, geom: &'a Geometry, plate: PlateState, contact_search: ContactSearch, predict: bool) -> Self {
        ForceInputs {
            half_dt_over_m: 0.5 * cfg.dt_s / cfg.mass_kg,
            predict,
            geom,
            pair: cfg.pair,
            wall: cfg.wall,
            plate,
            diameter_m: cfg.diameter_m,
            weight_n: cfg.mass_kg * cfg.gravity_m_per_s2,
            dt_s: cfg.dt_s,
            deep_overlap_m: [0.1 * cfg.diameter_m, 0.2 * cfg.diameter_m],
            contact_search,
        }
    }
}

/// Per-chunk sums of one force pass, reduced in chunk order.
#[derive(Debug, Clone, Copy, Default)]
pub struct ForceTotals {
    /// Power put in by the plates, W.
    pub injected_w: f64,
    /// Power dissipated in pair and wall contacts, W.
    pub dissipated_w: f64,
    /// Normal force on the low-x and high-x end walls, N.
    pub end_wall_low_n: f64,
    pub end_wall_high_n: f64,
    /// Largest overlap of any contact, m.
    pub max_overlap_m: f64,
    /// Directed pair contacts (each pair counted from both sides).
    pub pair_contacts_directed: u64,
    /// Contact-steps past `ForceInputs::deep_overlap_m` (0.1 d, 0.2 d):
    /// directed pair sides (each pair twice) plus twice each plate or wall
    /// contact, so that half of it counts every contact once.
    pub deep_contacts_x2: [u64; 2],
}

impl ForceTotals {
    pub fn add(&mut self, o: &ForceTotals) {
        self.injected_w += o.injected_w;
        self.dissipated_w += o.dissipated_w;
        self.end_wall_low_n += o.end_wall_low_n;
        self.end_wall_high_n += o.end_wall_high_n;
        self.max_overlap_m = self.max_overlap_m.max(o.max_overlap_m);
        self.pair_contacts_directed += o.pair_contacts_directed;
        self.deep_contacts_x2[0] += o.deep_contacts_x2[0];
        self.deep_contacts_x2[1] += o.deep_contacts_x2[1];
    }
}

/// Adds a plate or wall contact at overlap `xi` (its dissipation, overlap
/// and depth) to `t` and returns it.
#[inline(always)]
fn wall_contact(xi: f64, xi_dot: f64, dt: f64, c: &ContactCoeffs, deep: [f64; 2], t: &mut ForceTotals) -> WallContact {
    let w = walls::wall_contact(xi, xi_dot, dt, c);
    t.dissipated_w += w.dissipated_w;
    t.max_overlap_m = t.max_overlap_m.max(xi);
    t.deep_contacts_x2[0] += 2 * (xi > deep[0]) as u64;
    t.deep_contacts_x2[1] += 2 * (xi > deep[1]) as u64;
    w
}

/// Static walls at 0 and L along one axis: returns the force along the axis
/// and adds end-wall forces (x only) to the totals.
#[inline(always)]
fn static_walls(pos: f64, vel: f64, len: f64, r: f64, dt: f64, c: &ContactCoeffs, deep: [f64; 2], end_walls: bool, t: &mut ForceTotals) -> f64 {
    let mut push = 0.0;
    let [lo, hi] = walls::static_wall_overlaps(pos, len, r);
    let [lo_dot, hi_dot] = walls::static_wall_closing(vel);
    if lo > 0.0 {
        let f = wall_contact(lo, lo_dot, dt, c, deep, t).force_n;
        push += f;
        if end_walls {
            t.end_wall_low_n += f;
        }
    }
    if hi > 0.0 {
        let f = wall_contact(hi, hi_dot, dt, c, deep, t).force_n;
        push -= f;
        if end_walls {
            t.end_wall_high_n += f;
        }
    }
    push
}

/// The velocity a dashpot sees, from the half-step velocity and the last
/// force: the same operations as the first half kick, once more.
#[inline(always)]
pub(super) fn predicted(v_half: f64, f_old: f64, inp: &ForceInputs) -> f64 {
    if inp.predict { v_half + inp.half_dt_over_m * f_old } else { v_half }
}

/// Forces and velocities of one chunk, local to its range.
pub struct ChunkOut<'a> {
    /// On entry the last step's forces; on return the new ones.
    pub fx: &'a mut [f64],
    pub fy: &'a mut [f64],
    pub fz: &'a mut [f64],
    /// Half-step velocities, which the second half kick v += F dt/2m
    /// completes (with `KICK`).
    pub vx: &'a mut [f64],
    pub vy: &'a mut [f64],
    pub vz: &'a mut [f64],
}

/// Scratch of the per-particle stage of one chunk, aligned as
/// `ContactScratch` is.
#[derive(Debug, Default)]
#[repr(align(128))]
pub struct ParticleScratch {
    /// Both sides of the chunk's pair contacts (`gather_sides`).
    pub sides: Vec<SideContact>,
    /// Per block of 8 particles: 1 if one of them touches a plate or wall.
    pub touching: Vec<u8>,
    /// Particles that touch something, with their force and kicked velocity.
    special: Vec<(u32, [f64; 3], [f64; 3])>,
    /// Particles that touch a plate or wall, in order.
    on_boundary: Vec<u32>,
}

/// Sums the total force on each particle of `range` (positions `pos`, the
/// chunk's own) into `out.f*` (gravity,
/// its pair contacts `scratch.sides`, plates and walls) and, with `KICK`, applies
/// the second half kick `v += h F`.
///
/// Almost every particle feels gravity alone, so the stage runs as three
/// passes: a vectorised test marks the blocks of 8 particles where one
/// touches a plate or wall;
/// those and the ones with pair contacts get their full force, one by one
/// and in order (the totals are summed in particle order); then a
/// vectorised pass gives every particle gravity and its kick, and the
/// particles of the second pass are written over it.
pub fn force_chunk<const KICK: bool>(
    inp: &ForceInputs,
    [x, y, z]: [&[f64]; 3],
    out: ChunkOut,
    scratch: &mut ParticleScratch,
) -> ForceTotals {
    let ParticleScratch { sides, touching, special, on_boundary } = scratch;
    let sides = &sides[..];
    let h = inp.half_dt_over_m;
    let g = inp.geom;
    let r = 0.5 * inp.diameter_m;
    let w = inp.weight_n;
    let mut t = ForceTotals::default();
    let n = x.len();
    let (y, z) = (&y[..n], &z[..n]);
    let ChunkOut { fx, fy, fz, vx: ux, vy: uy, vz: uz } = out;
    let (fx, fy, fz) = (&mut fx[..n], &mut fy[..n], &mut fz[..n]);
    let (ux, uy, uz) = (&mut ux[..n], &mut uy[..n], &mut uz[..n]);

    let bottom = inp.plate.z_m;
    let top = inp.plate.top_z_m(g.box_m[2]);
    boundary_particles(on_boundary, touching, [x, y, z], g, r, [bottom, top]);
    // Particles with a contact of any kind, in order: the owners of the
    // sorted pair sides merged with those touching a boundary, so that only
    // they are visited.
    special.clear();
    let mut next = 0usize;
    let owner_of = |c: usize| if c < sides.len() { sides[c].local as usize } else { usize::MAX };
    let mut next_owner = owner_of(0);
    let mut boundary = on_boundary.iter().map(|&k| k as usize).peekable();
    loop {
        let k = next_owner.min(boundary.peek().copied().unwrap_or(usize::MAX));
        if k == usize::MAX {
            break;
        }
        boundary.next_if_eq(&k);
        let (xi, yi, zi) = (x[k], y[k], z[k]);
        let (vxi, vyi, vzi) = (predicted(ux[k], fx[k], inp), predicted(uy[k], fy[k], inp), predicted(uz[k], fz[k], inp));
        let (mut ax, mut ay, mut az) = (0.0, 0.0, -w);
        while next_owner == k {
            let c = &sides[next];
            ax += c.f[0];
            ay += c.f[1];
            az += c.f[2];
            // Each pair is seen from both sides: count half here.
            t.dissipated_w += 0.5 * c.dissipated_w;
            t.max_overlap_m = t.max_overlap_m.max(c.overlap_m);
            t.pair_contacts_directed += 1;
            t.deep_contacts_x2[0] += (c.overlap_m > inp.deep_overlap_m[0]) as u64;
            t.deep_contacts_x2[1] += (c.overlap_m > inp.deep_overlap_m[1]) as u64;
            next += 1;
            next_owner = owner_of(next);
        }
        boundary_forces([xi, yi, zi], [vxi, vyi, vzi], [&mut ax, &mut ay, &mut az], inp, [bottom, top], &mut t);
        let v = if KICK { [ux[k] + h * ax, uy[k] + h * ay, uz[k] + h * az] } else { [ux[k], uy[k], uz[k]] };
        special.push((k as u32, [ax, ay, az], v));
    }

    gravity_and_kick::<KICK>([fx, fy, fz], [ux, uy, uz], h, w);
    for &(k, f, v) in special.iter() {
        let k = k as usize;
        (fx[k], fy[k], fz[k]) = (f[0], f[1], f[2]);
        (ux[k], uy[k], uz[k]) = (v[0], v[1], v[2]);
    }
    t
}

/// The particles of the chunk that touch a plate or wall, in order, into
/// `on_boundary`: a vectorised test marks the blocks of 8 where one may
/// (`touching`), and the exact tests run in those blocks only.
#[inline(always)]
fn boundary_particles(on_boundary: &mut Vec<u32>, touching: &mut Vec<u8>, [x, y, z]: [&[f64]; 3], g: &Geometry, r: f64, [bottom, top]: [f64; 2]) {
    let n = x.len();
    touching.clear();
    touching.resize(n.div_ceil(8), 0);
    mark_touching(touching, [x, y, z], g, r, bottom, top);
    // The exact tests of the plate and wall forces in `boundary_forces`.
    let touches = |k: usize| {
        let mut t = false;
        if g.plates {
            let [b, u] = walls::plate_overlaps(z[k], bottom, top, r);
            t |= (b > 0.0) | (u > 0.0);
        }
        for (a, p) in [(0, x), (1, y), (2, z)] {
            if g.walls[a] {
                let [lo, hi] = walls::static_wall_overlaps(p[k], g.box_m[a], r);
                t |= (lo > 0.0) | (hi > 0.0);
            }
        }
        t
    };
    on_boundary.clear();
    for (b, _) in touching.iter().enumerate().filter(|&(_, &t)| t != 0) {
        on_boundary.extend((8 * b..(8 * b + 8).min(n)).filter(|&k| touches(k)).map(|k| k as u32));
    }
}

/// Adds the plate and wall forces on one particle (at `p`, dashpots seeing
/// `v`) to its force `[ax, ay, az]`, in the order the step always summed
/// them (bottom plate, top plate, walls in x, y, z), and their powers and
/// contacts to `t`.
#[inline(always)]
fn boundary_forces(p: [f64; 3], v: [f64; 3], [ax, ay, az]: [&mut f64; 3], inp: &ForceInputs, [bottom, top]: [f64; 2], t: &mut ForceTotals) {
    let (g, r, dt, vp) = (inp.geom, 0.5 * inp.diameter_m, inp.dt_s, inp.plate.v_m_per_s);
    if g.plates {
        let [ov_bottom, ov_top] = walls::plate_overlaps(p[2], bottom, top, r);
        let [closing_bottom, closing_top] = walls::plate_closing(v[2], vp);
        if ov_bottom > 0.0 {
            let f = wall_contact(ov_bottom, closing_bottom, dt, &inp.wall, inp.deep_overlap_m, t).force_n;
            *az += f;
            t.injected_w += walls::plate_power(f, vp);
        }
        if ov_top > 0.0 {
            let f = wall_contact(ov_top, closing_top, dt, &inp.wall, inp.deep_overlap_m, t).force_n;
            *az -= f;
            // The top plate pushes down: −f along z, so −f vp
            // (the same bits as subtracting f vp).
            t.injected_w += walls::plate_power(-f, vp);
        }
    }
    if g.walls[0] {
        *ax += static_walls(p[0], v[0], g.box_m[0], r, dt, &inp.wall, inp.deep_overlap_m, true, t);
    }
    if g.walls[1] {
        *ay += static_walls(p[1], v[1], g.box_m[1], r, dt, &inp.wall, inp.deep_overlap_m, false, t);
    }
    if g.walls[2] {
        *az += static_walls(p[2], v[2], g.box_m[2], r, dt, &inp.wall, inp.deep_overlap_m, false, t);
    }
}

/// F = (0, 0, −mg) and, with `KICK`, v += h F, for every particle.
#[multiversion(targets("x86_64+avx2"))]
fn gravity_and_kick<const KICK: bool>([fx, fy, fz]: [&mut [f64]; 3], [vx, vy, vz]: [&mut [f64]; 3], h: f64, w: f64) {
    let n = fx.len();
    let (fy, fz, vx, vy, vz) = (&mut fy[..n], &mut fz[..n], &mut vx[..n], &mut vy[..n], &mut vz[..n]);
    for k in 0..n {
        fx[k] = 0.0;
        fy[k] = 0.0;
        fz[k] = -w;
        if KICK {
            // The same operations as for any other force, so the same bits.
            vx[k] += h * 0.0;
            vy[k] += h * 0.0;
            vz[k] += h * -w;
        }
    }
}
