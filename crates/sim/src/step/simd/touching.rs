//! Which particles may touch a plate or a static wall: a vectorised
//! prefilter over blocks of 8, so that the force stage tests only the
//! particles of the marked blocks exactly.

use crate::step::geometry::Geometry;

/// Marks the blocks of 8 particles where one may touch a plate or a static
/// wall: every block with a particle that the force's exact test
/// (`r - (p - lo) > 0 | r - (hi - p) > 0`) finds touching, and possibly a
/// few more within a hair of touching, whose particles the force stage then
/// tests exactly one by one. A NaN position marks nothing, as the exact
/// test finds nothing either.
pub(in crate::step) fn mark_touching(blocks: &mut [u8], pos: [&[f64]; 3], g: &Geometry, r: f64, bottom: f64, top: f64) {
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
