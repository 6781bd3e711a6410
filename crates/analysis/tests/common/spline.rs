//! A natural cubic spline, the known truth of the calibration studies
//! (maxwell_calibration.rs, eos_spread_calibration.rs).

/// Natural cubic spline through (x_i, y_i), any spacing.
pub struct Spline {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl Spline {
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Spline {
        let n = x.len();
        let mut m = vec![0.0; n];
        let (mut c, mut d) = (vec![0.0; n], vec![0.0; n]);
        for i in 1..n - 1 {
            let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
            let rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
            let b = 2.0 * (h0 + h1) - h0 * c[i - 1];
            c[i] = h1 / b;
            d[i] = (rhs - h0 * d[i - 1]) / b;
        }
        for i in (1..n - 1).rev() {
            m[i] = d[i] - c[i] * m[i + 1];
        }
        Spline { x, y, m }
    }
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        let k = (1..n).find(|&k| self.x[k] >= t).unwrap_or(n - 1);
        let h = self.x[k] - self.x[k - 1];
        let (a, b) = ((self.x[k] - t) / h, (t - self.x[k - 1]) / h);
        a * self.y[k - 1] + b * self.y[k] + ((a * a * a - a) * self.m[k - 1] + (b * b * b - b) * self.m[k]) * h * h / 6.0
    }
}
