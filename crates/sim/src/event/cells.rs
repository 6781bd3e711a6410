//! The cell grid of the event engine: cells at least one diameter wide, so
//! that a sphere can only touch spheres of its own and the 26 adjacent
//! cells. Along z with plates the grid spans the plates' whole travel.
//! Membership is a fixed-stride slot array (one block of `stride` ids per
//! cell, with a count), changed at cell-crossing events: a prediction
//! scans 27 cells, and a list per cell would cost a pointer chase each.

use crate::config::{Boundary, RunConfig};

#[derive(Debug, Clone)]
pub struct Cells {
    pub n: [usize; 3],
    pub lo: [f64; 3],
    pub width: [f64; 3],
    pub periodic: [bool; 3],
    /// Ids of cell c in `slots[c * stride..][..len[c]]`.
    slots: Vec<u32>,
    len: Vec<u32>,
    stride: usize,
}

/// Slots per cell to begin with; doubled (all cells at once) whenever one
/// fills, which a grid of cells about one diameter wide rarely needs.
const FIRST_STRIDE: usize = 4;

impl Cells {
    pub fn new(cfg: &RunConfig) -> Self {
        let amplitude = cfg.drive.map_or(0.0, |d| d.amplitude_m);
        // Cells one diameter wide (measured: cells of one sphere each,
        // wider in a dilute gas, save crossings but cost more in pair
        // predictions than they save, at φ̄ 0.08 and 0.2 alike).
        let target = cfg.diameter_m;
        let mut n = [1; 3];
        let mut lo = [0.0; 3];
        let mut width = [0.0; 3];
        for a in 0..3 {
            let (l0, len) = if a == 2 && cfg.boundaries[2] == Boundary::Plates {
                (-amplitude, cfg.box_m[2] + 2.0 * amplitude)
            } else {
                (0.0, cfg.box_m[a])
            };
            n[a] = ((len / target).floor() as usize).max(1);
            lo[a] = l0;
            width[a] = len / n[a] as f64;
        }
        let periodic = cfg.boundaries.map(|b| b == Boundary::Periodic);
        let count = n[0] * n[1] * n[2];
        Cells { n, lo, width, periodic, slots: vec![0; count * FIRST_STRIDE], len: vec![0; count], stride: FIRST_STRIDE }
    }

    /// Number of cells.
    pub fn count(&self) -> usize {
        self.len.len()
    }

    /// The ids in cell `c`.
    #[inline]
    pub(crate) fn members(&self, c: usize) -> &[u32] {
        &self.slots[c * self.stride..c * self.stride + self.len[c] as usize]
    }

    /// Every cell's ids, in order (for a snapshot).
    pub fn lists(&self) -> Vec<Vec<u32>> {
        (0..self.count()).map(|c| self.members(c).to_vec()).collect()
    }

    /// Replaces every cell's ids (from a snapshot), in the given order.
    pub(crate) fn set_lists(&mut self, lists: &[Vec<u32>]) {
        self.len.iter_mut().for_each(|l| *l = 0);
        for (c, l) in lists.iter().enumerate() {
            for &i in l {
                self.insert(c, i);
            }
        }
    }

    /// Bytes held by the slots and counts.
    pub fn bytes(&self) -> usize {
        self.slots.capacity() * 4 + self.len.capacity() * 4
    }

    fn grow(&mut self) {
        let stride = 2 * self.stride;
        let mut slots = vec![0; self.count() * stride];
        for c in 0..self.count() {
            slots[c * stride..][..self.len[c] as usize].copy_from_slice(self.members(c));
        }
        (self.slots, self.stride) = (slots, stride);
    }

    pub fn linear(&self, c: [usize; 3]) -> usize {
        (c[0] * self.n[1] + c[1]) * self.n[2] + c[2]
    }

    /// The cell of a position (clamped into the grid).
    pub(crate) fn cell_of(&self, r: [f64; 3]) -> [usize; 3] {
        std::array::from_fn(|a| {
            let k = ((r[a] - self.lo[a]) / self.width[a]).floor();
            (k.max(0.0) as usize).min(self.n[a] - 1)
        })
    }

    /// Lower and upper bound of cell `c` along `a`; infinite past the grid's
    /// ends on a non-periodic axis (a sphere never leaves it there).
    pub fn bounds(&self, c: [usize; 3], a: usize) -> (f64, f64) {
        let lo = self.lo[a] + c[a] as f64 * self.width[a];
        let hi = lo + self.width[a];
        if self.periodic[a] {
            (lo, hi)
        } else {
            (if c[a] == 0 { f64::NEG_INFINITY } else { lo }, if c[a] + 1 == self.n[a] { f64::INFINITY } else { hi })
        }
    }

    /// The neighbour of `c` at offset `o` (−1, 0, 1 per axis), or None past
    /// a non-periodic end.
    pub fn offset(&self, c: [usize; 3], o: [i32; 3]) -> Option<[usize; 3]> {
        let mut out = [0; 3];
        for a in 0..3 {
            let k = c[a] as i64 + o[a] as i64;
            let n = self.n[a] as i64;
            out[a] = if self.periodic[a] {
                k.rem_euclid(n) as usize
            } else if (0..n).contains(&k) {
                k as usize
            } else {
                return None;
            };
        }
        Some(out)
    }

    /// Distinct neighbour coordinates of `k` along axis `a` (−1, 0, +1;
    /// fewer past a wall, or where a short periodic axis wraps onto itself).
    fn along(&self, a: usize, k: usize) -> ([usize; 3], usize) {
        let mut out = [0; 3];
        let mut len = 0;
        for o in -1..=1i64 {
            let x = k as i64 + o;
            let n = self.n[a] as i64;
            let v = if self.periodic[a] {
                x.rem_euclid(n)
            } else if (0..n).contains(&x) {
                x
            } else {
                continue;
            } as usize;
            if !out[..len].contains(&v) {
                out[len] = v;
                len += 1;
            }
        }
        (out, len)
    }

    /// Distinct cells of the 3×3×3 block around `c`, in a fixed order.
    pub fn block(&self, c: [usize; 3], out: &mut Vec<usize>) {
        out.clear();
        let axes: [([usize; 3], usize); 3] = std::array::from_fn(|a| self.along(a, c[a]));
        for &x in &axes[0].0[..axes[0].1] {
            for &y in &axes[1].0[..axes[1].1] {
                for &z in &axes[2].0[..axes[2].1] {
                    out.push(self.linear([x, y, z]));
                }
            }
        }
    }

    /// The cells that became adjacent when a sphere moved from `from` into
    /// `c` along axis `a` in direction `dir` (±1): the far layer of `c`'s
    /// block. On a periodic axis of fewer than 4 cells that layer was
    /// adjacent already, so there is none.
    pub(crate) fn new_layer(&self, c: [usize; 3], a: usize, dir: i32, out: &mut Vec<usize>) {
        out.clear();
        let n = self.n[a] as i64;
        let far = c[a] as i64 + dir as i64;
        let far = if self.periodic[a] {
            if n < 4 {
                return;
            }
            far.rem_euclid(n)
        } else if (0..n).contains(&far) {
            far
        } else {
            return;
        } as usize;
        let mut axes: [([usize; 3], usize); 3] = std::array::from_fn(|b| self.along(b, c[b]));
        axes[a] = ([far, 0, 0], 1);
        for &x in &axes[0].0[..axes[0].1] {
            for &y in &axes[1].0[..axes[1].1] {
                for &z in &axes[2].0[..axes[2].1] {
                    out.push(self.linear([x, y, z]));
                }
            }
        }
    }

    pub fn insert(&mut self, cell: usize, i: u32) {
        if self.len[cell] as usize == self.stride {
            self.grow();
        }
        self.slots[cell * self.stride + self.len[cell] as usize] = i;
        self.len[cell] += 1;
    }

    pub fn remove(&mut self, cell: usize, i: u32) {
        let (base, len) = (cell * self.stride, self.len[cell] as usize);
        if let Some(k) = self.slots[base..base + len].iter().position(|&x| x == i) {
            // Order within a cell matters only for the order of
            // predictions, which the queue's total order makes irrelevant.
            self.slots[base + k] = self.slots[base + len - 1];
            self.len[cell] -= 1;
        }
    }
}
