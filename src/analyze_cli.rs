//! `granlog analyze <sub>`: the replay analyzers on the command line.
//! Results go to stdout (a table, or JSON with --json), files only where
//! asked (--output, --plot), never overwritten without --force.

use anyhow::Context;
use clap::{Args, Subcommand};
use granlog::analysis::coexistence::{Classify, Coexistence, Estimate, coexistence, lever_runs, pooled_json};
use granlog::analysis::eos::{EosTable, RunPressure, check_consistent, pool, read_run, to_table};
use granlog::analysis::long::{LongOptions, LongRun, read_long};
use granlog::analysis::maxwell::{EosMethod, MaxwellOptions, MaxwellResult, SmoothEos, maxwell, maxwell_with};
use granlog::analysis::runs::check_distinct;
use granlog::analysis::{compare, correlate, par_map, phases, sizes, work};
use granlog::report::plot::{Figure, Panel, Series, fmt_value, render};
use std::path::{Path, PathBuf};

#[derive(Args, Debug, Clone)]
pub struct SkipArg {
    /// Transient to skip, s (default: 10 drive periods).
    #[arg(long, value_name = "S")]
    pub skip: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct LongArgs {
    #[command(flatten)]
    pub skip: SkipArg,
    /// Distance from the interface left out of the bulk phases, in d (default max(2w, 10 d)).
    #[arg(long, value_name = "D")]
    pub margin: Option<f64>,
    /// Distance from the end walls left out of the bulk phases, in d.
    #[arg(long, value_name = "D", default_value_t = 5.0)]
    pub wall_margin: f64,
}

impl LongArgs {
    fn options(&self, block_windows: usize) -> LongOptions {
        LongOptions { skip: self.skip.skip, margin_d: self.margin, wall_margin_d: self.wall_margin, block_windows, keep_without_interface: false }
    }

    /// For the analyzers that classify runs before pooling: a run without
    /// any single-interface window is kept, to be listed as homogeneous.
    fn pooling_options(&self) -> LongOptions {
        LongOptions { keep_without_interface: true, ..self.options(5) }
    }
}

/// The criterion that calls a long-cell run separated (docs/analysis.md: `coexistence`).
#[derive(Args, Debug, Clone)]
pub struct ClassifyArgs {
    /// Least fraction of windows with one converged interface for a separated run.
    #[arg(long, value_name = "F", default_value_t = 0.7)]
    pub min_interface_fraction: f64,
    /// Least plateau contrast phi_l/phi_g for a separated run.
    #[arg(long, value_name = "C", default_value_t = 2.5)]
    pub min_contrast: f64,
}

impl ClassifyArgs {
    fn classified(&self, lr: &[LongRun], wall_margin: f64) -> Vec<Coexistence> {
        let k = Classify { min_single_interface_fraction: self.min_interface_fraction, min_plateau_contrast: self.min_contrast };
        lr.iter()
            .map(|r| {
                let mut c = coexistence(r, wall_margin);
                c.classify(&k);
                c
            })
            .collect()
    }
}

#[derive(Subcommand, Debug)]
pub enum AnalyzeCommand {
    /// Equation of state P(v) from small-cell runs (pooled over seeds).
    Eos {
        #[arg(required = true, value_name = "RUN.mcap")]
        runs: Vec<PathBuf>,
        /// CSV with columns v, phi, P, P_err, T, n_runs, periods, P_err_seeds, P_err_blocks, tau_windows.
        #[arg(long, short, value_name = "eos.csv")]
        output: PathBuf,
        #[arg(long, value_name = "eos.png")]
        plot: Option<PathBuf>,
        #[command(flatten)]
        skip: SkipArg,
        #[arg(long)]
        force: bool,
    },
    /// Equal-areas construction on an EOS table (columns v, P, optional P_err).
    Maxwell {
        #[arg(value_name = "EOS.csv")]
        eos: PathBuf,
        #[arg(long)]
        json: bool,
        #[arg(long, value_name = "maxwell.png")]
        plot: Option<PathBuf>,
        /// Posterior curves (gp) or bootstrap replicates (chebyshev) for the errors.
        #[arg(long, default_value_t = 200)]
        bootstrap: usize,
        /// Smoothing of P(v): gp (Gaussian process, the default) or chebyshev (the older series fit).
        #[arg(long, value_enum, default_value = "gp")]
        method: MethodArg,
        /// Print the N densities whose new runs would most reduce σ(P_EA) (JSON: suggest_phi).
        #[arg(long, value_name = "N", default_value_t = 0)]
        suggest: usize,
        #[arg(long)]
        force: bool,
    },
    /// Binodals, P*, interface and liquid fraction of long-cell runs.
    Coexistence {
        #[arg(required = true, value_name = "LONG.mcap")]
        runs: Vec<PathBuf>,
        #[arg(long)]
        json: bool,
        #[arg(long, value_name = "profile.png")]
        plot: Option<PathBuf>,
        #[command(flatten)]
        long: LongArgs,
        #[command(flatten)]
        classify: ClassifyArgs,
        #[arg(long)]
        force: bool,
    },
    /// Lever rule: linear fit of the liquid fraction against mean density.
    Lever {
        #[arg(required = true, value_name = "LONG.mcap")]
        runs: Vec<PathBuf>,
        #[arg(long)]
        json: bool,
        #[arg(long, value_name = "lever.png")]
        plot: Option<PathBuf>,
        #[command(flatten)]
        long: LongArgs,
        #[command(flatten)]
        classify: ClassifyArgs,
        #[arg(long)]
        force: bool,
    },
    /// Per-phase time series v_l, P_l, v_g, P_g (the paper's Fig. 4).
    Phases {
        #[arg(value_name = "LONG.mcap")]
        run: PathBuf,
        #[arg(long, short, value_name = "phases.csv")]
        output: PathBuf,
        /// Small-cell EOS: adds each point's distance from the curve.
        #[arg(long, value_name = "eos.csv")]
        eos: Option<PathBuf>,
        #[arg(long, value_name = "phases.png")]
        plot: Option<PathBuf>,
        /// Drive periods (windows) per averaged point.
        #[arg(long, default_value_t = 5)]
        periods: usize,
        #[command(flatten)]
        long: LongArgs,
        #[arg(long)]
        force: bool,
    },
    /// Cross-correlation of pressure fluctuations and interface displacement.
    Correlate {
        #[arg(value_name = "LONG.mcap")]
        run: PathBuf,
        #[arg(long)]
        json: bool,
        #[arg(long, value_name = "corr.png")]
        plot: Option<PathBuf>,
        /// Largest lag, s (default a quarter of the series).
        #[arg(long, value_name = "S")]
        max_lag: Option<f64>,
        /// Phase-randomised surrogates for the p-value of the peak (0: skip).
        #[arg(long, value_name = "N", default_value_t = correlate::DEFAULT_SURROGATES)]
        surrogates: usize,
        #[command(flatten)]
        long: LongArgs,
        #[arg(long)]
        force: bool,
    },
    /// Work model W_tot = ½(g_l N_l + g_g N_g) 𝒫² against the measured 𝒫 distribution.
    Work {
        #[arg(value_name = "LONG.mcap")]
        run: PathBuf,
        #[arg(long, value_name = "eos.csv")]
        eos: PathBuf,
        #[arg(long)]
        json: bool,
        #[arg(long, value_name = "work.png")]
        plot: Option<PathBuf>,
        /// Histogram bins.
        #[arg(long, default_value_t = 15)]
        bins: usize,
        #[command(flatten)]
        long: LongArgs,
        #[arg(long)]
        force: bool,
    },
    /// P_EA against P*, and the binodals predicted against measured.
    Compare {
        #[arg(value_name = "EOS.csv")]
        eos: PathBuf,
        #[arg(required = true, value_name = "LONG.mcap")]
        runs: Vec<PathBuf>,
        #[arg(long)]
        json: bool,
        #[arg(long, default_value_t = 200)]
        bootstrap: usize,
        #[command(flatten)]
        long: LongArgs,
        #[command(flatten)]
        classify: ClassifyArgs,
    },
    /// P against cell size L at fixed mean density.
    Sizes {
        #[arg(required = true, value_name = "RUN.mcap")]
        runs: Vec<PathBuf>,
        #[arg(long)]
        json: bool,
        /// CSV with columns L_d, v, phi, P, P_err, n_runs, periods, rel_to_largest, rel_to_largest_err.
        #[arg(long, short, value_name = "sizes.csv")]
        output: Option<PathBuf>,
        #[arg(long, value_name = "sizes.png")]
        plot: Option<PathBuf>,
        #[command(flatten)]
        skip: SkipArg,
        #[arg(long)]
        force: bool,
    },
}

fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

fn check_outputs(paths: &[Option<&PathBuf>], force: bool) -> anyhow::Result<()> {
    for p in paths.iter().flatten() {
        granlog::report::check_output(p, force)?;
    }
    Ok(())
}

fn pm(e: &Estimate) -> String {
    format!("{:.6e} ± {:.2e}", e.value, e.err)
}

fn read_longs(paths: &[PathBuf], opts: &LongOptions) -> anyhow::Result<Vec<LongRun>> {
    Ok(par_map(paths, |p| read_long(p, opts))?)
}

fn eos_fit(path: &Path) -> anyhow::Result<(EosTable, SmoothEos)> {
    let t = EosTable::read(path)?;
    let e = SmoothEos::fit(&t.v, &t.p, t.p_err.as_deref()).with_context(|| format!("fitting the EOS in {}", path.display()))?;
    Ok((t, e))
}

fn eos_points_series(t: &EosTable, label: &str, color: usize) -> Series {
    Series::Points {
        label: label.into(),
        xy: t.v.iter().cloned().zip(t.p.iter().cloned()).collect(),
        yerr: t.p_err.clone(),
        color,
        filled: true,
    }
}

pub fn run(cmd: &AnalyzeCommand) -> anyhow::Result<()> {
    match cmd {
        AnalyzeCommand::Eos { runs, output, plot, skip, force } => {
            check_outputs(&[Some(output), plot.as_ref()], *force)?;
            check_distinct(runs)?;
            let rs: Vec<RunPressure> = par_map(runs, |p| read_run(p, skip.skip))?;
            check_consistent(&rs, false)?;
            let pts = pool(&rs, 1e-6);
            let table = to_table(&pts);
            table.write(output, *force)?;
            println!(
                "{:>10} {:>9} {:>13} {:>11} {:>12} {:>6} {:>8} {:>11} {:>11} {:>7}",
                "v", "phi", "P_Pa", "P_err_Pa", "T_J", "runs", "periods", "err_seeds", "err_blocks", "tau"
            );
            for p in &pts {
                println!(
                    "{:>10.4} {:>9.5} {:>13.6e} {:>11.3e} {:>12.4e} {:>6} {:>8.0} {:>11.3e} {:>11.3e} {:>7.2}",
                    p.v, p.phi, p.p, p.p_err, p.t, p.n_runs, p.periods, p.p_err_seeds, p.p_err_blocks, p.tau_windows
                );
            }
            eprintln!("granlog: wrote {} ({} points from {} runs)", output.display(), pts.len(), rs.len());
            if let Some(plot) = plot {
                let t = EosTable::from_table(output, &table)?;
                let mut series = vec![eos_points_series(&t, "small cell, mean ± s.e.", 0)];
                if let Ok(fit) = SmoothEos::fit(&t.v, &t.p, t.p_err.as_deref()) {
                    series.push(Series::Line { label: format!("smooth fit ({})", fit.label()), xy: fit.curve(400), color: 1, dashed: false });
                }
                let x_log = t.v.last().unwrap_or(&1.0) / t.v.first().unwrap_or(&1.0) > 8.0;
                let panel = Panel {
                    title: format!("Equation of state, L = {:.0} d", rs[0].meta.length_d()),
                    x_label: "v = 1/φ (volume per particle / particle volume)".into(),
                    y_label: "P = (Pxx + Pyy)/2 (Pa)".into(),
                    x_log,
                    series,
                    ..Panel::default()
                };
                render(&Figure::single(panel), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Maxwell { eos, json, plot, bootstrap, method, suggest, force } => {
            check_outputs(&[plot.as_ref()], *force)?;
            let t = EosTable::read(eos)?;
            let opts = MaxwellOptions { method: method.into(), samples: *bootstrap, seed: 1, suggest: *suggest };
            let r = maxwell_with(&t.v, &t.p, t.p_err.as_deref(), opts).with_context(|| format!("{}", eos.display()))?;
            if *json {
                print_json(&r.to_json())?;
            } else {
                print_maxwell(&r);
            }
            if let Some(plot) = plot {
                let mut fig = Figure { panels: vec![maxwell_panel(&t, &r), residual_panel(&r)], width: 1000, height: 1000 };
                fig.height = 1000;
                render(&fig, plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Coexistence { runs, json, plot, long, classify, force } => {
            check_outputs(&[plot.as_ref()], *force)?;
            check_distinct(runs)?;
            let lr = read_longs(runs, &long.pooling_options())?;
            let cs = classify.classified(&lr, long.wall_margin);
            if *json {
                print_json(&serde_json::json!({
                    "runs": cs.iter().map(|c| c.to_json()).collect::<Vec<_>>(),
                    "pooled": pooled_json(&cs),
                }))?;
            } else {
                for c in &cs {
                    println!("{}  (mean phi {:.4}, start {}, {} windows)", c.path, c.phi_mean, c.placement, c.windows);
                    println!("  phi_liquid  plateau {}   tanh {}", pm(&c.phi_liquid_plateau), pm(&c.phi_liquid_tanh));
                    println!("  phi_gas     plateau {}   tanh {}", pm(&c.phi_gas_plateau), pm(&c.phi_gas_tanh));
                    println!("  P*          {} Pa  (liquid {}, gas {})", pm(&c.p_star), pm(&c.p_liquid), pm(&c.p_gas));
                    println!("  interface   {:.6e} m ± {:.2e} m (std), width {:.3e} m", c.interface_mean_m, c.interface_std_m, c.interface_width_m);
                    println!("  f_liquid    {}", pm(&c.f_liquid));
                    println!("  Pxx flatness: max rel. deviation {:.4} (bin rel. error {:.4})", c.pxx_max_rel_dev, c.pxx_bin_rel_err);
                    println!("  {}", c.classification_reason);
                }
                let n_sep = cs.iter().filter(|c| c.separated).count();
                println!("pooled values use the {n_sep} separated of {} runs", cs.len());
            }
            if let Some(plot) = plot {
                render(&profile_figure(&lr), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Lever { runs, json, plot, long, classify, force } => {
            check_outputs(&[plot.as_ref()], *force)?;
            check_distinct(runs)?;
            let lr = read_longs(runs, &long.pooling_options())?;
            let l = lever_runs(&classify.classified(&lr, long.wall_margin))?;
            if *json {
                print_json(&l.to_json())?;
            } else {
                println!(
                    "f_l = {:.5} + {:.5} phi   (R² = {:.5}, {} runs, {}, chi2/dof {:.3})",
                    l.fit.intercept,
                    l.fit.slope,
                    l.fit.r_squared,
                    l.points.len(),
                    if l.weighted { "weighted by the f_l errors" } else { "unweighted" },
                    l.chi2_per_dof
                );
                println!("phi_gas    (f_l = 0) {:.5} ± {:.5}", l.phi_gas, l.phi_gas_err);
                println!("phi_liquid (f_l = 1) {:.5} ± {:.5}", l.phi_liquid, l.phi_liquid_err);
                for p in &l.points {
                    println!("  phi {:.5}  f_l {:.5} ± {:.5}  residual {:+.5}", p.phi_mean, p.f_liquid, p.f_liquid_err, p.residual);
                }
                for (path, phi, why) in &l.excluded {
                    println!("  excluded {path} (phi {phi:.5}): {why}");
                }
            }
            if let Some(plot) = plot {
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
                render(&Figure::single(panel), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Phases { run, output, eos, plot, periods, long, force } => {
            check_outputs(&[Some(output), plot.as_ref()], *force)?;
            let r = read_long(run, &long.options(*periods))?;
            let fit = eos.as_ref().map(|p| eos_fit(p)).transpose()?;
            let t = phases::table(&r, fit.as_ref().map(|f| &f.1));
            t.write(output, *force)?;
            eprintln!("granlog: wrote {} ({} blocks of {} periods)", output.display(), t.rows.len(), periods);
            if fit.is_some() {
                for (name, col) in [("liquid", "dev_l"), ("gas", "dev_g")] {
                    let (m, rms, n) = phases::summary(&t.column(col).unwrap_or_default());
                    println!("{name:<7} (P - P_eos(v))/P_eos: mean {m:+.4}, rms {rms:.4} over {n} blocks");
                }
            } else {
                let (ml, _, _) = phases::summary(&t.column("P_l").unwrap_or_default());
                let (mg, _, _) = phases::summary(&t.column("P_g").unwrap_or_default());
                println!("mean P_l {ml:.6e} Pa, mean P_g {mg:.6e} Pa over {} blocks", t.rows.len());
            }
            if let Some(plot) = plot {
                let mut series = Vec::new();
                if let Some((et, e)) = &fit {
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
                render(&Figure::single(panel), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Correlate { run, json, plot, max_lag, surrogates, long, force } => {
            check_outputs(&[plot.as_ref()], *force)?;
            let r = read_long(run, &long.options(5))?;
            let c = correlate::correlate_with(&r, *max_lag, *surrogates)?;
            if *json {
                print_json(&c.to_json())?;
            } else {
                println!("samples {}  (dt {:.4e} s)", c.samples, c.dt_s);
                println!("C(0)            {:+.4}", c.c_zero);
                println!("peak C          {:+.4} at lag {:+.4e} s (positive: displacement follows pressure)", c.peak, c.peak_lag_s);
                println!("tau pressure    {:.4e} s", c.tau_pressure_s);
                println!("tau interface   {:.4e} s", c.tau_interface_s);
                println!("p-value of |peak| {:.4} against {} phase-randomised surrogates of the interface series", c.p_value, c.surrogates);
            }
            if let Some(plot) = plot {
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
                render(&Figure::single(panel), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Work { run, eos, json, plot, bins, long, force } => {
            check_outputs(&[plot.as_ref()], *force)?;
            let r = read_long(run, &long.options(5))?;
            let (_, e) = eos_fit(eos)?;
            let w = work::work(&r, &e, *bins)?;
            if *json {
                print_json(&w.to_json())?;
            } else {
                println!("P*                    {:.6e} Pa", w.p_star_pa);
                println!("v_l*, v_g* (EOS at P*) {:.5}, {:.5}", w.v_liquid_star, w.v_gas_star);
                println!("g_l, g_g              {:.5e}, {:.5e} 1/Pa", w.g_liquid_per_pa, w.g_gas_per_pa);
                println!("N_l*, N_g*            {:.1}, {:.1}", w.n_liquid_star, w.n_gas_star);
                println!("W_tot = K P'^2,  K =  {:.5e} J/Pa^2", w.stiffness_j_per_pa2);
                println!("std of P'             {:.5e} Pa over {} windows", w.fluctuation_std_pa, w.samples);
                println!("<W_tot>               {:.5e} J  (effective temperature {:.5e} J)", w.mean_work_j, w.effective_temperature_j);
                println!("skewness, excess kurtosis of P'  {:+.4}, {:+.4}   chi2/bin vs exp(-W/theta) {:.3}", w.skewness, w.excess_kurtosis, w.chi2_per_bin);
                println!(
                    "dN_g/dP' predicted     {:.5e} particles/Pa  ((g_l N_l* + g_g N_g*)/(v_g* - v_l*))",
                    w.work_slope_predicted
                );
                println!(
                    "dN_g/dP' measured      {:.5e} ± {:.2e} particles/Pa  (z = {:+.2})",
                    w.work_slope_measured, w.work_slope_err, w.work_slope_z
                );
            }
            if let Some(plot) = plot {
                let width = if w.histogram.len() > 1 { w.histogram[1].0 - w.histogram[0].0 } else { 1.0 };
                let lo = w.histogram.first().map_or(-1.0, |h| h.0 - width / 2.0);
                let hi = w.histogram.last().map_or(1.0, |h| h.0 + width / 2.0);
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
                        Series::Bars { label: format!("measured, {} windows", w.samples), bars: w.histogram.iter().map(|h| (h.0 - width / 2.0, h.0 + width / 2.0, h.1)).collect(), color: 0 },
                        Series::Line { label: "exp(-W_tot/Θ), Θ = 2<W_tot>".into(), xy: curve, color: 1, dashed: false },
                    ],
                    ..Panel::default()
                };
                render(&Figure::single(panel), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
        AnalyzeCommand::Compare { eos, runs, json, bootstrap, long, classify } => {
            check_distinct(runs)?;
            let t = EosTable::read(eos)?;
            let mx = maxwell(&t.v, &t.p, t.p_err.as_deref(), *bootstrap, 1).with_context(|| format!("{}", eos.display()))?;
            let lr = read_longs(runs, &long.pooling_options())?;
            let cs = classify.classified(&lr, long.wall_margin);
            if !cs.iter().any(|c| c.separated) {
                let why: Vec<String> = cs.iter().map(|c| format!("{}: {}", c.path, c.classification_reason)).collect();
                anyhow::bail!(granlog::error::Error::Analysis(format!(
                    "none of the {} long-cell runs is separated, so there is no P* or binodal to compare ({})",
                    cs.len(),
                    why.join("; ")
                )));
            }
            let out = compare::compare(&mx, &cs);
            if *json {
                print_json(&out)?;
            } else {
                let g = |k: &str| out[k].as_f64().unwrap_or(f64::NAN);
                let ge = |k: &str, f: &str| out[k][f].as_f64().unwrap_or(f64::NAN);
                println!("P_EA (equal areas)  {:.6e} ± {:.2e} Pa", g("p_ea"), g("p_ea_err"));
                println!("P* (long cell)      {:.6e} ± {:.2e} Pa", g("p_star"), g("p_star_err"));
                println!("(P* - P_EA)/P_EA    {:+.4} ± {:.4}", g("p_rel_dev"), g("p_rel_dev_err"));
                println!("long runs pooled    {} (separated)", out["long_runs"]);
                for x in out["excluded_runs"].as_array().into_iter().flatten() {
                    println!("  excluded {}: {}", x["path"].as_str().unwrap_or("?"), x["reason"].as_str().unwrap_or("?"));
                }
                for (name, ea, ea_err, keys) in [
                    ("phi_liquid", g("phi_liquid_ea"), g("phi_liquid_ea_err"), ["phi_liquid_plateau", "phi_liquid_tanh", "phi_liquid_lever"]),
                    ("phi_gas", g("phi_gas_ea"), g("phi_gas_ea_err"), ["phi_gas_plateau", "phi_gas_tanh", "phi_gas_lever"]),
                ] {
                    println!("{name:<11} equal areas {ea:.5} ± {ea_err:.5}");
                    for k in keys {
                        if out.get(k).is_some() {
                            let rd = format!("{k}_rel_dev");
                            println!(
                                "  {:<20} {:.5} ± {:.5}   rel. dev. {:+.4} ± {:.4}",
                                k,
                                ge(k, "value"),
                                ge(k, "err"),
                                ge(&rd, "value"),
                                ge(&rd, "err")
                            );
                        }
                    }
                }
            }
            Ok(())
        }
        AnalyzeCommand::Sizes { runs, json, output, plot, skip, force } => {
            check_outputs(&[output.as_ref(), plot.as_ref()], *force)?;
            check_distinct(runs)?;
            let rs: Vec<RunPressure> = par_map(runs, |p| read_run(p, skip.skip))?;
            check_consistent(&rs, true)?;
            let pts = sizes::sizes(&rs);
            if let Some(o) = output {
                sizes::to_table(&pts).write(o, *force)?;
            }
            if *json {
                print_json(&serde_json::to_value(&pts)?)?;
            } else {
                println!("{:>8} {:>9} {:>13} {:>11} {:>6} {:>8} {:>16}", "L_d", "phi", "P_Pa", "P_err_Pa", "runs", "periods", "P/P(Lmax) - 1");
                for s in &pts {
                    println!(
                        "{:>8.1} {:>9.5} {:>13.6e} {:>11.3e} {:>6} {:>8.0} {:>+9.4} ± {:.4}",
                        s.l_d, s.point.phi, s.point.p, s.point.p_err, s.point.n_runs, s.point.periods, s.rel_to_largest, s.rel_to_largest_err
                    );
                }
            }
            if let Some(plot) = plot {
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
                render(&Figure::single(panel), plot, *force)?;
                eprintln!("granlog: wrote {}", plot.display());
            }
            Ok(())
        }
    }
}

/// `--method` of `analyze maxwell`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    Gp,
    Chebyshev,
}

impl From<&MethodArg> for EosMethod {
    fn from(m: &MethodArg) -> EosMethod {
        match m {
            MethodArg::Gp => EosMethod::Gp,
            MethodArg::Chebyshev => EosMethod::Chebyshev,
        }
    }
}

/// Pulls (P − P_fit)/P_err of the points against the smooth curve.
fn residual_panel(r: &MaxwellResult) -> Panel {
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

fn print_maxwell(r: &MaxwellResult) {
    let v = r.value.values();
    let names = [
        ("P_EA (p_coex)", "Pa"),
        ("v_liquid", ""),
        ("v_gas", ""),
        ("phi_liquid", ""),
        ("phi_gas", ""),
        ("v_spinodal_liquid", ""),
        ("v_spinodal_gas", ""),
        ("P_spinodal_liquid", "Pa"),
        ("P_spinodal_gas", "Pa"),
    ];
    for (k, (n, u)) in names.iter().enumerate() {
        println!("{n:<18} {:>14.6e} ± {:.2e} {u}  (statistical {:.2e}, model {:.2e})", v[k], r.errors[k], r.stat_errors[k], r.model_errors[k]);
    }
    println!(
        "fit: {} ({}), {} points, chi2/dof {:.3} with {:.1} effective parameters; errors from {} {} ({}; {} without a loop)",
        r.eos.method(),
        r.eos.label(),
        r.n_points,
        r.chi2_per_dof,
        r.effective_parameters,
        r.bootstrap_samples,
        if r.eos.degree().is_some() { "bootstrap replicates" } else { "posterior curves" },
        r.error_source,
        r.bootstrap_failures
    );
    for (k, p) in &r.alternatives {
        match p {
            Some(p) => println!("model check: {} gives P_EA = {:.6e} Pa", k.name(), p),
            None => println!("model check: {} finds no loop", k.name()),
        }
    }
    if let Some(s0) = r.linear_p_coex_err {
        println!("suggested new densities (σ(P_EA) now {s0:.3e} Pa, linearised):");
        for s in &r.suggest {
            println!("  phi = {:.5}  (v = {:.3}): σ(P_EA) -> {:.3e} Pa", s.phi, s.v, s.expected_p_coex_err);
        }
    }
}

fn maxwell_panel(t: &EosTable, r: &MaxwellResult) -> Panel {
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

fn profile_figure(lr: &[LongRun]) -> Figure {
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
