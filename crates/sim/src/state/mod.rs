//! Particle state as struct-of-arrays, and the seeded initial placement
//! (`placement.rs`: `SimState::initial`). Everything needed to continue a
//! run bit-identically lives here; scratch (neighbour lists, buffers) lives
//! in `step::Workspace`.

mod placement;

use serde::{Deserialize, Serialize};

/// A per-particle array of f64 that starts at a chosen offset within a
/// 4 KiB page (`slot` × 256 bytes).
///
/// Why: arrays over glibc's mmap threshold (128 KiB, 16 384 particles) are
/// mapped one by one and typically start 16 bytes into a page, so `x[k]`,
/// `vx[k]`, `fx[k]`... agree in their low 12 address bits, and in the
/// streaming loops a load then waits for an unrelated store to the same
/// 4 KiB offset (4K aliasing). Staggered starts avoid that: measured on the
/// long cell, they are worth 12% of the step's speed on one thread and 20% on
/// two. The buffer is one page longer than the data. Re-sorting swaps whole columns
/// with the step's scratch column, so the slots move round the arrays; they
/// stay distinct, which is what matters.
pub struct Column {
    /// `PAD` elements longer than the data, which starts at `start`.
    buf: Vec<f64>,
    start: usize,
}

impl Column {
    const PAGE: usize = 4096;
    const PAD: usize = Self::PAGE / std::mem::size_of::<f64>();
    /// Distinct offsets: 16 steps of 256 bytes.
    pub const SLOTS: usize = 16;
    /// The slot of the step's scratch column (the particle arrays take 0-8
    /// in `Particles` field order; re-sorting swaps it round them).
    pub const SCRATCH_SLOT: usize = 9;
    /// The slots of the neighbour list's reference positions.
    pub const REFERENCE_SLOTS: [usize; 3] = [10, 11, 12];

    pub fn zeros(len: usize, slot: usize) -> Column {
        debug_assert!(slot < Self::SLOTS);
        let buf = vec![0.0f64; len + Self::PAD];
        let target = (slot % Self::SLOTS) * (Self::PAGE / Self::SLOTS);
        // The allocation is 8-byte aligned, so the distance is whole elements.
        let start = (target + Self::PAGE - buf.as_ptr() as usize % Self::PAGE) % Self::PAGE / std::mem::size_of::<f64>();
        debug_assert_eq!((buf.as_ptr() as usize + 8 * start) % Self::PAGE, target);
        Column { buf, start }
    }

    /// The slot, read off where the data starts.
    fn slot(&self) -> usize {
        self.as_ptr() as usize % Self::PAGE / (Self::PAGE / Self::SLOTS)
    }

    pub fn from_slice(v: &[f64], slot: usize) -> Column {
        let mut c = Column::zeros(v.len(), slot);
        c.copy_from_slice(v);
        c
    }
}

impl std::ops::Deref for Column {
    type Target = [f64];
    #[inline(always)]
    fn deref(&self) -> &[f64] {
        &self.buf[self.start..self.start + self.buf.len() - Self::PAD]
    }
}

impl std::ops::DerefMut for Column {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [f64] {
        let end = self.start + self.buf.len() - Self::PAD;
        &mut self.buf[self.start..end]
    }
}

impl<'a> IntoIterator for &'a Column {
    type Item = &'a f64;
    type IntoIter = std::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl Clone for Column {
    fn clone(&self) -> Column {
        Column::from_slice(self, self.slot())
    }
}

impl Default for Column {
    fn default() -> Column {
        Column::zeros(0, 0)
    }
}

impl PartialEq for Column {
    fn eq(&self, other: &Column) -> bool {
        self[..] == other[..]
    }
}

impl std::fmt::Debug for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self[..].fmt(f)
    }
}

/// The same as a `Vec<f64>` in every serde format.
impl Serialize for Column {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        self[..].serialize(serializer)
    }
}

/// Positions (m), velocities (m/s) and the forces of the last force pass (N),
/// stored in cell order for locality; `id[k]` is the stable particle index
/// (the one logs use) of storage slot k.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "StoredParticles")]
pub struct Particles {
    #[serde(default)]
    pub id: Vec<u32>,
    pub x: Column,
    pub y: Column,
    pub z: Column,
    pub vx: Column,
    pub vy: Column,
    pub vz: Column,
    pub fx: Column,
    pub fy: Column,
    pub fz: Column,
}

/// `Particles` as serialised (checkpoints): plain arrays.
#[derive(Deserialize)]
struct StoredParticles {
    #[serde(default)]
    id: Vec<u32>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    vz: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
}

impl From<StoredParticles> for Particles {
    fn from(s: StoredParticles) -> Particles {
        // The slots of `Particles::with_len`: the field order.
        let arrays = [&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz];
        let [x, y, z, vx, vy, vz, fx, fy, fz] = std::array::from_fn(|slot| Column::from_slice(arrays[slot], slot));
        Particles { id: s.id, x, y, z, vx, vy, vz, fx, fy, fz }
    }
}

impl Particles {
    pub fn with_len(n: usize) -> Self {
        // Slots 0-8 in field order (`Column::SCRATCH_SLOT` and
        // `REFERENCE_SLOTS` are the others).
        let [x, y, z, vx, vy, vz, fx, fy, fz] = std::array::from_fn(|slot| Column::zeros(n, slot));
        Particles { id: (0..n as u32).collect(), x, y, z, vx, vy, vz, fx, fy, fz }
    }

    /// A copy with slot k holding particle k.
    pub fn in_id_order(&self) -> Particles {
        let mut out = Particles::with_len(self.len());
        for (k, &id) in self.id.iter().enumerate() {
            let i = id as usize;
            out.x[i] = self.x[k];
            out.y[i] = self.y[k];
            out.z[i] = self.z[k];
            out.vx[i] = self.vx[k];
            out.vy[i] = self.vy[k];
            out.vz[i] = self.vz[k];
            out.fx[i] = self.fx[k];
            out.fy[i] = self.fy[k];
            out.fz[i] = self.fz[k];
        }
        out
    }

    /// Every per-particle f64 array (all but `id`), in slot order.
    pub fn f64_arrays(&self) -> [&Column; 9] {
        [&self.x, &self.y, &self.z, &self.vx, &self.vy, &self.vz, &self.fx, &self.fy, &self.fz]
    }

    /// Every per-particle f64 array (all but `id`), for code that reorders
    /// the storage: a new per-particle array must be listed here.
    pub fn f64_arrays_mut(&mut self) -> [&mut Column; 9] {
        [&mut self.x, &mut self.y, &mut self.z, &mut self.vx, &mut self.vy, &mut self.vz, &mut self.fx, &mut self.fy, &mut self.fz]
    }
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Whether every position and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.f64_arrays()[..6].iter().all(|c| c.iter().all(|v| v.is_finite()))
    }
}

/// The whole dynamical state of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimState {
    pub particles: Particles,
    pub step: u64,
    /// Energy put in by the plates since t = 0, J.
    pub injected_j: f64,
    /// Energy dissipated in contacts since t = 0, J.
    pub dissipated_j: f64,
    pub neighbour_rebuilds: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_start_at_their_slots_offset_in_a_page() {
        // 30 000 particles: over glibc's mmap threshold, where plain Vecs all
        // start at the same page offset.
        for n in [0usize, 1, 1002, 30_000] {
            let p = Particles::with_len(n);
            let offsets: Vec<usize> = p.f64_arrays().iter().map(|c| c.as_ptr() as usize % 4096).collect();
            assert_eq!(offsets, (0..9).map(|slot| slot * 256).collect::<Vec<_>>(), "n = {n}");
            assert!(p.f64_arrays().iter().all(|c| c.len() == n && c.iter().all(|&v| v == 0.0)));
        }
        let c = Column::from_slice(&[1.0, 2.0, 3.0], 5);
        assert_eq!((&c[..], c.as_ptr() as usize % 4096), (&[1.0, 2.0, 3.0][..], 5 * 256));
        assert_eq!(c.clone().as_ptr() as usize % 4096, 5 * 256, "a clone keeps the slot");
    }

    #[test]
    fn particles_serialise_as_plain_arrays_and_come_back_staggered() {
        let mut p = Particles::with_len(3);
        p.x.copy_from_slice(&[0.5, 1.5, 2.5]);
        p.fz[2] = -9.81;
        let json = serde_json::to_string(&p).unwrap();
        assert!(json.contains("\"x\":[0.5,1.5,2.5]"), "{json}");
        let back: Particles = serde_json::from_str(&json).unwrap();
        assert_eq!(back, p);
        assert_eq!(back.fz.as_ptr() as usize % 4096, 8 * 256);
    }
}
