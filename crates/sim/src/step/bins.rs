//! Position to bin index, for the neighbour cells and the observers' bins.

/// `t` truncated to a bin index in 0..=last: below 0 (and NaN) gives 0,
/// above `last` gives `last`, as `(t as usize).min(last)` does. Clamped as a
/// float first, so the conversion is one instruction instead of the checks
/// of a saturating `as` (which dominated the hot binning loops).
#[inline(always)]
pub fn bin_index(t: f64, last: usize) -> usize {
    // max() turns NaN into 0.
    let t = t.max(0.0).min(last as f64);
    // SAFETY: t is finite and in [0, last], and last fits an i64.
    unsafe { t.to_int_unchecked::<i64>() as usize }
}

#[cfg(test)]
mod tests {
    use super::bin_index;

    #[test]
    fn bin_index_matches_a_saturating_cast() {
        for &t in &[-1e300, -3.5, -0.0, 0.0, 0.3, 1.0, 1.999_999, 2.0, 6.5, 7.0, 7.9, 8.0, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(bin_index(t, 7), (t as usize).min(7), "t = {t}");
        }
    }
}
