//! The contact search: which entries of a chunk's neighbour rows are closer
//! than one diameter.
//!
//! Three kernels find the same entries in the same order: each computes the
//! same IEEE operations on the same numbers (minimum image as
//! `(d + up) − down`, then `(dx² + dy²) + dz²`), and only the way the
//! coordinates reach the registers differs. Which one is fastest depends on
//! the CPU: AVX2 gathers cost 4–8 cycles for four doubles on recent Intel
//! cores and far more on older ones and on AMD Zen, and a scalar loop is
//! bound by its six loads per entry. So `Kernels::choose` times them on the
//! run's own neighbour list before the first step.

#[cfg(target_arch = "x86_64")]
mod avx2;

#[cfg(target_arch = "x86_64")]
use avx2::{gather_avx2, pack_avx2, packed_avx2};
use std::fmt;

/// One particle's position as one aligned 32-byte vector (x, y, z, 0): the
/// packed kernel loads a particle with one instruction instead of three
/// gathered lanes. The fourth lane is always exactly 0, so its squared
/// difference adds nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Packed(pub [f64; 4]);

/// Packs `pos[a][k]` into `out[k]`.
pub fn pack(pos: [&[f64]; 3], out: &mut [Packed]) {
    let n = out.len();
    assert!(pos.iter().all(|a| a.len() >= n));
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present; every array holds at least n values.
        done = unsafe { pack_avx2(pos, out) };
    }
    let [x, y, z] = pos;
    for k in done..n {
        out[k] = Packed([x[k], y[k], z[k], 0.0]);
    }
}

/// A contact-search kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ContactSearch {
    /// One entry at a time, from the x, y and z arrays.
    Scalar,
    /// Four entries at a time, their coordinates gathered from the x, y
    /// and z arrays (AVX2 `vgatherdpd`).
    GatherAvx2,
    /// Four entries at a time, each particle loaded as one vector from a
    /// packed (x, y, z, 0) copy of the positions, which the drift keeps
    /// up to date (AVX2).
    PackedAvx2,
}

impl ContactSearch {
    pub const ALL: [ContactSearch; 3] = [ContactSearch::PackedAvx2, ContactSearch::GatherAvx2, ContactSearch::Scalar];

    pub fn name(self) -> &'static str {
        match self {
            ContactSearch::Scalar => "scalar",
            ContactSearch::GatherAvx2 => "gather-avx2",
            ContactSearch::PackedAvx2 => "packed-avx2",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Whether this CPU runs it.
    pub fn available(self) -> bool {
        match self {
            ContactSearch::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            ContactSearch::GatherAvx2 | ContactSearch::PackedAvx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Whether it reads the packed positions.
    pub fn needs_packed(self) -> bool {
        self == ContactSearch::PackedAvx2
    }
}

impl fmt::Display for ContactSearch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The positions a search reads, from the chunk's first slot to its reach:
/// the x, y, z arrays and, for the packed kernel, their packed copy (empty
/// otherwise).
#[derive(Clone, Copy)]
pub struct SearchView<'a> {
    pub pos: [&'a [f64]; 3],
    pub packed: &'a [Packed],
}

/// Writes the indices of the entries (owner `owner[e]`, partner
/// `idx[e] - base`, both indices into the view) closer than √d2 into
/// `found`, in order, and returns how many.
/// `images` holds (wrap length, half length) per axis (`Geometry::axis_image`).
///
/// # Panics
/// If `kernel` is not available on this CPU, or needs packed positions the
/// view lacks.
#[allow(clippy::too_many_arguments)]
pub fn entries_in_contact(
    kernel: ContactSearch,
    view: SearchView,
    owner: &[u16],
    idx: &[u32],
    base: usize,
    images: [(f64, f64); 3],
    d2: f64,
    found: &mut [u32],
) -> usize {
    let pos = view.pos;
    let n_view = pos[0].len();
    assert!(pos.iter().all(|a| a.len() == n_view) && owner.len() == idx.len() && found.len() >= idx.len());
    assert!(base <= i32::MAX as usize && n_view <= i32::MAX as usize);
    // Owners and partners index the arrays by construction (find_contacts
    // checks the partners, owners are below CHUNK), so the loops use
    // unchecked loads; debug builds check it here.
    debug_assert!(idx.iter().all(|&j| (j as usize) >= base && (j as usize) - base < n_view) && owner.iter().all(|&k| (k as usize) < n_view));
    assert!(kernel.available(), "the {kernel} contact search needs a CPU feature this one lacks");
    match kernel {
        // SAFETY: indices are in bounds (see above).
        ContactSearch::Scalar => unsafe { scalar(pos, owner, idx, base, images, d2, found, 0, 0) },
        #[cfg(target_arch = "x86_64")]
        ContactSearch::GatherAvx2 => {
            // Non-periodic axes (wrap length 0) skip the minimum image, which
            // would add and subtract zeros there: the same squared distances.
            let run = match images.map(|(l, _)| l > 0.0) {
                [false, false, false] => gather_avx2::<false, false, false>,
                [false, false, true] => gather_avx2::<false, false, true>,
                [false, true, false] => gather_avx2::<false, true, false>,
                [false, true, true] => gather_avx2::<false, true, true>,
                [true, false, false] => gather_avx2::<true, false, false>,
                [true, false, true] => gather_avx2::<true, false, true>,
                [true, true, false] => gather_avx2::<true, true, false>,
                [true, true, true] => gather_avx2::<true, true, true>,
            };
            // SAFETY: AVX2 is present (asserted above); indices are in bounds.
            unsafe { run(pos, owner, idx, base, images, d2, found) }
        }
        #[cfg(target_arch = "x86_64")]
        ContactSearch::PackedAvx2 => {
            assert_eq!(view.packed.len(), n_view, "the packed contact search without packed positions");
            let run = match images.map(|(l, _)| l > 0.0) {
                [false, false, false] => packed_avx2::<false, false, false>,
                [false, false, true] => packed_avx2::<false, false, true>,
                [false, true, false] => packed_avx2::<false, true, false>,
                [false, true, true] => packed_avx2::<false, true, true>,
                [true, false, false] => packed_avx2::<true, false, false>,
                [true, false, true] => packed_avx2::<true, false, true>,
                [true, true, false] => packed_avx2::<true, true, false>,
                [true, true, true] => packed_avx2::<true, true, true>,
            };
            // SAFETY: AVX2 is present (asserted above); indices are in bounds.
            unsafe { run(view.packed, owner, idx, base, images, d2, found) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("only the scalar kernel is available"),
    }
}

#[inline(always)]
fn image(dd: f64, l: f64, h: f64) -> f64 {
    dd + if dd < -h { l } else { 0.0 } - if dd > h { l } else { 0.0 }
}

/// The scalar loop, from entry `first` on with `n_found` already found,
/// over the coordinates `at(axis, particle)` (the x, y, z arrays, or the
/// packed copy in the packed kernel's tail).
///
/// # Safety
/// `at(a, k)` must be valid for every `owner[e]` and every `idx[e] - base`
/// (with idx[e] >= base), and `found` at least as long as `idx`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn scalar_loop(
    at: impl Fn(usize, usize) -> f64,
    owner: &[u16],
    idx: &[u32],
    base: usize,
    [(lx, hx), (ly, hy), (lz, hz)]: [(f64, f64); 3],
    d2: f64,
    found: &mut [u32],
    first: usize,
    mut n_found: usize,
) -> usize {
    for e in first..idx.len() {
        let i = owner[e] as usize;
        let j = idx[e] as usize - base;
        let dx = image(at(0, i) - at(0, j), lx, hx);
        let dy = image(at(1, i) - at(1, j), ly, hy);
        let dz = image(at(2, i) - at(2, j), lz, hz);
        // SAFETY: n_found <= e < found.len() (the caller's contract).
        unsafe { *found.get_unchecked_mut(n_found) = e as u32 };
        n_found += (dx * dx + dy * dy + dz * dz < d2) as usize;
    }
    n_found
}

/// `scalar_loop` over the x, y, z arrays.
///
/// # Safety
/// Every `owner[e]` and `idx[e] - base` (with idx[e] >= base) must be < the
/// arrays' length, and `found` at least as long as `idx`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) unsafe fn scalar(
    pos: [&[f64]; 3],
    owner: &[u16],
    idx: &[u32],
    base: usize,
    images: [(f64, f64); 3],
    d2: f64,
    found: &mut [u32],
    first: usize,
    n_found: usize,
) -> usize {
    // SAFETY: the caller's contract covers every index `at` is given.
    unsafe { scalar_loop(|a, k| *pos[a].get_unchecked(k), owner, idx, base, images, d2, found, first, n_found) }
}

/// `scalar_loop` over packed positions (the packed kernel's tail).
///
/// # Safety
/// As `scalar`, with `p` for the arrays.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) unsafe fn scalar_packed(
    p: &[Packed],
    owner: &[u16],
    idx: &[u32],
    base: usize,
    images: [(f64, f64); 3],
    d2: f64,
    found: &mut [u32],
    first: usize,
    n_found: usize,
) -> usize {
    // SAFETY: the caller's contract covers every index `at` is given.
    unsafe { scalar_loop(|a, k| p.get_unchecked(k).0[a], owner, idx, base, images, d2, found, first, n_found) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::parallel::CHUNK;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random positions in a 4 x 4 x 4 box, some right at the contact
    /// distance and across the periodic edges, and random entries.
    fn random_case(seed: u64, n: usize, entries: usize) -> ([Vec<f64>; 3], Vec<u16>, Vec<u32>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pos: [Vec<f64>; 3] = [0, 1, 2].map(|_| (0..n).map(|_| rng.random::<f64>() * 4.0).collect());
        // Pairs exactly at, and one ulp either side of, the contact distance
        // 1 along each axis, and a pair at −0 and +0 apart.
        for (k, a) in (0..n / 2 - 8).step_by(7).zip((0..3).cycle()).take(30) {
            let ulp = [0i64, 1, -1][k % 3];
            pos[a][k + 1] = f64::from_bits((pos[a][k] + 1.0).to_bits().wrapping_add(ulp as u64));
            for b in (0..3).filter(|&b| b != a) {
                pos[b][k + 1] = pos[b][k];
            }
        }
        pos[0][n - 1] = -0.0;
        pos[0][n - 2] = 0.0;
        let mut owner: Vec<u16> = (0..entries).map(|_| rng.random_range(0..n.min(CHUNK)) as u16).collect();
        owner.sort_unstable();
        let mut idx: Vec<u32> = (0..entries).map(|_| rng.random_range(0..n) as u32).collect();
        // The prepared pairs as entries (the kernels need no order).
        for k in (0..n / 2 - 8).step_by(7).take(30).chain([n - 2]) {
            owner.push(k as u16);
            idx.push((k + 1) as u32);
        }
        (pos, owner, idx)
    }

    #[test]
    fn every_kernel_finds_what_the_scalar_loop_finds() {
        // Every combination of periodic axes: each vector kernel has its own
        // loop for each.
        for mask in 0..8u64 {
            let images = [0, 1, 2].map(|a| if mask >> a & 1 == 1 { (4.0, 2.0) } else { (0.0, f64::INFINITY) });
            let seed = mask + 1;
            let (pos, owner, idx) = random_case(seed, 600, 4003);
            let p = [&pos[0][..], &pos[1][..], &pos[2][..]];
            let mut packed = vec![Packed::default(); pos[0].len()];
            pack(p, &mut packed);
            let view = SearchView { pos: p, packed: &packed };
            // Contact distance 1: a good share of random pairs are in contact.
            let mut reference = vec![0u32; idx.len()];
            // SAFETY: random_case draws every owner and index below the
            // arrays' length, and `reference` is as long as `idx`.
            let n_ref = unsafe { scalar(p, &owner, &idx, 0, images, 1.0, &mut reference, 0, 0) };
            assert!(n_ref > 20 && n_ref < idx.len() - 20, "case {seed}: {n_ref} contacts is no test");
            let mut tested = 0;
            for kernel in ContactSearch::ALL.into_iter().filter(|k| k.available()) {
                let mut found = vec![0u32; idx.len()];
                let n_found = entries_in_contact(kernel, view, &owner, &idx, 0, images, 1.0, &mut found);
                assert_eq!(&found[..n_found], &reference[..n_ref], "case {seed}, {kernel}");
                // From a later base (a chunk's view starts at its first slot).
                let shifted: Vec<u32> = idx.iter().map(|&j| j + 5).collect();
                let n_shifted = entries_in_contact(kernel, view, &owner, &shifted, 5, images, 1.0, &mut found);
                assert_eq!(&found[..n_shifted], &reference[..n_ref], "case {seed}, {kernel}, base 5");
                tested += 1;
            }
            assert!(tested >= 1);
        }
    }

    #[test]
    fn packing_copies_every_coordinate_and_zeros_the_fourth_lane() {
        for n in [0usize, 1, 3, 4, 5, 17] {
            let pos: [Vec<f64>; 3] = [0, 1, 2].map(|a| (0..n).map(|k| (10 * k + a) as f64 + 0.25).collect());
            let mut out = vec![Packed([f64::NAN; 4]); n];
            pack([&pos[0], &pos[1], &pos[2]], &mut out);
            for (k, p) in out.iter().enumerate() {
                assert_eq!(p.0.map(f64::to_bits), [pos[0][k], pos[1][k], pos[2][k], 0.0].map(f64::to_bits), "n {n}, particle {k}");
            }
        }
    }

    #[test]
    fn kernel_names_round_trip() {
        for k in ContactSearch::ALL {
            assert_eq!(ContactSearch::from_name(k.name()), Some(k));
        }
        assert_eq!(ContactSearch::from_name("avx512"), None);
    }
}
