//! The analyzers' figures, from their typed results: `granlog analyze
//! ... --plot` renders them (report::plot), so the CLI only chooses the file.

use super::plot::{Figure, Panel, Series, fmt_value};
use crate::analysis::coexistence::{Coexistence, Lever};
use crate::analysis::correlate::Correlation;
use crate::analysis::eos::EosTable;
use crate::analysis::long::LongRun;
use crate::analysis::maxwell::{MaxwellResult, SmoothEos};
use crate::analysis::sizes::SizePoint;
use crate::analysis::work::Work;

/// An EOS table as points with their standard errors.
pub fn eos_points_series(t: &EosTable, label: &str, color: usize) -> Series {
    Series::Points {
        label: label.into(),
        xy: t.v.iter().cloned().zip(t.p.iter().cloned()).collect(),
        yerr: t.p_err.clone(),
        color,
        filled: true,
    }
}

/// Pulls (P − P_fit)/P_err of the points against the smooth curve.
pub fn residual_panel(r: &MaxwellResult) -> Panel {
    let xy: Vec<(f64, f64)> = r.residuals.iter().map(|q| (q.v, q.pull)).collect();
    let (lo, hi) = (r.eos.v_min, r.eos.v_max);
    Panel {
        title: format!("Residuals: χ²/dof = {}", fmt_value(r.chi2_per_dof)),
        x_label: "v = 1/φ".into(),
        y_label: "(P − P_fit)/P_err".into(),
        x_log: hi / lo > 8.0,
        series: vec![
            Series::Line { label: "±2".into(), xy: vec![(lo, 2.0), (hi, 2.0)], color: 7, dashed: true },
            Series::Line { label: String::new(), xy: vec![(lo, -2.0), (hi, -2.0)], color: 7, dashed: true },
            Series::Line { label: String::new(), xy: vec![(lo, 0.0), (hi, 0.0)], color: 6, dashed: false },
            Series::Points { label: "points".into(), xy, yerr: None, color: 0, filled: true },
        ],
        ..Panel::default()
    }
}

pub fn maxwell_panel(t: &EosTable, r: &MaxwellResult) -> Panel {
    let c = &r.value;
    let e = &r.eos;
    let n = 200;
    let area: Vec<(f64, f64)> = (0..=n)
        .map(|k| (c.v_liquid.ln() + (c.v_gas.ln() - c.v_liquid.ln()) * k as f64 / n as f64).exp())
        .map(|v| (v, e.p(v)))
        .collect();
    Panel {
        title: "Equal-areas construction in v".into(),
        x_label: "v = 1/φ".into(),
        y_label: "P (Pa)".into(),
        x_log: t.v.last().unwrap_or(&1.0) / t.v.first().unwrap_or(&1.0) > 8.0,
        series: vec![
            Series::Fill { label: "equal areas".into(), xy: area, baseline: c.p_coex, color: 5 },
            eos_points_series(t, "EOS points", 0),
            Series::Line { label: format!("smooth fit ({})", e.label()), xy: e.curve(500), color: 0, dashed: false },
            Series::Line {
                label: format!("P_EA = {} Pa", fmt_value(c.p_coex)),
                xy: vec![(c.v_liquid, c.p_coex), (c.v_gas, c.p_coex)],
                color: 1,
                dashed: true,
            },
            Series::Points {
                label: format!("binodals φ_l = {:.4}, φ_g = {:.4}", 1.0 / c.v_liquid, 1.0 / c.v_gas),
                xy: vec![(c.v_liquid, c.p_coex), (c.v_gas, c.p_coex)],
                yerr: None,
                color: 1,
                filled: true,
            },
            Series::Points {
                label: "spinodals (dP/dv = 0)".into(),
                xy: vec![(c.v_spinodal_liquid, c.p_spinodal_liquid), (c.v_spinodal_gas, c.p_spinodal_gas)],
                yerr: None,
                color: 2,
                filled: false,
            },
        ],
        ..Panel::default()
    }
}

/// The long cells' density and pressure profiles.
/// Density and kinetic temperature seen from the interface (s > 0 into the
/// gas), with each phase's bulk region as chosen: the evidence for where
/// the plateaus are read.
pub fn interface_frame_figure(cs: &[Coexistence]) -> Figure {
    let (mut dens, mut zoom, mut temp) = (Vec::new(), Vec::new(), Vec::new());
    let mut phi_g_max = 0.0f64;
    for (i, c) in cs.iter().enumerate() {
        let f = &c.interface_frame;
        let lab = format!("φ̄ = {:.4}", c.phi_mean);
        let enough = |n: &usize, all: &[usize]| *n * 2 >= all.iter().copied().max().unwrap_or(0);
        let xy_phi: Vec<(f64, f64)> =
            f.s_fine_d.iter().zip(&f.phi).zip(&f.phi_windows).filter(|(_, n)| enough(n, &f.phi_windows)).map(|((s, p), _)| (*s, *p)).collect();
        if c.phi_gas_plateau.value.is_finite() {
            phi_g_max = phi_g_max.max(2.5 * c.phi_gas_plateau.value);
        }
        dens.push(Series::Line { label: lab.clone(), xy: xy_phi.clone(), color: i, dashed: false });
        zoom.push(Series::Line { label: lab.clone(), xy: xy_phi.into_iter().filter(|p| p.0 > 0.0).collect(), color: i, dashed: false });
        // T_x over each phase's plateau value; the plateau itself dashed at 1.
        let d = c.diameter_m;
        for (side, gas, name) in [(&c.bulk.gas, true, "gas"), (&c.bulk.liquid, false, "liquid")] {
            let Some(t) = side.filter(|t| t.reached && t.t_x_j > 0.0) else { continue };
            let xy: Vec<(f64, f64)> = f
                .s_coarse_d
                .iter()
                .zip(&f.t_x_j)
                .zip(&f.t_windows)
                .filter(|((s, _), n)| enough(n, &f.t_windows) && (**s > 0.0) == gas)
                .map(|((s, v), _)| (*s, v / t.t_x_j))
                .collect();
            temp.push(Series::Line { label: format!("{name}, {lab}"), xy, color: i, dashed: false });
            let sign = if gas { 1.0 } else { -1.0 };
            let (a, b) = (sign * t.from_interface_m / d, sign * (t.from_interface_m + t.length_m) / d);
            temp.push(Series::Line { label: format!("{name} bulk, {lab}"), xy: vec![(a.min(b), 1.0), (a.max(b), 1.0)], color: i, dashed: true });
        }
    }
    Figure {
        panels: vec![
            Panel { title: "Volume fraction from the interface (s > 0: gas)".into(), x_label: "s / d".into(), y_label: "φ(s)".into(), series: dens, ..Panel::default() },
            Panel {
                title: "The gas side".into(),
                x_label: "s / d".into(),
                y_label: "φ(s)".into(),
                series: zoom,
                y_range: (phi_g_max > 0.0).then_some((0.0, phi_g_max)),
                ..Panel::default()
            },
            Panel {
                title: "Kinetic temperature T_x = P_xx,kin v_p / φ over its bulk value; dashed: the bulk regions".into(),
                x_label: "s / d".into(),
                y_label: "T_x / T_x,bulk".into(),
                series: temp,
                y_range: Some((0.0, 1.6)),
                ..Panel::default()
            },
        ],
        width: 1000,
        height: 420,
    }
}

pub fn profile_figure(lr: &[LongRun]) -> Figure {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for (i, r) in lr.iter().enumerate() {
        let d = r.meta.diameter_m;
        let p = &r.profiles;
        let lab = format!("φ = {:.4}", r.meta.volume_fraction);
        top.push(Series::Line { label: lab.clone(), xy: p.fine_centers_m.iter().map(|x| x / d).zip(p.fine_phi.iter().cloned()).collect(), color: i, dashed: false });
        bottom.push(Series::Points {
            label: format!("Pxx, {lab}"),
            xy: p.coarse_centers_m.iter().map(|x| x / d).zip(p.pxx_pa.iter().cloned()).collect(),
            yerr: Some(p.pxx_err_pa.clone()),
            color: i,
            filled: true,
        });
        bottom.push(Series::Line {
            label: format!("P = (Pxx+Pyy)/2, {lab}"),
            xy: p.coarse_centers_m.iter().map(|x| x / d).zip(p.p_pa.iter().cloned()).collect(),
            color: i,
            dashed: true,
        });
    }
    Figure {
        panels: vec![
            Panel { title: "Density profile (time average)".into(), x_label: "x / d".into(), y_label: "volume fraction φ(x)".into(), series: top, ..Panel::default() },
            Panel { title: "Pressure profile, 5 d bins".into(), x_label: "x / d".into(), y_label: "pressure (Pa)".into(), series: bottom, ..Panel::default() },
        ],
        width: 1000,
        height: 560,
    }
}

/// Equal areas on the EOS and the fit's residuals (`analyze maxwell`).
pub fn maxwell(t: &EosTable, r: &MaxwellResult) -> Figure {
    Figure { panels: vec![maxwell_panel(t, r), residual_panel(r)], width: 1000, height: 1000 }
}

/// The pooled EOS and its smooth fit (`analyze eos`); `length_d` titles it.
pub fn eos(t: &EosTable, length_d: f64) -> Figure {
        let mut series = vec![eos_points_series(t, "small cell, mean ± s.e.", 0)];
        if let Ok(fit) = SmoothEos::fit(&t.v, &t.p, t.p_err.as_deref()) {
            series.push(Series::Line { label: format!("smooth fit ({})", fit.label()), xy: fit.curve(400), color: 1, dashed: false });
        }
        let x_log = t.v.last().unwrap_or(&1.0) / t.v.first().unwrap_or(&1.0) > 8.0;
        let panel = Panel {
            title: format!("Equation of state, L = {:.0} d", length_d),
            x_label: "v = 1/φ (volume per particle / particle volume)".into(),
            y_label: "P = (Pxx + Pyy)/2 (Pa)".into(),
            x_log,
            series,
            ..Panel::default()
        };
    Figure::single(panel)
}

/// Liquid fraction against mean density with the lever-rule fit (`analyze lever`).
pub fn lever(l: &Lever) -> Figure {
        let lo = l.phi_gas.min(l.phi_liquid);
        let hi = l.phi_gas.max(l.phi_liquid);
        let line: Vec<(f64, f64)> =
            (0..=50).map(|k| lo + (hi - lo) * k as f64 / 50.0).map(|x| (x, l.fit.intercept + l.fit.slope * x)).collect();
        let panel = Panel {
            title: "Lever rule".into(),
            x_label: "mean volume fraction φ".into(),
            y_label: "liquid fraction f_l".into(),
            series: vec![
                Series::Points {
                    label: "long cell".into(),
                    xy: l.points.iter().map(|p| (p.phi_mean, p.f_liquid)).collect(),
                    yerr: Some(l.points.iter().map(|p| p.f_liquid_err).collect()),
                    color: 0,
                    filled: true,
                },
                Series::Line { label: format!("linear fit, R² = {:.4}", l.fit.r_squared), xy: line, color: 1, dashed: true },
                Series::Points {
                    label: format!("φ_g = {:.4}, φ_l = {:.4}", l.phi_gas, l.phi_liquid),
                    xy: vec![(l.phi_gas, 0.0), (l.phi_liquid, 1.0)],
                    yerr: None,
                    color: 2,
                    filled: false,
                },
            ],
            ..Panel::default()
        };
    Figure::single(panel)
}

/// Per-phase (v, P) blocks over the small-cell EOS (`analyze phases`, the paper's Fig. 4).
pub fn phases(r: &LongRun, fit: Option<&(EosTable, SmoothEos)>, periods: usize) -> Figure {
        let mut series = Vec::new();
        if let Some((et, e)) = fit {
            series.push(eos_points_series(et, "small cell P(v)", 7));
            series.push(Series::Line { label: "smooth fit".into(), xy: e.curve(400), color: 7, dashed: false });
        }
        series.push(Series::Points {
            label: "liquid phase".into(),
            xy: r.blocks.iter().map(|b| (b.v_liquid, b.p_liquid_pa)).collect(),
            yerr: None,
            color: 0,
            filled: true,
        });
        series.push(Series::Points {
            label: "gas phase".into(),
            xy: r.blocks.iter().map(|b| (b.v_gas, b.p_gas_pa)).collect(),
            yerr: None,
            color: 1,
            filled: false,
        });
        let panel = Panel {
            title: format!("Per-phase pressure, {}-period averages", periods),
            x_label: "v = 1/φ".into(),
            y_label: "P (Pa)".into(),
            x_log: true,
            series,
            ..Panel::default()
        };
    Figure::single(panel)
}

/// The pressure–interface cross-correlation with both autocorrelations (`analyze correlate`).
pub fn correlate(c: &Correlation) -> Figure {
        let k0 = c.lags_s.len() / 2;
        let panel = Panel {
            title: "Pressure fluctuation vs interface displacement".into(),
            x_label: "lag τ (s)".into(),
            y_label: "correlation".into(),
            y_range: Some((-1.05, 1.05)),
            series: vec![
                Series::Line { label: "C(τ) = <𝒫(t) δℓ(t+τ)>/(σ σ)".replace('𝒫', "P'"), xy: c.lags_s.iter().cloned().zip(c.c.iter().cloned()).collect(), color: 0, dashed: false },
                Series::Line { label: "pressure autocorrelation".into(), xy: c.lags_s[k0..].iter().cloned().zip(c.acf_pressure.iter().cloned()).collect(), color: 1, dashed: true },
                Series::Line { label: "interface autocorrelation".into(), xy: c.lags_s[k0..].iter().cloned().zip(c.acf_interface.iter().cloned()).collect(), color: 2, dashed: true },
                Series::Points { label: format!("peak {:+.3} at {:+.3e} s", c.peak, c.peak_lag_s), xy: vec![(c.peak_lag_s, c.peak)], yerr: None, color: 6, filled: false },
            ],
            ..Panel::default()
        };
    Figure::single(panel)
}

/// The measured distribution of P' against the work model's (`analyze work`).
pub fn work(w: &Work) -> Figure {
        let width = if w.histogram.len() > 1 { w.histogram[1].p_fluct_pa - w.histogram[0].p_fluct_pa } else { 1.0 };
        let lo = w.histogram.first().map_or(-1.0, |h| h.p_fluct_pa - width / 2.0);
        let hi = w.histogram.last().map_or(1.0, |h| h.p_fluct_pa + width / 2.0);
        let pred_var = w.effective_temperature_j / (2.0 * w.stiffness_j_per_pa2);
        let curve: Vec<(f64, f64)> = (0..=200)
            .map(|k| lo + (hi - lo) * k as f64 / 200.0)
            .map(|x| (x, (-w.stiffness_j_per_pa2 * x * x / w.effective_temperature_j).exp() / (2.0 * std::f64::consts::PI * pred_var).sqrt()))
            .collect();
        let panel = Panel {
            title: "Pressure fluctuations and the work model".into(),
            x_label: "P' = P - P* (Pa)".into(),
            y_label: "probability density (1/Pa)".into(),
            series: vec![
                Series::Bars { label: format!("measured, {} windows", w.samples), bars: w.histogram.iter().map(|h| (h.p_fluct_pa - width / 2.0, h.p_fluct_pa + width / 2.0, h.density_per_pa)).collect(), color: 0 },
                Series::Line { label: "exp(-W_tot/Θ), Θ = 2<W_tot>".into(), xy: curve, color: 1, dashed: false },
            ],
            ..Panel::default()
        };
    Figure::single(panel)
}

/// P against cell size at each mean density (`analyze sizes`).
pub fn sizes(pts: &[SizePoint]) -> Figure {
        let mut phis: Vec<f64> = pts.iter().map(|s| s.point.phi).collect();
        phis.dedup_by(|a, b| (*a - *b).abs() <= 0.02 * *b);
        let series = phis
            .iter()
            .enumerate()
            .map(|(i, phi)| {
                let g: Vec<_> = pts.iter().filter(|s| (s.point.phi - phi).abs() <= 0.02 * phi).collect();
                Series::Points {
                    label: format!("φ = {phi:.4}"),
                    xy: g.iter().map(|s| (s.l_d, s.point.p)).collect(),
                    yerr: Some(g.iter().map(|s| s.point.p_err).collect()),
                    color: i,
                    filled: true,
                }
            })
            .collect();
        let panel = Panel {
            title: "Pressure against cell size".into(),
            x_label: "cell side L / d".into(),
            y_label: "P (Pa)".into(),
            series,
            ..Panel::default()
        };
    Figure::single(panel)
}
