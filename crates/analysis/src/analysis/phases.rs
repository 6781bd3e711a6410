//! Per-phase time series of a long cell (the paper's Fig. 4): v_l(t),
//! P̄_l(t), v_g(t), P̄_g(t) averaged over blocks of drive periods, and with
//! an EOS each point's distance from the small-cell curve.

use super::long::LongRun;
use super::maxwell::SmoothEos;
use crate::analysis::breathing::Fig4;
use crate::analysis::json::Finite;
use crate::report::table::Table;
use std::collections::BTreeMap;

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

/// Mean and RMS of one phase's relative distance from the EOS,
/// (P − P_eos(v))/P_eos, over its blocks.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Deviation {
    pub mean: Finite,
    pub rms: Finite,
    pub blocks: usize,
}

/// What `analyze phases --json` prints (written with sorted keys, so that
/// Fig. 4's flattened keys sort with the rest).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PhasesReport {
    /// Each block as {column: value} (the CSV's columns, docs/glossary.md);
    /// missing values are null.
    pub blocks: Vec<BTreeMap<String, Finite>>,
    /// The deviation per phase ("liquid", "gas"), with --eos.
    pub deviation: Option<BTreeMap<String, Deviation>>,
    pub mean_p_g_pa: Finite,
    pub mean_p_l_pa: Finite,
    /// The CSV written, if any.
    pub output: Option<String>,
    /// Drive periods per block.
    pub periods: usize,
    /// The breathing mode, P_l − P_g by block length, P* with long blocks.
    #[serde(flatten)]
    pub fig4: Fig4,
}
