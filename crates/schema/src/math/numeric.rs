//! Numerical pieces shared by the analyzers: weighted Chebyshev least squares with
//! leave-one-out cross-validation, root bracketing, Gauss–Legendre
//! quadrature and a seeded normal sampler.

/// Least-squares fit of y ≈ Σ c_k T_k(t(x)) (Chebyshev polynomials on the
/// data's x range), each point weighted by 1/σ_i².
#[derive(Debug, Clone)]
pub struct ChebFit {
    pub lo: f64,
    pub hi: f64,
    pub coeffs: Vec<f64>,
    /// Weighted leave-one-out mean squared residual (the selection score).
    pub loo_score: f64,
    /// Weighted residual sum of squares (χ² when σ are standard errors).
    pub chi2: f64,
}

fn cheb_row(t: f64, m: usize, out: &mut Vec<f64>) {
    out.clear();
    if m == 0 {
        return;
    }
    out.push(1.0);
    if m > 1 {
        out.push(t);
    }
    for k in 2..m {
        let v = 2.0 * t * out[k - 1] - out[k - 2];
        out.push(v);
    }
}

impl ChebFit {
    fn t(&self, x: f64) -> f64 {
        (2.0 * x - (self.lo + self.hi)) / (self.hi - self.lo)
    }

    /// Value at x (Clenshaw).
    pub fn eval(&self, x: f64) -> f64 {
        let t = self.t(x);
        let (mut b1, mut b2) = (0.0, 0.0);
        for &c in self.coeffs.iter().skip(1).rev() {
            let b0 = 2.0 * t * b1 - b2 + c;
            b2 = b1;
            b1 = b0;
        }
        t * b1 - b2 + self.coeffs[0]
    }

    /// dy/dx at x, from T_k' = k U_{k−1}.
    pub fn deriv(&self, x: f64) -> f64 {
        let t = self.t(x);
        // U_0 = 1, U_1 = 2t, U_k = 2t U_{k-1} − U_{k-2}
        let (mut u_prev, mut u) = (0.0, 1.0);
        let mut s = 0.0;
        for (k, &c) in self.coeffs.iter().enumerate().skip(1) {
            s += c * k as f64 * u;
            let next = 2.0 * t * u - u_prev;
            u_prev = u;
            u = next;
        }
        s * 2.0 / (self.hi - self.lo)
    }

    pub fn degree(&self) -> usize {
        self.coeffs.len() - 1
    }

    /// Weighted fit of the given degree. `sigma` None means unit weights.
    /// Returns None when the problem is singular (too few distinct x).
    pub fn fit(x: &[f64], y: &[f64], sigma: Option<&[f64]>, degree: usize) -> Option<ChebFit> {
        let n = x.len();
        let m = degree + 1;
        if n < m || n != y.len() {
            return None;
        }
        let lo = x.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if !(hi > lo) {
            return None;
        }
        let w: Vec<f64> = (0..n).map(|i| sigma.map_or(1.0, |s| 1.0 / s[i])).collect();
        if w.iter().any(|w| !w.is_finite() || *w <= 0.0) {
            return None;
        }
        // Columns of the weighted design matrix, orthonormalised by modified
        // Gram–Schmidt applied twice (stable enough for m ≤ 16).
        let mut q: Vec<Vec<f64>> = vec![vec![0.0; n]; m];
        let mut row = Vec::with_capacity(m);
        for i in 0..n {
            let t = (2.0 * x[i] - (lo + hi)) / (hi - lo);
            cheb_row(t, m, &mut row);
            for k in 0..m {
                q[k][i] = w[i] * row[k];
            }
        }
        let mut r = vec![vec![0.0; m]; m];
        for k in 0..m {
            for _pass in 0..2 {
                for j in 0..k {
                    let d: f64 = (0..n).map(|i| q[j][i] * q[k][i]).sum();
                    r[j][k] += d;
                    for i in 0..n {
                        q[k][i] -= d * q[j][i];
                    }
                }
            }
            let norm = q[k].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm > 1e-12 * (n as f64).sqrt()) {
                return None;
            }
            r[k][k] = norm;
            for v in q[k].iter_mut() {
                *v /= norm;
            }
        }
        let b: Vec<f64> = (0..n).map(|i| w[i] * y[i]).collect();
        let qtb: Vec<f64> = (0..m).map(|k| (0..n).map(|i| q[k][i] * b[i]).sum()).collect();
        let mut c = vec![0.0; m];
        for k in (0..m).rev() {
            let s: f64 = (k + 1..m).map(|j| r[k][j] * c[j]).sum();
            c[k] = (qtb[k] - s) / r[k][k];
        }
        let fit = ChebFit { lo, hi, coeffs: c, loo_score: f64::NAN, chi2: f64::NAN };
        let mut chi2 = 0.0;
        let mut loo = 0.0;
        for i in 0..n {
            let res = w[i] * (y[i] - fit.eval(x[i]));
            let h: f64 = (0..m).map(|k| q[k][i] * q[k][i]).sum();
            chi2 += res * res;
            loo += (res / (1.0 - h).max(1e-9)).powi(2);
        }
        Some(ChebFit { loo_score: loo / n as f64, chi2, ..fit })
    }

    /// The degree in `min_degree..=max_degree` with the smallest
    /// leave-one-out score (capped so that at least 3 points per
    /// coefficient beyond the first few remain).
    pub fn fit_cv(x: &[f64], y: &[f64], sigma: Option<&[f64]>, min_degree: usize, max_degree: usize) -> Option<ChebFit> {
        let cap = max_degree.min(x.len().saturating_sub(3));
        let mut best: Option<ChebFit> = None;
        for d in min_degree..=cap {
            if let Some(f) = ChebFit::fit(x, y, sigma, d) {
                if best.as_ref().is_none_or(|b| f.loo_score < b.loo_score) {
                    best = Some(f);
                }
            }
        }
        best
    }
}

/// Bisection for f(x) = 0 on [a, b] with f(a), f(b) of opposite sign.
pub fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> Option<f64> {
    let (mut fa, fb) = (f(a), f(b));
    if !(fa.is_finite() && fb.is_finite()) || (fa > 0.0) == (fb > 0.0) {
        if fa == 0.0 {
            return Some(a);
        }
        if fb == 0.0 {
            return Some(b);
        }
        return None;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 || (b - a).abs() <= 1e-15 * (a.abs() + b.abs()) {
            return Some(m);
        }
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

const GL_X: [f64; 8] = [
    0.0950125098376374,
    0.2816035507792589,
    0.4580167776572274,
    0.6178762444026438,
    0.755_404_408_355_003,
    0.8656312023878318,
    0.9445750230732326,
    0.9894009349916499,
];
const GL_W: [f64; 8] = [
    0.1894506104550685,
    0.1826034150449236,
    0.1691565193950025,
    0.1495959888165767,
    0.1246289712555339,
    0.0951585116824928,
    0.0622535239386479,
    0.0271524594117541,
];

/// ∫_a^b f by composite 16-point Gauss–Legendre on `pieces` equal parts.
pub fn integrate(a: f64, b: f64, pieces: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = (b - a) / pieces as f64;
    let mut s = 0.0;
    for p in 0..pieces {
        let c = a + (p as f64 + 0.5) * h;
        let r = 0.5 * h;
        for k in 0..8 {
            s += GL_W[k] * (f(c - r * GL_X[k]) + f(c + r * GL_X[k]));
        }
    }
    s * 0.5 * h
}

/// Small deterministic normal sampler (splitmix64 + Box–Muller), so the
/// bootstrap is reproducible without tying results to a crate's stream.
/// Kept rather than rand_distr's normal on purpose: every committed error
/// bar from the posterior curves and bootstrap (docs/calibration/*.json, the
/// committed reproductions, whose logs are not kept to rerun) comes from
/// this stream, and rand_distr 0.x may change a distribution's values in a
/// minor release.
pub struct Normal {
    state: u64,
    spare: Option<f64>,
}

impl Normal {
    pub fn new(seed: u64) -> Self {
        Normal { state: seed ^ 0x9E37_79B9_7F4A_7C15, spare: None }
    }
    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chebyshev_fit_reproduces_a_cubic_and_its_derivative() {
        let x: Vec<f64> = (0..30).map(|i| 0.3 + i as f64 * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|x| 1.0 - 2.0 * x + 0.5 * x * x * x).collect();
        let f = ChebFit::fit_cv(&x, &y, None, 1, 8).unwrap();
        for &xi in &[0.5, 1.7, 3.1] {
            assert!((f.eval(xi) - (1.0 - 2.0 * xi + 0.5 * xi * xi * xi)).abs() < 1e-9);
            assert!((f.deriv(xi) - (-2.0 + 1.5 * xi * xi)).abs() < 1e-7);
        }
    }

    #[test]
    fn gauss_legendre_integrates_exp() {
        let v = integrate(0.0, 2.0, 4, f64::exp);
        assert!((v - (2f64.exp() - 1.0)).abs() < 1e-12);
    }
}
