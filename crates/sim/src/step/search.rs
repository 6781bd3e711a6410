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

/// Four particles at a time: three loads, a 4 x 4 transpose with the zero
/// row, four aligned stores (a scalar loop makes eight memory operations
/// per particle). Returns how many particles it packed.
///
/// # Safety
/// AVX2 must be available; every array must hold at least `out.len()` values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pack_avx2([x, y, z]: [&[f64]; 3], out: &mut [Packed]) -> usize {
    use std::arch::x86_64::*;
    let full = out.len() - out.len() % 4;
    let zero = _mm256_setzero_pd();
    let o = out.as_mut_ptr() as *mut f64;
    for k in (0..full).step_by(4) {
        // SAFETY: k + 4 <= full <= every array's length; `Packed` is 32-byte aligned.
        unsafe {
            let (vx, vy, vz) = (_mm256_loadu_pd(x.as_ptr().add(k)), _mm256_loadu_pd(y.as_ptr().add(k)), _mm256_loadu_pd(z.as_ptr().add(k)));
            let xy_even = _mm256_unpacklo_pd(vx, vy); // x0 y0 x2 y2
            let xy_odd = _mm256_unpackhi_pd(vx, vy); // x1 y1 x3 y3
            let z_even = _mm256_unpacklo_pd(vz, zero); // z0 0 z2 0
            let z_odd = _mm256_unpackhi_pd(vz, zero); // z1 0 z3 0
            _mm256_store_pd(o.add(4 * k), _mm256_permute2f128_pd::<0x20>(xy_even, z_even));
            _mm256_store_pd(o.add(4 * k + 4), _mm256_permute2f128_pd::<0x20>(xy_odd, z_odd));
            _mm256_store_pd(o.add(4 * k + 8), _mm256_permute2f128_pd::<0x31>(xy_even, z_even));
            _mm256_store_pd(o.add(4 * k + 12), _mm256_permute2f128_pd::<0x31>(xy_odd, z_odd));
        }
    }
    full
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
unsafe fn scalar(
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
unsafe fn scalar_packed(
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

/// Per axis, the wrap length and ± half of it on four lanes.
#[cfg(target_arch = "x86_64")]
struct VectorImage {
    wrap: [std::arch::x86_64::__m256d; 3],
    half: [std::arch::x86_64::__m256d; 3],
    neg_half: [std::arch::x86_64::__m256d; 3],
}

#[cfg(target_arch = "x86_64")]
impl VectorImage {
    #[target_feature(enable = "avx2")]
    fn new(images: [(f64, f64); 3]) -> Self {
        use std::arch::x86_64::*;
        VectorImage {
            wrap: images.map(|(l, _)| _mm256_set1_pd(l)),
            half: images.map(|(_, h)| _mm256_set1_pd(h)),
            neg_half: images.map(|(_, h)| _mm256_set1_pd(-h)),
        }
    }
}

/// Four entries' (dx² + dy²) + dz² from their coordinate differences, one
/// vector per axis, with the minimum image d + (d < −h ? l : 0) − (d > h ?
/// l : 0) on the periodic axes (`WX`, `WY`, `WZ`): the scalar loop's
/// operations in its order (0 + dx² is exact).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn squared_distance<const WX: bool, const WY: bool, const WZ: bool>(
    axes: [std::arch::x86_64::__m256d; 3],
    image: &VectorImage,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let mut r2 = _mm256_setzero_pd();
    for (a, mut d) in axes.into_iter().enumerate() {
        if [WX, WY, WZ][a] {
            let up = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d, image.neg_half[a]), image.wrap[a]);
            let down = _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(d, image.half[a]), image.wrap[a]);
            d = _mm256_sub_pd(_mm256_add_pd(d, up), down);
        }
        let sq = _mm256_mul_pd(d, d);
        r2 = if a == 0 { sq } else { _mm256_add_pd(r2, sq) };
    }
    r2
}

/// Appends entry e + k to `found` for every set bit k of `mask`, in order.
///
/// # Safety
/// `found` must have room: `*n_found + mask.count_ones() <= found.len()`.
#[inline(always)]
unsafe fn push_found(mut mask: u32, e: usize, found: &mut [u32], n_found: &mut usize) {
    while mask != 0 {
        // SAFETY: the caller's contract.
        unsafe { *found.get_unchecked_mut(*n_found) = (e + mask.trailing_zeros() as usize) as u32 };
        *n_found += 1;
        mask &= mask - 1;
    }
}

/// Four entries at a time with AVX2 gathers: the same IEEE operations in
/// the same order as the scalar loop, so the same entries are found.
/// `WX`, `WY`, `WZ`: whether an axis is periodic (otherwise its minimum
/// image, d + 0 − 0, is left out).
///
/// # Safety
/// AVX2 must be available; otherwise as `scalar`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn gather_avx2<const WX: bool, const WY: bool, const WZ: bool>(
    pos: [&[f64]; 3],
    owner: &[u16],
    idx: &[u32],
    base: usize,
    images: [(f64, f64); 3],
    d2: f64,
    found: &mut [u32],
) -> usize {
    use std::arch::x86_64::*;
    let n = idx.len();
    let mut n_found = 0usize;
    let full = n - n % 4;
    let base_v = _mm_set1_epi32(base as i32);
    let image = VectorImage::new(images);
    let d2_v = _mm256_set1_pd(d2);
    let mut e = 0;
    while e < full {
        // SAFETY: e + 4 <= n; gathered indices are in bounds (the contract).
        unsafe {
            let i = _mm_cvtepu16_epi32(_mm_loadl_epi64(owner.as_ptr().add(e) as *const __m128i));
            let j = _mm_sub_epi32(_mm_loadu_si128(idx.as_ptr().add(e) as *const __m128i), base_v);
            let axes = pos.map(|a| {
                let p = a.as_ptr();
                _mm256_sub_pd(_mm256_i32gather_pd::<8>(p, i), _mm256_i32gather_pd::<8>(p, j))
            });
            let r2 = squared_distance::<WX, WY, WZ>(axes, &image);
            push_found(_mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, d2_v)) as u32, e, found, &mut n_found);
        }
        e += 4;
    }
    // SAFETY: the caller's contract.
    unsafe { scalar(pos, owner, idx, base, images, d2, found, full, n_found) }
}

/// Four entries at a time from packed positions: one aligned load per
/// particle, the four differences (dx, dy, dz, 0) transposed into one
/// vector per axis (six shuffles), then the gather kernel's arithmetic:
/// the minimum image on the periodic axes only (`WX`, `WY`, `WZ`) and
/// (dx² + dy²) + dz², the scalar loop's operations.
///
/// # Safety
/// AVX2 must be available; otherwise as `scalar`, with `p` for the arrays.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn packed_avx2<const WX: bool, const WY: bool, const WZ: bool>(
    p: &[Packed],
    owner: &[u16],
    idx: &[u32],
    base: usize,
    images: [(f64, f64); 3],
    d2: f64,
    found: &mut [u32],
) -> usize {
    use std::arch::x86_64::*;
    let n = idx.len();
    let mut n_found = 0usize;
    let full = n - n % 4;
    let image = VectorImage::new(images);
    let d2_v = _mm256_set1_pd(d2);
    let ptr = p.as_ptr() as *const f64;
    // SAFETY (of the closure's body): i and j index `p` (the contract);
    // `Packed` is 32-byte aligned.
    let diff = |i: u16, j: u32| unsafe {
        _mm256_sub_pd(_mm256_load_pd(ptr.add(4 * i as usize)), _mm256_load_pd(ptr.add(4 * (j as usize - base))))
    };
    let mut e = 0;
    while e < full {
        // SAFETY: e + 4 <= n = idx.len() = owner.len(); the entries' indices
        // are in bounds (the contract); n_found <= e < found.len().
        unsafe {
            let o = owner.get_unchecked(e..e + 4);
            let j = idx.get_unchecked(e..e + 4);
            let (s0, s1, s2, s3) = (diff(o[0], j[0]), diff(o[1], j[1]), diff(o[2], j[2]), diff(o[3], j[3]));
            let xz01 = _mm256_unpacklo_pd(s0, s1); // dx0 dx1 dz0 dz1
            let y01 = _mm256_unpackhi_pd(s0, s1); // dy0 dy1 0 0
            let xz23 = _mm256_unpacklo_pd(s2, s3);
            let y23 = _mm256_unpackhi_pd(s2, s3);
            let axes = [
                _mm256_permute2f128_pd::<0x20>(xz01, xz23),
                _mm256_permute2f128_pd::<0x20>(y01, y23),
                _mm256_permute2f128_pd::<0x31>(xz01, xz23),
            ];
            let r2 = squared_distance::<WX, WY, WZ>(axes, &image);
            push_found(_mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, d2_v)) as u32, e, found, &mut n_found);
        }
        e += 4;
    }
    // SAFETY: the caller's contract.
    unsafe { scalar_packed(p, owner, idx, base, images, d2, found, full, n_found) }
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
