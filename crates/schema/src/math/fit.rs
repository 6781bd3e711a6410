//! Least-squares fits: a tanh interface profile (Levenberg–Marquardt) and
//! moving averages.

/// φ(x) = ½(φ_l + φ_g) + ½(φ_l − φ_g) tanh(s (x − x0)/w), with s = −1 when
/// the liquid is at low x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhFit {
    pub phi_liquid: f64,
    pub phi_gas: f64,
    pub center: f64,
    pub width: f64,
    pub liquid_at_low_x: bool,
    pub rms_residual: f64,
}

fn model(p: &[f64; 4], s: f64, x: f64) -> (f64, [f64; 4]) {
    let [pl, pg, x0, w] = *p;
    let u = s * (x - x0) / w;
    let t = u.tanh();
    let sech2 = 1.0 - t * t;
    let amp = 0.5 * (pl - pg);
    let y = 0.5 * (pl + pg) + amp * t;
    // ∂y/∂(φ_l, φ_g, x0, w)
    let grad = [0.5 + 0.5 * t, 0.5 - 0.5 * t, -amp * sech2 * s / w, -amp * sech2 * u / w];
    (y, grad)
}

/// Solves the 4×4 system a x = b by Gaussian elimination with pivoting.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for c in 0..4 {
        let piv = (c..4).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..4 {
            let f = a[r][c] / a[c][c];
            for k in c..4 {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Where a 1 d profile changes phase, as the observer (each window's
/// /interface) and the long-cell analyzer (profiles they rebuild) both find
/// it: `phi` smoothed (moving average of half-width `half`) into `smooth`,
/// its crossings of the threshold midway between the smoothed extremes into
/// `cross`, and the start of a tanh fit: plateaus at the extremes, centre at
/// the first crossing (`default_center` when there is none), width `width`,
/// liquid on the side whose outer quarter is denser. Returns the threshold
/// and that start; whether to fit (one crossing, a contrast) is the caller's.
pub fn interface_guess(
    centers: &[f64],
    phi: &[f64],
    half: usize,
    width: f64,
    default_center: f64,
    smooth: &mut Vec<f64>,
    cross: &mut Vec<f64>,
) -> (f64, TanhFit) {
    moving_average(phi, half, smooth);
    let hi = smooth.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let lo = smooth.iter().cloned().fold(f64::INFINITY, f64::min);
    let threshold = 0.5 * (hi + lo);
    crossings(centers, smooth, threshold, cross);
    let n = smooth.len();
    let quarter = (n / 4).max(1);
    let left: f64 = smooth[..quarter].iter().sum::<f64>() / quarter as f64;
    let right: f64 = smooth[n - quarter..].iter().sum::<f64>() / quarter as f64;
    let guess = TanhFit {
        phi_liquid: hi,
        phi_gas: lo,
        center: cross.first().copied().unwrap_or(default_center),
        width,
        liquid_at_low_x: left > right,
        rms_residual: f64::NAN,
    };
    (threshold, guess)
}

/// Fits the tanh profile to (xs, ys) from a starting guess. Returns None if
/// the fit fails to converge to a finite, physical answer.
pub fn fit_tanh(xs: &[f64], ys: &[f64], guess: TanhFit) -> Option<TanhFit> {
    if xs.len() < 5 || xs.len() != ys.len() {
        return None;
    }
    let s = if guess.liquid_at_low_x { -1.0 } else { 1.0 };
    let mut p = [guess.phi_liquid, guess.phi_gas, guess.center, guess.width.max(1e-12)];
    let cost = |p: &[f64; 4]| -> f64 { xs.iter().zip(ys).map(|(&x, &y)| (model(p, s, x).0 - y).powi(2)).sum() };
    let mut c = cost(&p);
    let mut lambda = 1e-3;
    let span = xs[xs.len() - 1] - xs[0];
    for _ in 0..200 {
        let mut jtj = [[0.0; 4]; 4];
        let mut jtr = [0.0; 4];
        for (&x, &y) in xs.iter().zip(ys) {
            let (m, g) = model(&p, s, x);
            let r = y - m;
            for i in 0..4 {
                jtr[i] += g[i] * r;
                for k in 0..4 {
                    jtj[i][k] += g[i] * g[k];
                }
            }
        }
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj;
            for (i, row) in a.iter_mut().enumerate() {
                row[i] *= 1.0 + lambda;
                row[i] += 1e-30;
            }
            let Some(delta) = solve4(a, jtr) else { break };
            let mut q = p;
            for i in 0..4 {
                q[i] += delta[i];
            }
            q[3] = q[3].abs().max(1e-12);
            let cq = cost(&q);
            if cq.is_finite() && cq < c {
                let rel = (c - cq) / c.max(1e-300);
                p = q;
                c = cq;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                if rel < 1e-12 {
                    return finish(p, c, xs.len(), s, span);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            return finish(p, c, xs.len(), s, span);
        }
    }
    finish(p, c, xs.len(), s, span)
}

fn finish(p: [f64; 4], c: f64, n: usize, s: f64, span: f64) -> Option<TanhFit> {
    let [pl, pg, x0, w] = p;
    let ok = p.iter().all(|v| v.is_finite()) && pl > pg && w > 0.0 && w < span;
    ok.then(|| TanhFit {
        phi_liquid: pl,
        phi_gas: pg,
        center: x0,
        width: w,
        liquid_at_low_x: s < 0.0,
        rms_residual: (c / n as f64).sqrt(),
    })
}

/// Centred moving average over `half` neighbours each side, truncated at the ends.
pub fn moving_average(ys: &[f64], half: usize, out: &mut Vec<f64>) {
    out.clear();
    let n = ys.len();
    for i in 0..n {
        let lo = i.saturating_sub(half);
        let hi = (i + half + 1).min(n);
        out.push(ys[lo..hi].iter().sum::<f64>() / (hi - lo) as f64);
    }
}

/// Positions where `ys` (sampled at `xs`) crosses `level`, by linear interpolation.
pub fn crossings(xs: &[f64], ys: &[f64], level: f64, out: &mut Vec<f64>) {
    out.clear();
    for k in 0..ys.len().saturating_sub(1) {
        let (a, b) = (ys[k] - level, ys[k + 1] - level);
        if (a < 0.0) != (b < 0.0) {
            let t = a / (a - b);
            out.push(xs[k] + t * (xs[k + 1] - xs[k]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_synthetic_tanh_profile() {
        let truth = TanhFit { phi_liquid: 0.2, phi_gas: 0.02, center: 0.1, width: 0.01, liquid_at_low_x: true, rms_residual: 0.0 };
        let xs: Vec<f64> = (0..200).map(|i| i as f64 * 1e-3).collect();
        let ys: Vec<f64> = xs
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let noise = 0.003 * ((i as f64 * 12.9898).sin() * 43758.5453).fract();
                0.11 + 0.09 * (-(x - 0.1) / 0.01).tanh() + noise - 0.0015
            })
            .collect();
        let guess = TanhFit { phi_liquid: 0.15, phi_gas: 0.05, center: 0.08, width: 0.02, ..truth };
        let fit = fit_tanh(&xs, &ys, guess).unwrap();
        assert!((fit.phi_liquid - 0.2).abs() < 2e-3, "{fit:?}");
        assert!((fit.phi_gas - 0.02).abs() < 2e-3, "{fit:?}");
        assert!((fit.center - 0.1).abs() < 5e-4, "{fit:?}");
        assert!((fit.width - 0.01).abs() < 1e-3, "{fit:?}");
    }

    #[test]
    fn crossings_interpolate() {
        let mut out = Vec::new();
        crossings(&[0.0, 1.0, 2.0], &[1.0, -1.0, 1.0], 0.0, &mut out);
        assert_eq!(out, vec![0.5, 1.5]);
    }
}
