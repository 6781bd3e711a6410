//! Per-phase time series of a long cell (the paper's Fig. 4): v_l(t),
//! P̄_l(t), v_g(t), P̄_g(t) averaged over blocks of drive periods, and with
//! an EOS each point's distance from the small-cell curve.

use super::long::LongRun;
use super::maxwell::SmoothEos;
use crate::report::table::Table;

pub const COLUMNS: [&str; 5] = ["t_s", "v_l", "p_l_pa", "v_g", "p_g_pa"];
pub const EOS_COLUMNS: [&str; 4] = ["p_eos_l_pa", "p_eos_g_pa", "dev_l", "dev_g"];

/// Relative distance (P − P_eos(v))/P_eos(v), NaN outside the EOS range.
pub fn deviation(eos: &SmoothEos, v: f64, p: f64) -> (f64, f64) {
    if !(v >= eos.v_min && v <= eos.v_max) {
        return (f64::NAN, f64::NAN);
    }
    let pe = eos.p(v);
    (pe, (p - pe) / pe)
}

pub fn table(r: &LongRun, eos: Option<&SmoothEos>) -> Table {
    let mut cols: Vec<&str> = COLUMNS.to_vec();
    if eos.is_some() {
        cols.extend_from_slice(&EOS_COLUMNS);
    }
    let mut t = Table::new(&cols);
    for b in &r.blocks {
        let mut row = vec![b.t_s, b.v_liquid, b.p_liquid_pa, b.v_gas, b.p_gas_pa];
        if let Some(e) = eos {
            let (pl, dl) = deviation(e, b.v_liquid, b.p_liquid_pa);
            let (pg, dg) = deviation(e, b.v_gas, b.p_gas_pa);
            row.extend_from_slice(&[pl, pg, dl, dg]);
        }
        t.push(row);
    }
    t
}

/// RMS and mean of a deviation column, finite values only.
pub fn summary(col: &[f64]) -> (f64, f64, usize) {
    let v: Vec<f64> = col.iter().cloned().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN, 0);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    (m, rms, v.len())
}
