//! Pair contacts of one chunk: the contact search over its rows, the force
//! of each pair found (computed once, from its lower slot), and both sides
//! of every pair gathered in partner-id order for the per-particle stage.

use super::{ForceInputs, predicted};
use crate::physics::contact::{dissipated_power, normal_force_stepped};
use crate::step::geometry::Geometry;
use crate::step::neighbours::ChunkRows;
use crate::step::search::{ContactSearch, SearchView, entries_in_contact};
use std::ops::Range;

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
        let ([dx, dy, dz], dist) = g.separation([x[i], y[i], z[i]], [x[j], y[j], z[j]]);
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
