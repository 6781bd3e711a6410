//! P against cell size L at fixed φ̄: convergence to the large-cell limit.

use super::eos::{EosPoint, RunPressure, pool};
use crate::report::table::Table;

#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct SizePoint {
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub l_d: f64,
    pub point: EosPoint,
    /// P(L)/P(L_max) − 1 at the same φ̄, and its error.
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub rel_to_largest: f64,
    #[serde(with = "crate::analysis::json::finite", default = "crate::analysis::json::nan")]
    pub rel_to_largest_err: f64,
}

/// Groups runs by φ̄ (2% tolerance: N is rounded per cell) and then by L.
pub fn sizes(runs: &[RunPressure]) -> Vec<SizePoint> {
    let mut by_l: Vec<(f64, Vec<RunPressure>)> = Vec::new();
    for r in runs {
        let l = (r.meta.length_d() * 10.0).round() / 10.0;
        match by_l.iter_mut().find(|(x, _)| (*x - l).abs() < 1e-6) {
            Some((_, g)) => g.push(r.clone()),
            None => by_l.push((l, vec![r.clone()])),
        }
    }
    let mut pts: Vec<(f64, EosPoint)> = Vec::new();
    for (l, g) in &by_l {
        for p in pool(g, 0.02) {
            pts.push((*l, p));
        }
    }
    // Order by φ̄ group (its smallest φ), then by L.
    let rep = |phi: f64| pts.iter().map(|q| q.1.phi).filter(|q| (q - phi).abs() <= 0.02 * phi).fold(f64::INFINITY, f64::min);
    let mut keyed: Vec<(f64, f64, EosPoint)> = pts.iter().map(|&(l, p)| (rep(p.phi), l, p)).collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let pts: Vec<(f64, EosPoint)> = keyed.into_iter().map(|(_, l, p)| (l, p)).collect();
    let mut out = Vec::new();
    for &(l, p) in &pts {
        let big = pts
            .iter()
            .filter(|(_, q)| (q.phi - p.phi).abs() <= 0.02 * p.phi)
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|x| x.1)
            .expect("p itself");
        let r = p.p / big.p;
        let err = r * ((p.p_err / p.p).powi(2) + if big.p == p.p { 0.0 } else { (big.p_err / big.p).powi(2) }).sqrt();
        out.push(SizePoint { l_d: l, point: p, rel_to_largest: r - 1.0, rel_to_largest_err: err });
    }
    out
}

pub const COLUMNS: [&str; 9] = ["l_d", "v", "phi", "p_pa", "p_err_pa", "n_runs", "periods", "rel_to_largest", "rel_to_largest_err"];

pub fn to_table(pts: &[SizePoint]) -> Table {
    let mut t = Table::new(&COLUMNS);
    for s in pts {
        let p = &s.point;
        t.push(vec![s.l_d, p.v, p.phi, p.p, p.p_err, p.n_runs as f64, p.periods, s.rel_to_largest, s.rel_to_largest_err]);
    }
    t
}
