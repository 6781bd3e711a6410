//! Bins along x for the profiles, and the method of planes that shares a
//! contact's virial between the bins its segment crosses.

/// Bins along x of width ≈ `target` that tile the cell.
#[derive(Debug, Clone)]
pub struct Bins {
    pub n: usize,
    pub width: f64,
    pub edges: Vec<f64>,
    inv_width: f64,
}

impl Bins {
    pub fn new(length: f64, target: f64) -> Self {
        let n = ((length / target).round() as usize).max(1);
        let width = length / n as f64;
        Bins { n, width, edges: (0..=n).map(|k| k as f64 * width).collect(), inv_width: 1.0 / width }
    }
    /// Bin of coordinate x; out-of-range (and NaN) coordinates go to the
    /// nearest end bin.
    #[inline]
    pub fn index(&self, x: f64) -> usize {
        crate::step::bins::bin_index(x * self.inv_width, self.n - 1)
    }
    /// The two constants of `index`, 1/width and the last bin, for hot
    /// loops that also write through `&mut self` (which would otherwise
    /// make the compiler reload them for every particle).
    #[inline]
    pub fn index_scale(&self) -> (f64, usize) {
        (self.inv_width, self.n - 1)
    }
    pub fn centers(&self) -> Vec<f64> {
        (0..self.n).map(|k| (k as f64 + 0.5) * self.width).collect()
    }
}

/// Adds `value` to the bins the segment [x0, x0 + dx] crosses, each in
/// proportion to the length of the segment inside it (method of planes).
/// On a periodic axis the segment may leave [0, L) and wraps around.
pub(crate) fn share_along_segment(bins: &Bins, periodic: bool, x0: f64, dx: f64, value: [f64; 3], out: &mut [[f64; 3]]) {
    let (a, b) = if dx >= 0.0 { (x0, x0 + dx) } else { (x0 + dx, x0) };
    let len = b - a;
    let place = |k: isize| -> usize {
        if periodic { k.rem_euclid(bins.n as isize) as usize } else { k.clamp(0, bins.n as isize - 1) as usize }
    };
    let ka = (a / bins.width).floor() as isize;
    let kb = (b / bins.width).floor() as isize;
    if ka == kb || len <= 0.0 {
        let k = place(ka);
        for c in 0..3 {
            out[k][c] += value[c];
        }
        return;
    }
    for k in ka..=kb {
        let lo = (k as f64 * bins.width).max(a);
        let hi = ((k + 1) as f64 * bins.width).min(b);
        let frac = (hi - lo).max(0.0) / len;
        let kk = place(k);
        for c in 0..3 {
            out[kk][c] += frac * value[c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_sharing_conserves_and_splits() {
        let bins = Bins::new(10.0, 1.0);
        let mut out = vec![[0.0; 3]; bins.n];
        share_along_segment(&bins, false, 2.5, 1.0, [1.0, 2.0, 3.0], &mut out);
        assert!((out[2][0] - 0.5).abs() < 1e-12 && (out[3][0] - 0.5).abs() < 1e-12);
        let total: f64 = out.iter().map(|b| b[1]).sum();
        assert!((total - 2.0).abs() < 1e-12);
        // Periodic wrap: from 9.5 to 10.5 splits between the last and first bins.
        let mut out = vec![[0.0; 3]; bins.n];
        share_along_segment(&bins, true, 9.5, 1.0, [1.0, 0.0, 0.0], &mut out);
        assert!((out[9][0] - 0.5).abs() < 1e-12 && (out[0][0] - 0.5).abs() < 1e-12);
    }
}
