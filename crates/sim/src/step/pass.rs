//! The chunked passes over the particles: phase 1, `kick_drift`, on its own
//! at the start of a batch, and the force pass (phases 4 and 5), which on
//! all but the last step of a batch also runs the next step's kick and
//! drift. Both hand each chunk of `parallel::CHUNK` particles to a call of
//! their own on the thread team.

use super::forces::{ChunkOut, ContactScratch, ForceInputs, ForceTotals, ParticleScratch, find_contacts, force_chunk, gather_sides};
use super::geometry::Geometry;
use super::integrate::{KickDrift, kick_drift_chunk};
use super::neighbours::ChunkRows;
use super::parallel::{self, SharedMut, for_chunks, for_chunks_two_stage};
use super::rebuild::RebuildCheck;
use super::search::{self, Packed, SearchView};
use super::{Simulation, ThenChunk, Workspace};

/// The particle arrays as the chunk kernels of a parallel phase share them:
/// each call takes the ranges of its own chunk (or the view it may read),
/// under the rule its call site states.
struct SharedParticles {
    pos: [SharedMut; 3],
    vel: [SharedMut; 3],
    force: [SharedMut; 3],
}

impl SharedParticles {
    fn new(p: &mut crate::state::Particles) -> Self {
        SharedParticles {
            pos: [SharedMut::new(&mut p.x), SharedMut::new(&mut p.y), SharedMut::new(&mut p.z)],
            vel: [SharedMut::new(&mut p.vx), SharedMut::new(&mut p.vy), SharedMut::new(&mut p.vz)],
            force: [SharedMut::new(&mut p.fx), SharedMut::new(&mut p.fy), SharedMut::new(&mut p.fz)],
        }
    }

    /// Positions, velocities and forces of `r`, to read.
    ///
    /// # Safety
    /// Nothing may write `r` while the slices are in use.
    unsafe fn view(&self, r: std::ops::Range<usize>) -> [[&[f64]; 3]; 3] {
        // SAFETY: the caller's contract.
        [&self.pos, &self.vel, &self.force].map(|a| a.each_ref().map(|s| unsafe { s.range_ref(r.clone()) }))
    }

    /// Positions of `r`, and its forces and velocities, to write.
    ///
    /// # Safety
    /// No other slice of `r` may be in use meanwhile.
    // `&self` hands out `&mut`: the chunks of a phase are disjoint, which is
    // the contract above, not something the borrow checker can see.
    #[allow(clippy::mut_from_ref)]
    unsafe fn chunk(&self, r: std::ops::Range<usize>) -> ([&mut [f64]; 3], ChunkOut<'_>) {
        // SAFETY: the caller's contract.
        let [[x, y, z], [vx, vy, vz], [fx, fy, fz]] = [&self.pos, &self.vel, &self.force].map(|a| a.each_ref().map(|s| unsafe { s.range(r.clone()) }));
        ([x, y, z], ChunkOut { fx, fy, fz, vx, vy, vz })
    }
}

/// What the force stage of one chunk hands back, reduced in chunk order.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ChunkForces {
    totals: ForceTotals,
    /// When the pass also drifted the chunk into the next step: a bound on
    /// how far its particles have moved since the last build, m (0 otherwise).
    displacement_bound_m: f64,
    /// ... and whether one of them moved past half the skin.
    past_half_skin: bool,
}

impl ChunkForces {
    fn totals(totals: ForceTotals) -> Self {
        ChunkForces { totals, displacement_bound_m: 0.0, past_half_skin: false }
    }
}

/// The first half of a step for one chunk (`pending`: after the last
/// step's second half kick, with the same forces): kick, drift and, for the
/// packed contact search, the packed copy of the new positions. Returns the
/// chunk's largest |v|² after the kick.
fn kick_drift_and_pack(
    [x, y, z]: [&mut [f64]; 3],
    [vx, vy, vz]: [&mut [f64]; 3],
    f: [&[f64]; 3],
    h: f64,
    dt: f64,
    geom: &Geometry,
    pending: bool,
    packed: Option<&mut [Packed]>,
) -> f64 {
    let v2 = kick_drift_chunk(KickDrift { x: &mut *x, y: &mut *y, z: &mut *z, vx, vy, vz }, f, h, dt, geom, pending);
    if let Some(out) = packed {
        search::pack([x, y, z], out);
    }
    v2
}

/// One force pass: what its chunks read, and the two stages each runs.
struct ForcePass<'a> {
    inp: ForceInputs<'a>,
    then: ThenChunk,
    n: usize,
    particles: SharedParticles,
    /// Whether the contact search reads `packed` (and a drift must write it).
    pack: bool,
    packed: SharedMut<Packed>,
    chunks: &'a [ChunkRows],
    first_source: &'a [u32],
    id: &'a [u32],
    rebuild: RebuildCheck<'a>,
}

impl ForcePass<'_> {
    /// Stage 1 of chunk `r`: the contact search of its rows.
    fn search(&self, r: std::ops::Range<usize>, scratch: &mut ContactScratch) {
        let rows = &self.chunks[r.start / parallel::CHUNK];
        let view = r.start..parallel::chunk_range(rows.reach as usize, self.n).end;
        // SAFETY: no force stage writes these chunks until this search is
        // done (each waits for the searches reaching it).
        let [pos, v, f_old] = unsafe { self.particles.view(view.clone()) };
        // SAFETY: as for the positions, which the packed copy mirrors.
        let packed = if self.pack { unsafe { self.packed.range_ref(view) } } else { &[][..] };
        find_contacts(&self.inp, SearchView { pos, packed }, v, f_old, rows, r, scratch)
    }

    /// Stage 2 of chunk `r`: the pair sides of its particles, collected from
    /// the searches that reach it, their total forces, and then what
    /// `self.then` says.
    fn forces<'s>(&self, r: std::ops::Range<usize>, scratch: &mut ParticleScratch, searched: &'s dyn Fn(usize) -> &'s ContactScratch) -> ChunkForces {
        let c = r.start / parallel::CHUNK;
        gather_sides(c, r.clone(), searched, self.chunks, self.first_source[c] as usize, self.id, &mut scratch.sides);
        // SAFETY: each chunk's force stage runs once, after every search
        // that reads the chunk.
        let ([x, y, z], out) = unsafe { self.particles.chunk(r.clone()) };
        let inp = &self.inp;
        match self.then {
            ThenChunk::Nothing => ChunkForces::totals(force_chunk::<false>(inp, [x, y, z], out, scratch)),
            ThenChunk::Kick => ChunkForces::totals(force_chunk::<true>(inp, [x, y, z], out, scratch)),
            ThenChunk::KickAndDriftNext => {
                let ChunkOut { fx, fy, fz, vx, vy, vz } = out;
                let totals = force_chunk::<false>(inp, [x, y, z], ChunkOut { fx, fy, fz, vx, vy, vz }, scratch);
                // SAFETY: as for the positions this drifts.
                let packed = self.pack.then(|| unsafe { self.packed.range(r.clone()) });
                let (h, dt, geom) = (inp.half_dt_over_m, inp.dt_s, inp.geom);
                let v2 = kick_drift_and_pack([&mut *x, &mut *y, &mut *z], [vx, vy, vz], [fx, fy, fz], h, dt, geom, true, packed);
                let (displacement_bound_m, past_half_skin) = self.rebuild.after_drift(r, [x, y, z], v2);
                ChunkForces { totals, displacement_bound_m, past_half_skin }
            }
        }
    }
}

impl Simulation {
    /// The first half of a step on its own (the first step of a batch).
    pub(super) fn kick_drift(&mut self) {
        let p = &mut self.state.particles;
        let n = p.len();
        let h = 0.5 * self.cfg.dt_s / self.cfg.mass_kg;
        let dt = self.cfg.dt_s;
        let geom = &self.geom;
        let shared = SharedParticles::new(p);
        let packed = SharedMut::new(&mut self.ws.packed[..]);
        let pack = self.ws.search_kernel.needs_packed();
        for_chunks(self.ws.team.as_ref(), n, &mut self.ws.speed_partials, |r| {
            // SAFETY: for_chunks hands each call a disjoint range.
            let ([x, y, z], ChunkOut { fx, fy, fz, vx, vy, vz }) = unsafe { shared.chunk(r.clone()) };
            // SAFETY: as above.
            let packed = pack.then(|| unsafe { packed.range(r) });
            kick_drift_and_pack([x, y, z], [vx, vy, vz], [fx, fy, fz], h, dt, geom, false, packed)
        });
        let v2_max = self.ws.speed_partials.iter().fold(0.0f64, |m, &v| if v > m { v } else { m });
        self.widen_displacement_bound(v2_max);
    }

    /// The force pass (phases 4 and 5), and after it in each chunk what
    /// `then` says. `predict` is false only for the very first pass, which
    /// sees the initial velocities as they are.
    pub(super) fn force_pass(&mut self, predict: bool, then: ThenChunk) {
        let Workspace { neighbours, team, contact_search, particle_scratch, stage_done, force_partials, displacement_bound_m, packed, search_kernel, .. } = &mut self.ws;
        let inp = ForceInputs::new(&self.cfg, &self.geom, self.plate, *search_kernel, predict);
        let p = &mut self.state.particles;
        let n = p.len();
        let rebuild = RebuildCheck {
            bound_before_m: *displacement_bound_m,
            half_skin_m: 0.5 * self.cfg.skin_m,
            dt: self.cfg.dt_s,
            geom: &self.geom,
            reference: [&neighbours.ref_x[..], &neighbours.ref_y[..], &neighbours.ref_z[..]],
        };
        let pass = ForcePass {
            then,
            n,
            particles: SharedParticles::new(p),
            pack: inp.contact_search.needs_packed(),
            packed: SharedMut::new(&mut packed[..]),
            chunks: &neighbours.chunks,
            first_source: &neighbours.first_source,
            id: &p.id[..],
            rebuild,
            inp,
        };
        // Two stages per chunk in one parallel phase: the contact search
        // reads the positions, velocities and last forces of the chunk and
        // of later ones up to its reach; the force stage overwrites the
        // chunk's own. So a chunk's force stage waits for the searches of the
        // chunks whose rows reach it (`first_source`..=c), the same ones whose
        // pairs it collects.
        let needs = &neighbours.first_source[..];
        for_chunks_two_stage(
            team.as_ref(),
            n,
            needs,
            stage_done,
            contact_search,
            particle_scratch,
            force_partials,
            |r, scratch| pass.search(r, scratch),
            |r, scratch, searched| pass.forces(r, scratch, searched),
        );
        self.sum_force_totals();
        if then == ThenChunk::KickAndDriftNext {
            self.take_drift_bounds();
        }
    }

    /// The pass's totals, summed in chunk order.
    fn sum_force_totals(&mut self) {
        let mut t = ForceTotals::default();
        for c in &self.ws.force_partials {
            t.add(&c.totals);
        }
        self.totals = t;
    }

    /// After a pass that drifted into the next step: the bound on how far
    /// any particle has moved since the last build, and whether one is known
    /// to have moved past half the skin, for the next neighbour phase.
    fn take_drift_bounds(&mut self) {
        let (mut bound, mut due) = (0.0f64, false);
        for c in &self.ws.force_partials {
            due |= c.past_half_skin;
            let b = c.displacement_bound_m;
            bound = if b > bound || b.is_nan() { b } else { bound };
        }
        self.ws.displacement_bound_m = bound;
        self.ws.rebuild_due = due;
    }
}
