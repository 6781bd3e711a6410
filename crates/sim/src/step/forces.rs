//! The force pass: pair contacts from the neighbour list, gravity, plates and
//! end walls, for one chunk of particles. Also accumulates the power injected
//! by the plates and dissipated in contacts, for the energy budget.

use super::geometry::Geometry;
use crate::config::RunConfig;
use multiversion::multiversion;
use super::neighbours::ChunkRows;
use crate::physics::contact::{ContactCoeffs, dissipated_power, normal_force_stepped};
use crate::physics::walls::{self, WallContact};
use crate::physics::PlateState;
use super::search::{ContactSearch, SearchView, entries_in_contact};
use std::ops::Range;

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
fn predicted(v_half: f64, f_old: f64, inp: &ForceInputs) -> f64 {
    if inp.predict { v_half + inp.half_dt_over_m * f_old } else { v_half }
}

/// A pair in contact, found from the row of its lower storage index `i`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairContact {
    pub i: u32,
    pub j: u32,
    /// Force on i, f n with n the unit vector from j to i, N.
    pub f_n: [f64; 3],
    /// Overlap, m.
    pub overlap_m: f64,
    /// Power dissipated in the contact, W.
    pub dissipated_w: f64,
}

/// One side of a pair contact, as the particle `local` (index within its
/// chunk) sees it.
#[derive(Debug, Clone, Copy, Default)]
pub struct SideContact {
    pub local: u16,
    pub partner_id: u32,
    /// Force on this particle, N.
    pub f: [f64; 3],
    pub overlap_m: f64,
    pub dissipated_w: f64,
}

/// Scratch of the contact search of one chunk. Aligned so that no two
/// chunks' scratch (whose lengths change with every push) share a cache
/// line: neighbouring chunks may be on different threads.
#[derive(Debug, Default)]
#[repr(align(128))]
pub struct ContactScratch {
    /// Entries of the chunk's rows found in contact.
    found: Vec<u32>,
    /// The pairs of those entries with their forces.
    pub pairs: Vec<PairContact>,
    /// Indices into `pairs` of the pairs whose j lies in a later chunk.
    pub crossing: Vec<u32>,
}

impl ContactScratch {
    /// The first `n` entries found by the last `search_rows`.
    pub fn found_entries(&self, n: usize) -> &[u32] {
        &self.found[..n]
    }
}

/// The entries of one chunk's rows (its first slot `base`, the view from
/// there to its reach) closer than one diameter, into `scratch.found` in
/// order, by `kernel`; returns how many.
pub fn search_rows(kernel: ContactSearch, g: &Geometry, d: f64, view: SearchView, rows: &ChunkRows, base: usize, scratch: &mut ContactScratch) -> usize {
    let n_view = view.pos[0].len();
    let idx = &rows.idx[..];
    let owner = &rows.owner[..idx.len()];
    // Every partner lies after its owner and within the chunk's reach, by
    // construction of the list (`NeighbourList::build`, `ChunkRows::reach`),
    // and so within the view; debug builds check it.
    debug_assert!(idx.iter().all(|&j| j as usize > base && (j as usize) < base + n_view), "a partner outside the chunk's view");
    if scratch.found.len() < idx.len() {
        scratch.found.resize(idx.len(), 0);
    }
    let found = &mut scratch.found[..idx.len()];
    let images = [g.axis_image(0), g.axis_image(1), g.axis_image(2)];
    entries_in_contact(kernel, view, owner, idx, base, images, d * d, found)
}

/// Finds the pairs in contact among the rows of one chunk and computes
/// their forces.
///
/// Pairs in contact are few (about 1.5% of list entries in the paper's
/// cells), so one flat loop over every entry of the chunk first records the
/// entries in contact without a data-dependent branch; only those get a
/// force. The force is exactly antisymmetric (every operation on the pair
/// flips sign exactly when i and j swap), so computing it once from i's side
/// gives both particles the bits a per-particle loop would.
pub fn find_contacts(
    inp: &ForceInputs,
    view: SearchView,
    v: [&[f64]; 3],
    f_old: [&[f64]; 3],
    rows: &ChunkRows,
    range: Range<usize>,
    scratch: &mut ContactScratch,
) {
    let g = inp.geom;
    let d = inp.diameter_m;
    let [x, y, z] = view.pos;
    // The arrays start at the chunk's first slot and reach at least to the
    // last partner of its rows (every partner comes later in storage).
    let base = range.start;
    let n_view = x.len();
    assert!(v.iter().chain(f_old.iter()).all(|a| a.len() == n_view));
    assert!(range.len() <= n_view);
    let n_found = search_rows(inp.contact_search, g, d, view, rows, base, scratch);
    let (idx, owner) = (&rows.idx[..], &rows.owner[..rows.idx.len()]);
    let found = &scratch.found[..n_found];

    scratch.pairs.clear();
    scratch.crossing.clear();
    for &e in found {
        // Local indices into the view, and the slots they stand for.
        let i = owner[e as usize] as usize;
        let j = idx[e as usize] as usize - base;
        // The same operations as the search loop, so the same distance.
        let dx = g.min_image(0, x[i] - x[j]);
        let dy = g.min_image(1, y[i] - y[j]);
        let dz = g.min_image(2, z[i] - z[j]);
        let dist = (dx * dx + dy * dy + dz * dz).sqrt();
        let inv = 1.0 / dist;
        let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv);
        let overlap = d - dist;
        // Overlap grows while the spheres approach: ξ̇ = −(v_i − v_j)·n.
        let pred = |a: usize, k: usize| predicted(v[a][k], f_old[a][k], inp);
        let xi_dot = -((pred(0, i) - pred(0, j)) * nx + (pred(1, i) - pred(1, j)) * ny + (pred(2, i) - pred(2, j)) * nz);
        let f = normal_force_stepped(overlap, xi_dot, inp.dt_s, &inp.pair);
        if base + j >= range.end {
            scratch.crossing.push(scratch.pairs.len() as u32);
        }
        scratch.pairs.push(PairContact {
            i: (base + i) as u32,
            j: (base + j) as u32,
            f_n: [f * nx, f * ny, f * nz],
            overlap_m: overlap,
            dissipated_w: dissipated_power(overlap, xi_dot, f, &inp.pair),
        });
    }
}

/// Both sides of the pair contacts of the particles in `range` (chunk
/// `chunk`), sorted by (particle, partner id): the order in which a
/// per-particle loop over id-sorted full rows would sum them. A pair is
/// found by the chunk of its lower slot i; its other side j may lie in a
/// later chunk, which collects it from that chunk's `crossing` list. Only
/// the chunks whose rows reach this one are read (`rows[e].reach`, from
/// `first_source` on): the others' lists were just written by other
/// threads, and reading them all cost a cache miss each.
pub fn gather_sides<'s>(
    chunk: usize,
    range: Range<usize>,
    searched: &'s dyn Fn(usize) -> &'s ContactScratch,
    rows: &[ChunkRows],
    first_source: usize,
    id: &[u32],
    sides: &mut Vec<SideContact>,
) {
    sides.clear();
    let side = |p: &PairContact, me: usize, other: usize, sign: f64| SideContact {
        local: (me - range.start) as u16,
        partner_id: id[other],
        f: [sign * p.f_n[0], sign * p.f_n[1], sign * p.f_n[2]],
        overlap_m: p.overlap_m,
        dissipated_w: p.dissipated_w,
    };
    for p in &searched(chunk).pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        sides.push(side(p, i, j, 1.0));
        if range.contains(&j) {
            sides.push(side(p, j, i, -1.0));
        }
    }
    // j > i, so only earlier chunks can hold pairs reaching into this one.
    for e in first_source..chunk {
        if (rows[e].reach as usize) < chunk {
            continue;
        }
        let earlier = searched(e);
        for &k in &earlier.crossing {
            let p = &earlier.pairs[k as usize];
            let (i, j) = (p.i as usize, p.j as usize);
            if range.contains(&j) {
                sides.push(side(p, j, i, -1.0));
            }
        }
    }
    if sides.len() > 1 {
        // One integer key: cheaper to compare than the pair.
        sides.sort_unstable_by_key(|c| ((c.local as u64) << 32) | c.partner_id as u64);
    }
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
    let dt = inp.dt_s;
    let w = inp.weight_n;
    let mut t = ForceTotals::default();
    let n = x.len();
    let (y, z) = (&y[..n], &z[..n]);
    let ChunkOut { fx, fy, fz, vx: ux, vy: uy, vz: uz } = out;
    let (fx, fy, fz) = (&mut fx[..n], &mut fy[..n], &mut fz[..n]);
    let (ux, uy, uz) = (&mut ux[..n], &mut uy[..n], &mut uz[..n]);

    let bottom = inp.plate.z_m;
    let top = inp.plate.top_z_m(g.box_m[2]);
    let vp = inp.plate.v_m_per_s;
    touching.clear();
    touching.resize(n.div_ceil(8), 0);
    mark_touching(touching, [x, y, z], g, r, bottom, top);
    // The exact tests of the plate and wall forces below.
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

    // The particles touching a plate or wall: exact tests in the marked
    // blocks only.
    on_boundary.clear();
    for (b, _) in touching.iter().enumerate().filter(|&(_, &t)| t != 0) {
        on_boundary.extend((8 * b..(8 * b + 8).min(n)).filter(|&k| touches(k)).map(|k| k as u32));
    }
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
        if g.plates {
            let [ov_bottom, ov_top] = walls::plate_overlaps(zi, bottom, top, r);
            let [closing_bottom, closing_top] = walls::plate_closing(vzi, vp);
            if ov_bottom > 0.0 {
                let f = wall_contact(ov_bottom, closing_bottom, dt, &inp.wall, inp.deep_overlap_m, &mut t).force_n;
                az += f;
                t.injected_w += walls::plate_power(f, vp);
            }
            if ov_top > 0.0 {
                let f = wall_contact(ov_top, closing_top, dt, &inp.wall, inp.deep_overlap_m, &mut t).force_n;
                az -= f;
                // The top plate pushes down: −f along z, so −f vp
                // (the same bits as subtracting f vp).
                t.injected_w += walls::plate_power(-f, vp);
            }
        }
        if g.walls[0] {
            ax += static_walls(xi, vxi, g.box_m[0], r, dt, &inp.wall, inp.deep_overlap_m, true, &mut t);
        }
        if g.walls[1] {
            ay += static_walls(yi, vyi, g.box_m[1], r, dt, &inp.wall, inp.deep_overlap_m, false, &mut t);
        }
        if g.walls[2] {
            az += static_walls(zi, vzi, g.box_m[2], r, dt, &inp.wall, inp.deep_overlap_m, false, &mut t);
        }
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

/// Marks the blocks of 8 particles where one may touch a plate or a static
/// wall: every block with a particle that the force's exact test
/// (`r - (p - lo) > 0 | r - (hi - p) > 0`) finds touching, and possibly a
/// few more within a hair of touching, whose particles the force stage then
/// tests exactly one by one. A NaN position marks nothing, as the exact
/// test finds nothing either.
fn mark_touching(blocks: &mut [u8], pos: [&[f64]; 3], g: &Geometry, r: f64, bottom: f64, top: f64) {
    let n = pos[0].len();
    assert!(blocks.len() == n.div_ceil(8) && pos.iter().all(|p| p.len() == n));
    // Per axis: the two walls lo and hi.
    let mut tests: [(usize, f64, f64); 3] = [(0, 0.0, 0.0); 3];
    let mut n_tests = 0;
    if g.plates {
        tests[n_tests] = (2, bottom, top);
        n_tests += 1;
    }
    for a in 0..3 {
        if g.walls[a] {
            tests[n_tests] = (a, 0.0, g.box_m[a]);
            n_tests += 1;
        }
    }
    let tests = &tests[..n_tests];
    blocks.fill(0);
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present; the lengths are checked above.
        done = unsafe { mark_touching_avx2(blocks, pos, tests, r) };
    }
    for k in done..n {
        for &(a, lo, hi) in tests {
            let p = pos[a][k];
            blocks[k / 8] |= ((r - (p - lo) > 0.0) | (r - (hi - p) > 0.0)) as u8;
        }
    }
}

/// One comparison per wall instead of the exact test's subtractions:
/// `p < lo + r + δ` and `p > hi - r - δ`. The exact test `r - (p - lo) > 0`
/// holds only when the rounded p - lo is below r (a rounded difference has
/// the sign of the exact one), which needs p < lo + r by more than a few
/// ulps of the coordinates; δ is a billionth of their scale, far more.
fn touch_thresholds(lo: f64, hi: f64, r: f64) -> (f64, f64) {
    let delta = 1e-9 * (lo.abs() + hi.abs() + r);
    (lo + r + delta, hi - r - delta)
}

/// The full blocks of `mark_touching`, four particles per comparison;
/// returns how many particles it covered.
///
/// # Safety
/// AVX2 must be available; `blocks` must hold a flag per 8 particles.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn mark_touching_avx2(blocks: &mut [u8], pos: [&[f64]; 3], tests: &[(usize, f64, f64)], r: f64) -> usize {
    use std::arch::x86_64::*;
    let n = pos[0].len();
    let full = n / 8;
    for &(a, lo, hi) in tests {
        let (below, above) = touch_thresholds(lo, hi, r);
        let (below, above) = (_mm256_set1_pd(below), _mm256_set1_pd(above));
        let p = pos[a].as_ptr();
        for (b, flag) in blocks[..full].iter_mut().enumerate() {
            // SAFETY: 8 b + 8 <= 8 full <= n.
            let (v0, v1) = unsafe { (_mm256_loadu_pd(p.add(8 * b)), _mm256_loadu_pd(p.add(8 * b + 4))) };
            let near = _mm256_or_pd(
                _mm256_or_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(v0, below), _mm256_cmp_pd::<_CMP_GT_OQ>(v0, above)),
                _mm256_or_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(v1, below), _mm256_cmp_pd::<_CMP_GT_OQ>(v1, above)),
            );
            *flag |= (_mm256_movemask_pd(near) != 0) as u8;
        }
    }
    8 * full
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn block_touching_marks_the_blocks_with_a_touching_particle() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n: usize = 203;
        let mut pos: [Vec<f64>; 3] = [0, 1, 2].map(|_| (0..n).map(|_| rng.random::<f64>() * 10.0).collect());
        let geom = Geometry::for_test([10.0, 10.0, 9.0], [false, true, false], [true, false, false], true);
        let (r, bottom) = (0.5, 0.3);
        let top = bottom + geom.box_m[2];
        // Right at the contact distance, on either side, in blocks of their own.
        let at = |lo: f64| lo + r;
        for (k, z) in [(20, at(bottom)), (28, f64::from_bits(at(bottom).to_bits() - 1)), (36, f64::from_bits(at(bottom).to_bits() + 1))] {
            for j in 8 * (k / 8)..8 * (k / 8) + 8 {
                pos[0][j] = 5.0;
                pos[2][j] = 4.0;
            }
            pos[2][k] = z;
        }
        pos[2][44] = f64::NAN;
        let p = [&pos[0][..], &pos[1][..], &pos[2][..]];
        let mut blocks = vec![0u8; n.div_ceil(8)];
        mark_touching(&mut blocks, p, &geom, r, bottom, top);
        let touches = |k: usize| {
            (r - (p[2][k] - bottom) > 0.0) | (r - (top - p[2][k]) > 0.0) | (r - p[0][k] > 0.0) | (r - (geom.box_m[0] - p[0][k]) > 0.0)
        };
        let exact: Vec<u8> = (0..blocks.len()).map(|b| (8 * b..(8 * b + 8).min(n)).any(touches) as u8).collect();
        assert!(exact.iter().zip(&blocks).all(|(&e, &m)| m >= e), "a block with a touching particle is unmarked");
        // The only extra blocks: the particles exactly at and one ulp
        // beyond contact.
        let extra: Vec<usize> = (0..blocks.len()).filter(|&b| blocks[b] > exact[b]).collect();
        assert_eq!(extra, vec![20 / 8, 36 / 8]);
        assert_eq!(exact[28 / 8], 1, "an ulp inside contact touches");
        assert!(exact.contains(&0) && exact.contains(&1), "both kinds of block");
    }
}
