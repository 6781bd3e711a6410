//! The AVX2 kernels of the contact search (x86_64 only): the packing of
//! positions, and the gather and packed searches, four entries per
//! iteration with the scalar loop's operations in the scalar loop's order.

use super::{Packed, scalar, scalar_packed};

/// Four particles at a time: three loads, a 4 x 4 transpose with the zero
/// row, four aligned stores (a scalar loop makes eight memory operations
/// per particle). Returns how many particles it packed.
///
/// # Safety
/// AVX2 must be available; every array must hold at least `out.len()` values.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn pack_avx2([x, y, z]: [&[f64]; 3], out: &mut [Packed]) -> usize {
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

/// Per axis, the wrap length and ± half of it on four lanes.
struct VectorImage {
    wrap: [std::arch::x86_64::__m256d; 3],
    half: [std::arch::x86_64::__m256d; 3],
    neg_half: [std::arch::x86_64::__m256d; 3],
}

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
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn gather_avx2<const WX: bool, const WY: bool, const WZ: bool>(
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
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn packed_avx2<const WX: bool, const WY: bool, const WZ: bool>(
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
    let diff = |i: u16, j: u32| {
        // SAFETY: i and j index `p` (the contract); `Packed` is 32-byte
        // aligned.
        unsafe { _mm256_sub_pd(_mm256_load_pd(ptr.add(4 * i as usize)), _mm256_load_pd(ptr.add(4 * (j as usize - base)))) }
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
