//! The reproduction's cross-run figures, drawn from DIR/summary.json alone:
//! the phase diagram (binodals and spinodals against the drive amplitude, the
//! paper's Fig. 3 inset) and the size series (P against cell length at fixed
//! φ̄, with the tie line P_EA, the open symbols of Fig. 2), and P* of each
//! long cell against P_EA at each amplitude (Fig. 3's closed and open circles).

use crate::error::Result;
use super::summary::{LongRun, PhasePoint, Summary, reference_runs, reference_runs_every_tc, sizes_by_phi};
use granlog_analysis::report::plot::{self, Figure, Panel, Series};
use std::path::Path;

pub const PHASE_DIAGRAM: &str = "collect/phase-diagram.png";
pub const SIZES: &str = "collect/sizes-vs-length.png";
pub const P_STAR: &str = "collect/p-star-vs-amplitude.png";

/// Points (x, y ± err) where y is present (a missing error draws as 0).
fn points<T>(rows: &[T], f: impl Fn(&T) -> (f64, Option<f64>, Option<f64>)) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut xy = Vec::new();
    let mut err = Vec::new();
    for r in rows {
        if let (x, Some(y), e) = f(r) {
            xy.push((x, y));
            err.push(e.unwrap_or(0.0));
        }
    }
    (xy, err)
}

/// One line of the phase diagram: its value and error at each amplitude.
type PdKey = fn(&PhasePoint) -> (f64, Option<f64>, Option<f64>);

fn phase_diagram(s: &Summary) -> Option<Figure> {
    let pd = &s.phase_diagram;
    if pd.iter().all(|p| p.phi_gas.is_none()) {
        return None;
    }
    let mut series = Vec::new();
    let lines: [(PdKey, &str, bool, usize); 4] = [
        (|p| (p.amplitude_d, p.phi_gas, p.phi_gas_err), "gas binodal φ_g (equal areas)", true, 0),
        (|p| (p.amplitude_d, p.phi_liquid, p.phi_liquid_err), "liquid binodal φ_l (equal areas)", true, 1),
        (|p| (p.amplitude_d, p.phi_spinodal_gas, p.phi_spinodal_gas_err), "gas spinodal", false, 0),
        (|p| (p.amplitude_d, p.phi_spinodal_liquid, p.phi_spinodal_liquid_err), "liquid spinodal", false, 1),
    ];
    for (k, (key, label, filled, color)) in lines.into_iter().enumerate() {
        let (xy, err) = points(pd, key);
        if xy.is_empty() {
            continue;
        }
        if k < 2 {
            series.push(Series::Line { label: String::new(), xy: xy.clone(), color, dashed: false });
        }
        series.push(Series::Points { label: label.into(), xy, yerr: Some(err), color, filled });
    }
    // The binodal row's cells (ε 0.8, the protocol's contact time): their
    // plateau densities at their amplitude, apart where the phase had no
    // flat T_x (the row leaves those out).
    let sep = reference_runs(s);
    type RunKey = fn(&&LongRun) -> (f64, Option<f64>, Option<f64>);
    let gas: RunKey = |r| (r.amplitude_d, r.phi_gas, r.phi_gas_err);
    let liquid: RunKey = |r| (r.amplitude_d, r.phi_liquid, r.phi_liquid_err);
    let flat = |gas_phase: bool, want: bool| -> Vec<&LongRun> {
        sep.iter().copied().filter(|r| if gas_phase { r.gas_thermal_plateau } else { r.liquid_thermal_plateau }.unwrap_or(true) == want).collect()
    };
    let plateaus: [(RunKey, bool, bool, &str, usize); 4] = [
        (gas, true, true, "long-cell gas plateau (flat T_x)", 2),
        (liquid, false, true, "long-cell liquid plateau (flat T_x)", 3),
        (gas, true, false, "long-cell plateau without a flat T_x (not used)", 7),
        (liquid, false, false, "", 7),
    ];
    for (key, gas_phase, want, label, color) in plateaus {
        let (xy, err) = points(&flat(gas_phase, want), key);
        if !xy.is_empty() {
            series.push(Series::Points { label: label.into(), xy, yerr: Some(err), color, filled: want });
        }
    }
    Some(Figure::single(Panel {
        title: "Phase diagram: coexistence densities against drive amplitude".into(),
        x_label: "amplitude A / d".into(),
        y_label: "volume fraction φ".into(),
        // Head room for the legend above the liquid binodal.
        y_range: Some((0.0, 0.3)),
        series,
        ..Panel::default()
    }))
}

/// The paper's Fig. 3 main panel as numbers: at each amplitude each
/// separated long cell's P* (filled, by start) relative to the small-cell
/// P_EA of that amplitude (open, at 0 with its own relative error), inside
/// the ±3 % band the paper's claim allows.
fn p_star(s: &Summary) -> Option<Figure> {
    // Each run is read against P_EA of its own engine and contact time.
    let ea: Vec<(f64, f64, f64, f64)> = s.amplitudes.iter().filter_map(|a| Some((a.amplitude_d, a.p_ea_pa?, a.p_ea_err_pa?, a.contact_time_s))).collect();
    if ea.is_empty() {
        return None;
    }
    let (lo, hi) = ea.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), e| (l.min(e.0), h.max(e.0)));
    let (lo, hi) = (lo - 0.1, hi + 0.1);
    let mut series = Vec::new();
    for (y, label) in [(3.0, "±3 % (the paper's bound)"), (-3.0, "")] {
        series.push(Series::Line { label: label.into(), xy: vec![(lo, y), (hi, y)], color: 6, dashed: true });
    }
    let zero: Vec<(f64, f64)> = ea.iter().map(|e| (e.0, 0.0)).collect();
    let zero_err: Vec<f64> = ea.iter().map(|e| 100.0 * e.2 / e.1).collect();
    series.push(Series::Points { label: "P_EA (small cells, equal areas)".into(), xy: zero, yerr: Some(zero_err), color: 0, filled: false });
    let ea_at = |a: f64, tc: f64| ea.iter().find(|e| (e.0 - a).abs() < 1e-9 && (e.3 - tc).abs() < 1e-12).map(|e| e.1);
    let at_ref = reference_runs_every_tc(s);
    for (k, start) in ["slab-near", "random", "slab-off"].into_iter().enumerate() {
        let mine: Vec<&&LongRun> = at_ref.iter().filter(|r| r.start.as_deref() == Some(start)).collect();
        // Starts side by side, so that runs at one amplitude do not hide each other.
        let (xy, err) = points(&mine, |r| {
            let q = ea_at(r.amplitude_d, r.contact_time_s);
            let rel = |x: Option<f64>| Some(100.0 * x? / q?);
            (r.amplitude_d + 0.012 * (k as f64 - 1.0), r.p_star_pa.and_then(|p| rel(Some(p - q?))), rel(r.p_star_err_breathing_pa.or(r.p_star_err_pa)))
        });
        if !xy.is_empty() {
            series.push(Series::Points { label: format!("P* (long cell, {start} start)"), xy, yerr: Some(err), color: k + 1, filled: true });
        }
    }
    Some(Figure::single(Panel {
        title: "Coexistence pressure against equal areas, per amplitude".into(),
        x_label: "amplitude A / d".into(),
        y_label: "P*/P_EA − 1 (%)".into(),
        x_range: Some((lo, hi)),
        // Head room for the legend above the band.
        y_range: Some((-6.0, 9.0)),
        series,
        ..Panel::default()
    }))
}

fn sizes(s: &Summary) -> Option<Figure> {
    let rows = &s.sizes;
    if rows.is_empty() {
        return None;
    }
    let mut series = Vec::new();
    for (i, (phi, at)) in sizes_by_phi(rows).into_iter().enumerate() {
        let xy: Vec<(f64, f64)> = at.iter().map(|q| (q.0, q.1)).collect();
        let err: Vec<f64> = at.iter().map(|q| q.2).collect();
        let color = (i + 1) % plot::PALETTE.len();
        series.push(Series::Line { label: String::new(), xy: xy.clone(), color, dashed: false });
        series.push(Series::Points { label: format!("φ̄ = {phi:.3}"), xy, yerr: Some(err), color, filled: true });
    }
    let lengths: Vec<f64> = rows.iter().filter_map(|r| r.length_d).collect();
    let (lo, hi): (f64, f64) = lengths.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &l| (a.min(l), b.max(l)));
    let ps: Vec<f64> = rows.iter().filter_map(|r| r.p_pa).chain(s.p_ea_pa).collect();
    let (y_lo, y_hi) = ps.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &p| (a.min(p), b.max(p)));
    if let Some(p) = s.p_ea_pa {
        series.push(Series::Line { label: format!("tie line P_EA = {p:.2} Pa (small cells)"), xy: vec![(lo, p), (hi, p)], color: 6, dashed: true });
    }
    Some(Figure::single(Panel {
        title: "Size series: pressure against cell length at fixed mean density".into(),
        x_label: "cell length L / d".into(),
        y_label: "P (Pa)".into(),
        x_range: Some((0.0, 1.1 * hi)),
        // Head room for the legend above the highest point.
        y_range: Some((y_lo - 0.05 * (y_hi - y_lo), y_hi + 0.45 * (y_hi - y_lo))),
        series,
        ..Panel::default()
    }))
}

/// Draws the figures the summary has data for into DIR (replacing old
/// ones); returns the relative paths written.
pub fn write(dir: &Path, s: &Summary) -> Result<Vec<&'static str>> {
    let mut out = Vec::new();
    for (rel, fig) in [(PHASE_DIAGRAM, phase_diagram(s)), (P_STAR, p_star(s)), (SIZES, sizes(s))] {
        let path = dir.join(rel);
        match fig {
            Some(f) => {
                plot::render(&f, &path, true)?;
                out.push(rel);
            }
            None => {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed() -> Summary {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reproduction/paper-amplitudes/summary.json");
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    fn points<'a>(f: &'a Figure, prefix: &str) -> Vec<&'a (f64, f64)> {
        f.panels[0]
            .series
            .iter()
            .filter_map(|s| match s {
                Series::Points { label, xy, .. } if label.starts_with(prefix) => Some(xy),
                _ => None,
            })
            .flatten()
            .collect()
    }

    /// Two amplitude rows at A = 2.1 d (the event engine and the soft cell at
    /// t_c 2e-5 s): every run is drawn against P_EA of its own contact time.
    #[test]
    fn each_long_cell_is_drawn_against_p_ea_of_its_own_contact_time() {
        let s = committed();
        let f = p_star(&s).unwrap();
        let ea = |a: f64, tc: f64| s.amplitudes.iter().find(|r| (r.amplitude_d - a).abs() < 1e-9 && (r.contact_time_s - tc).abs() < 1e-12).and_then(|r| r.p_ea_pa).unwrap();
        let drawn = points(&f, "P* (long cell, random");
        let at_ref = s.long_runs.iter().filter(|r| r.separated && (r.restitution - 0.8).abs() < 1e-9 && r.start.as_deref() == Some("random"));
        let mut n = 0;
        for r in at_ref {
            let want = 100.0 * (r.p_star_pa.unwrap() / ea(r.amplitude_d, r.contact_time_s) - 1.0);
            assert!(drawn.iter().any(|p| (p.0 - r.amplitude_d).abs() < 0.05 && (p.1 - want).abs() < 1e-9), "task {}: {want} not among {drawn:?}", r.task);
            n += 1;
        }
        assert_eq!(n, drawn.len());
    }

    /// The phase diagram's long-cell points are the binodals' own (ε 0.8, the
    /// protocol's contact time), flat bulks apart from the rest.
    #[test]
    fn the_phase_diagram_shows_only_cells_of_the_binodals_eps_and_contact_time() {
        let s = committed();
        let f = phase_diagram(&s).unwrap();
        let flat_gas = points(&f, "long-cell gas plateau (flat");
        let used = s.long_runs.iter().filter(|r| r.separated && (r.restitution - 0.8).abs() < 1e-9 && r.contact_time_s == 0.0 && r.gas_thermal_plateau.unwrap_or(true) && r.phi_gas.is_some());
        assert_eq!(flat_gas.len(), used.count());
        // The ε 0.65 cells' gas (φ_g ≈ 0.013 at A 2.8 d) is not drawn.
        let all: Vec<&(f64, f64)> = points(&f, "long-cell");
        assert!(all.iter().all(|p| p.1 > 0.014), "{all:?}");
    }
}
