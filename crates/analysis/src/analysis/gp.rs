//! Gaussian-process regression of P(ln v), and the smooth grid curves its
//! posterior is sampled on.
//!
//! Model: P(x) = m(x) + f(x) at x = ln v, with f a zero-mean GP of
//! amplitude s and length scale ℓ (Matérn-3/2, Matérn-5/2 or squared
//! exponential), m a straight line in x with a broad Gaussian prior on its
//! two coefficients (marginalised, so it adds c₀² + c₁² t t' to the
//! kernel), and each point's noise its own P_err (or, without errors, a
//! common relative noise that is a third hyperparameter). The
//! hyperparameters are not fixed at a best value: their posterior on a
//! log-spaced grid (flat prior in log s, log ℓ) weights every prediction,
//! so a curve that the data do not pin down (few points across a sharp
//! peak) comes out with the spread it deserves.
//!
//! References: Rasmussen & Williams, *Gaussian Processes for Machine
//! Learning* (2006), §2.2 (prediction), §2.7 (explicit basis functions),
//! §5.4 (marginal likelihood), eq. (4.17) (Matérn forms).

use crate::math::numeric::integrate;

/// Covariance family of f.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    Matern32,
    Matern52,
    SquaredExponential,
}

impl Kernel {
    pub const ALL: [Kernel; 3] = [Kernel::Matern52, Kernel::Matern32, Kernel::SquaredExponential];

    pub fn name(self) -> &'static str {
        match self {
            Kernel::Matern32 => "matern-3/2",
            Kernel::Matern52 => "matern-5/2",
            Kernel::SquaredExponential => "squared-exponential",
        }
    }

    /// Correlation at distance r in units of the length scale.
    fn corr(self, r: f64) -> f64 {
        let r = r.abs();
        match self {
            Kernel::Matern32 => {
                let a = 3f64.sqrt() * r;
                (1.0 + a) * (-a).exp()
            }
            Kernel::Matern52 => {
                let a = 5f64.sqrt() * r;
                (1.0 + a + a * a / 3.0) * (-a).exp()
            }
            Kernel::SquaredExponential => (-0.5 * r * r).exp(),
        }
    }
}

/// In-place Cholesky factor (lower) of a symmetric positive-definite
/// row-major n×n matrix; None when it is not positive definite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> Option<()> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
        for i in 0..j {
            a[i * n + j] = 0.0;
        }
    }
    Some(())
}

/// Solves L y = b in place (L lower, row-major).
fn forward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves Lᵀ x = y in place.
fn backward(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Hyperparameters of one grid node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hyper {
    /// Amplitude of f, in units of the data's standard deviation.
    pub amplitude: f64,
    /// Length scale, in units of the fitted ln v range.
    pub length: f64,
    /// Relative noise of every point (only without P_err), else 0.
    pub rel_noise: f64,
}

/// One hyperparameter node with its factorised covariance.
struct Node {
    hyper: Hyper,
    weight: f64,
    log_ml: f64,
    /// Cholesky factor of K + Σ.
    l: Vec<f64>,
    /// (K + Σ)⁻¹ y.
    alpha: Vec<f64>,
}

/// A fitted GP: data (scaled), kernel and the hyperparameter posterior.
pub struct Gp {
    pub kernel: Kernel,
    x_lo: f64,
    x_span: f64,
    /// Data in scaled units: t ∈ [0, 1], y centred and divided by `y_scale`.
    t: Vec<f64>,
    y: Vec<f64>,
    noise: Vec<f64>,
    y_mean: f64,
    y_scale: f64,
    nodes: Vec<Node>,
}

/// Prior standard deviation of the line's intercept and slope (scaled units).
const BASIS_SD: f64 = 3.0;

impl Gp {
    /// Fits P against x = ln v; `sigma` the per-point errors (None: a
    /// relative noise level is inferred). None when no node factorises.
    pub fn fit(x: &[f64], p: &[f64], sigma: Option<&[f64]>, kernel: Kernel) -> Option<Gp> {
        let n = x.len();
        let x_lo = x.iter().cloned().fold(f64::INFINITY, f64::min);
        let x_hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let x_span = x_hi - x_lo;
        if n < 3 || !(x_span > 0.0) {
            return None;
        }
        let y_mean = p.iter().sum::<f64>() / n as f64;
        let var = p.iter().map(|v| (v - y_mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let y_scale = if var > 0.0 { var.sqrt() } else { y_mean.abs().max(1.0) };
        let t: Vec<f64> = x.iter().map(|v| (v - x_lo) / x_span).collect();
        let y: Vec<f64> = p.iter().map(|v| (v - y_mean) / y_scale).collect();
        let noise: Vec<f64> = match sigma {
            Some(s) => s.iter().map(|s| s / y_scale).collect(),
            None => vec![0.0; n],
        };
        let rel_grid: Vec<f64> = if sigma.is_some() { vec![0.0] } else { log_grid(1e-4, 0.2, 12) };
        let mut gp = Gp { kernel, x_lo, x_span, t, y, noise, y_mean, y_scale, nodes: Vec::new() };
        let mut nodes = Vec::new();
        for &amplitude in &log_grid(0.03, 10.0, 15) {
            for &length in &log_grid(0.03, 2.0, 20) {
                for &rel_noise in &rel_grid {
                    let hyper = Hyper { amplitude, length, rel_noise };
                    if let Some(node) = gp.node(hyper) {
                        nodes.push(node);
                    }
                }
            }
        }
        let best = nodes.iter().map(|n| n.log_ml).fold(f64::NEG_INFINITY, f64::max);
        if !best.is_finite() {
            return None;
        }
        for nd in &mut nodes {
            nd.weight = (nd.log_ml - best).exp();
        }
        // Nodes with a negligible share of the posterior only cost time.
        nodes.retain(|nd| nd.weight > 1e-6);
        let total: f64 = nodes.iter().map(|nd| nd.weight).sum();
        nodes.iter_mut().for_each(|nd| nd.weight /= total);
        nodes.sort_by(|a, b| b.weight.total_cmp(&a.weight));
        gp.nodes = nodes;
        Some(gp)
    }

    fn k(&self, h: &Hyper, a: f64, b: f64) -> f64 {
        h.amplitude * h.amplitude * self.kernel.corr((a - b) / h.length)
            + BASIS_SD * BASIS_SD * (1.0 + (a - 0.5) * (b - 0.5))
    }

    /// Noise standard deviation of point i (scaled units) under `h`.
    fn noise_sd(&self, h: &Hyper, i: usize) -> f64 {
        if h.rel_noise > 0.0 { h.rel_noise * (self.y_mean + self.y_scale * self.y[i]).abs() / self.y_scale } else { self.noise[i] }
    }

    fn node(&self, hyper: Hyper) -> Option<Node> {
        let n = self.t.len();
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                l[i * n + j] = self.k(&hyper, self.t[i], self.t[j]);
            }
            let s = self.noise_sd(&hyper, i);
            l[i * n + i] += s * s + 1e-10;
        }
        cholesky(&mut l, n)?;
        let mut alpha = self.y.clone();
        forward(&l, n, &mut alpha);
        let quad: f64 = alpha.iter().map(|a| a * a).sum();
        let log_det: f64 = (0..n).map(|i| l[i * n + i].ln()).sum::<f64>();
        backward(&l, n, &mut alpha);
        let log_ml = -0.5 * quad - log_det;
        log_ml.is_finite().then_some(Node { hyper, weight: 0.0, log_ml, l, alpha })
    }

    /// The most probable hyperparameters.
    pub(crate) fn map_hyper(&self) -> Hyper {
        self.nodes[0].hyper
    }

    /// Posterior mean and covariance (scaled units) of f at `xs` for node k.
    fn predict(&self, k: usize, xs: &[f64], with_cov: bool) -> (Vec<f64>, Vec<f64>) {
        let nd = &self.nodes[k];
        let n = self.t.len();
        let g = xs.len();
        let ts: Vec<f64> = xs.iter().map(|x| (x - self.x_lo) / self.x_span).collect();
        let mut mean = vec![0.0; g];
        // V = L⁻¹ K(t, ts), column by column.
        let mut v = vec![0.0; n * g];
        let mut col = vec![0.0; n];
        for j in 0..g {
            for i in 0..n {
                col[i] = self.k(&nd.hyper, self.t[i], ts[j]);
            }
            mean[j] = col.iter().zip(&nd.alpha).map(|(a, b)| a * b).sum();
            if with_cov {
                forward(&nd.l, n, &mut col);
                for i in 0..n {
                    v[i * g + j] = col[i];
                }
            }
        }
        if !with_cov {
            return (mean, Vec::new());
        }
        let mut cov = vec![0.0; g * g];
        for a in 0..g {
            for b in a..g {
                let mut s = self.k(&nd.hyper, ts[a], ts[b]);
                for i in 0..n {
                    s -= v[i * g + a] * v[i * g + b];
                }
                cov[a * g + b] = s;
                cov[b * g + a] = s;
            }
        }
        (mean, cov)
    }

    /// Posterior mean of P at `xs`, averaged over the hyperparameters.
    pub fn mean(&self, xs: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; xs.len()];
        for k in 0..self.nodes.len() {
            let w = self.nodes[k].weight;
            let (m, _) = self.predict(k, xs, false);
            out.iter_mut().zip(m).for_each(|(o, m)| *o += w * m);
        }
        out.iter().map(|m| self.y_mean + self.y_scale * m).collect()
    }

    /// Posterior mean and covariance of P at `xs` (Pa, Pa²) at the most
    /// probable hyperparameters.
    pub(crate) fn map_mean_cov(&self, xs: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (m, c) = self.predict(0, xs, true);
        let s2 = self.y_scale * self.y_scale;
        (m.iter().map(|m| self.y_mean + self.y_scale * m).collect(), c.iter().map(|c| c * s2).collect())
    }

    /// Effective number of parameters tr(K (K + Σ)⁻¹) at the most probable
    /// hyperparameters (the smoother's degrees of freedom).
    pub fn effective_parameters(&self) -> f64 {
        let nd = &self.nodes[0];
        let n = self.t.len();
        // tr(K (K+Σ)⁻¹) = n − tr(Σ (K+Σ)⁻¹).
        let mut tr = 0.0;
        let mut e = vec![0.0; n];
        for i in 0..n {
            e.iter_mut().for_each(|x| *x = 0.0);
            e[i] = 1.0;
            forward(&nd.l, n, &mut e);
            let inv_ii: f64 = e.iter().map(|x| x * x).sum();
            let s = self.noise_sd(&nd.hyper, i);
            tr += (s * s + 1e-10) * inv_ii;
        }
        n as f64 - tr
    }

    /// `count` curves drawn from the posterior (hyperparameters drawn by
    /// their weights, then f given them), as values of P at `xs`.
    pub fn samples(&self, xs: &[f64], count: usize, rng: &mut crate::math::numeric::Normal) -> Vec<Vec<f64>> {
        let g = xs.len();
        // Stratified draw of nodes: node k gets round(count · w_k) curves,
        // the remainder to the heaviest nodes.
        let mut per: Vec<usize> = self.nodes.iter().map(|nd| (nd.weight * count as f64).floor() as usize).collect();
        let mut left = count - per.iter().sum::<usize>();
        let mut k = 0;
        while left > 0 {
            let len = per.len();
            per[k % len] += 1;
            left -= 1;
            k += 1;
        }
        let mut out = Vec::with_capacity(count);
        let mut z = vec![0.0; g];
        for (k, &m) in per.iter().enumerate() {
            if m == 0 {
                continue;
            }
            let (mean, mut cov) = self.predict(k, xs, true);
            let scale = (0..g).map(|i| cov[i * g + i]).fold(0.0, f64::max).max(1e-300);
            let mut ok = false;
            for attempt in 0..6 {
                let mut c = cov.clone();
                let jitter = scale * 1e-10 * 10f64.powi(2 * attempt);
                for i in 0..g {
                    c[i * g + i] += jitter;
                }
                if cholesky(&mut c, g).is_some() {
                    cov = c;
                    ok = true;
                    break;
                }
            }
            if !ok {
                continue;
            }
            for _ in 0..m {
                z.iter_mut().for_each(|v| *v = rng.sample());
                let curve: Vec<f64> = (0..g)
                    .map(|i| {
                        let f = mean[i] + (0..=i).map(|j| cov[i * g + j] * z[j]).sum::<f64>();
                        self.y_mean + self.y_scale * f
                    })
                    .collect();
                out.push(curve);
            }
        }
        out
    }
}

/// `n` values log-spaced from `lo` to `hi`.
fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp()).collect()
}

/// P(v) as a natural cubic spline through values on a uniform grid in
/// x = ln v (the GP's posterior mean or a posterior sample), with the
/// running integral of P dv at the nodes for fast areas.
#[derive(Debug, Clone)]
pub struct GridCurve {
    x0: f64,
    h: f64,
    y: Vec<f64>,
    /// Second derivatives d²P/dx² at the nodes.
    m: Vec<f64>,
    /// ∫_{x0}^{x_j} P e^x dx.
    cum: Vec<f64>,
}

impl GridCurve {
    /// `y[j]` = P at x0 + j h (at least 3 nodes).
    pub fn new(x0: f64, h: f64, y: Vec<f64>) -> GridCurve {
        let n = y.len();
        let mut m = vec![0.0; n];
        if n >= 3 {
            // Tridiagonal system for interior second derivatives (Thomas).
            let k = n - 2;
            let mut c = vec![0.0; k];
            let mut d = vec![0.0; k];
            for i in 0..k {
                let rhs = 6.0 * (y[i + 2] - 2.0 * y[i + 1] + y[i]) / (h * h);
                let (a, b, cc) = (1.0, 4.0, 1.0);
                if i == 0 {
                    c[i] = cc / b;
                    d[i] = rhs / b;
                } else {
                    let den = b - a * c[i - 1];
                    c[i] = cc / den;
                    d[i] = (rhs - a * d[i - 1]) / den;
                }
            }
            for i in (0..k).rev() {
                m[i + 1] = d[i] - if i + 1 < k { c[i] * m[i + 2] } else { 0.0 };
            }
        }
        let mut g = GridCurve { x0, h, y, m, cum: vec![0.0; n] };
        for j in 1..n {
            let (a, b) = (x0 + (j - 1) as f64 * h, x0 + j as f64 * h);
            g.cum[j] = g.cum[j - 1] + integrate(a, b, 1, |x| g.eval_x(x) * x.exp());
        }
        g
    }

    pub fn x_range(&self) -> (f64, f64) {
        (self.x0, self.x0 + (self.y.len() - 1) as f64 * self.h)
    }

    fn locate(&self, x: f64) -> (usize, f64) {
        let n = self.y.len();
        let s = ((x - self.x0) / self.h).clamp(0.0, (n - 1) as f64);
        let k = (s.floor() as usize).min(n - 2);
        (k, s - k as f64)
    }

    /// P at x = ln v.
    pub fn eval_x(&self, x: f64) -> f64 {
        let (k, t) = self.locate(x);
        let (a, b) = (1.0 - t, t);
        let h2 = self.h * self.h / 6.0;
        a * self.y[k] + b * self.y[k + 1] + ((a * a * a - a) * self.m[k] + (b * b * b - b) * self.m[k + 1]) * h2
    }

    /// dP/dx at x = ln v.
    pub fn deriv_x(&self, x: f64) -> f64 {
        let (k, t) = self.locate(x);
        let (a, b) = (1.0 - t, t);
        (self.y[k + 1] - self.y[k]) / self.h + self.h / 6.0 * (-(3.0 * a * a - 1.0) * self.m[k] + (3.0 * b * b - 1.0) * self.m[k + 1])
    }

    /// ∫ P dv from v = e^a to e^b (a ≤ b inside the grid).
    pub fn integral_x(&self, a: f64, b: f64) -> f64 {
        let part = |x: f64| -> f64 {
            let (k, _) = self.locate(x);
            let xk = self.x0 + k as f64 * self.h;
            self.cum[k] + if x > xk { integrate(xk, x, 1, |u| self.eval_x(u) * u.exp()) } else { 0.0 }
        };
        part(b) - part(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_curve_is_a_spline_through_its_nodes() {
        let x0 = 0.0;
        let h = 0.05;
        let y: Vec<f64> = (0..61).map(|j| (x0 + j as f64 * h).sin()).collect();
        let g = GridCurve::new(x0, h, y);
        for &x in &[0.3, 1.234, 2.9] {
            assert!((g.eval_x(x) - x.sin()).abs() < 1e-5, "{x}");
            assert!((g.deriv_x(x) - x.cos()).abs() < 1e-3, "{x}");
        }
        // ∫ sin(x) e^x dx = e^x (sin x − cos x)/2.
        let f = |x: f64| x.exp() * (x.sin() - x.cos()) / 2.0;
        assert!((g.integral_x(0.37, 2.71) - (f(2.71) - f(0.37))).abs() < 1e-5);
    }

    #[test]
    fn gp_interpolates_a_smooth_function_within_its_errors() {
        let x: Vec<f64> = (0..15).map(|i| i as f64 * 0.3).collect();
        let p: Vec<f64> = x.iter().map(|x| 10.0 + 3.0 * (1.3 * x).sin()).collect();
        let s = vec![0.01; x.len()];
        let gp = Gp::fit(&x, &p, Some(&s), Kernel::Matern52).unwrap();
        let xs = [0.45, 1.95, 3.6];
        let m = gp.mean(&xs);
        for (x, m) in xs.iter().zip(m) {
            assert!((m - (10.0 + 3.0 * (1.3 * x).sin())).abs() < 0.05, "{x}: {m}");
        }
        let eff = gp.effective_parameters();
        assert!(eff > 3.0 && eff < 15.0, "{eff}");
    }
}
