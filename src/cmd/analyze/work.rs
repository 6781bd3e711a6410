use super::*;

/// Work model W_tot = ½(g_l N_l + g_g N_g) 𝒫² against the measured 𝒫 distribution.
#[derive(Args, Debug)]
pub struct WorkArgs {
    #[arg(value_name = "LONG.mcap")]
    pub run: PathBuf,
    #[arg(long, value_name = "eos.csv")]
    pub eos: PathBuf,
    /// Use only the EOS rows with φ = 1/v ≤ PHI (default: all), as `maxwell --phi-max`.
    #[arg(long, value_name = "PHI", value_parser = crate::cli::parse::fraction)]
    pub phi_max: Option<f64>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "work.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Histogram bins.
    #[arg(long, default_value_t = 15)]
    pub bins: usize,
    /// Posterior curves of the EOS fit the prediction is repeated on, for its
    /// EOS error (work_slope_predicted_err; 0: not computed).
    #[arg(long, value_name = "N", default_value_t = 200, allow_negative_numbers = true, value_parser = crate::cli::parse::count_or_zero)]
    pub bootstrap: usize,
    #[command(flatten)]
    pub long: LongArgs,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &WorkArgs) -> anyhow::Result<()> {
    let WorkArgs { run, eos, phi_max, json, plot, bins, bootstrap, long, force } = a;
    check_outputs(&[plot.as_ref()], *force)?;
    let r = read_long(run, &long.options(5))?;
    let (t, e) = eos_fit(eos, *phi_max, "work")?;
    let mut w = an::work::work(&r, &e, *bins)?;
    if *bootstrap > 0 {
        let pe = an::work::prediction_error(&r, &t.v, &t.p, t.p_err.as_deref(), *bootstrap, 1)?;
        if pe.failures > 0 {
            eprintln!("granlog: {} of {} posterior EOS curves give no prediction (no loop, or P* off a branch); left out of its error", pe.failures, pe.samples);
        }
        if !pe.range.is_finite() {
            eprintln!("granlog: the EOS fit without its densest row has no prediction (the liquid's density lies past the next row, or no loop): the fit-range part of the prediction's error, and so work_slope_predicted_err, is undetermined; add EOS densities between the liquid's and the densest");
        }
        w = w.with_eos_error(&pe);
    }
    if !w.work_ratio.is_finite() {
        eprintln!(
            "granlog: warning: {}: no errors-in-variables slope, so work_ratio is null: the instrument (the mean of P' over the {} windows each side, {} next to each window left out) does not correlate with P' (or under {} windows)",
            run.display(),
            an::work::IV_HALF_WIDTH,
            an::work::IV_GAP,
            an::work::IV_MIN_SAMPLES
        );
    }
    if *json {
        print_json(&w)?;
    } else {
        println!("p_star_pa             {} Pa", pm::sig(w.p_star_pa, 6));
        println!("v_l*, v_g* (EOS at P*) {:.5}, {:.5}", w.v_liquid_star, w.v_gas_star);
        println!("g_l, g_g              {:.5e}, {:.5e} 1/Pa", w.g_liquid_per_pa, w.g_gas_per_pa);
        println!("N_l*, N_g*            {:.1}, {:.1}", w.n_liquid_star, w.n_gas_star);
        println!("W_tot = K P'^2,  K =  {:.5e} J/Pa^2", w.stiffness_j_per_pa2);
        println!("std of P'             {:.5e} Pa over {} windows", w.fluctuation_std_pa, w.samples);
        println!("<W_tot>               {:.5e} J  (effective temperature {:.5e} J)", w.mean_work_j, w.effective_temperature_j);
        println!("skewness, excess kurtosis of P'  {:+.4}, {:+.4}   chi2/bin vs exp(-W/theta) {:.3}", w.skewness, w.excess_kurtosis, w.chi2_per_bin);
        println!(
            "dN_g/dP' predicted     {:.5e} ± {:.2e} (EOS; fit range {:.2e}) particles/Pa  ((g_l N_l* + g_g N_g*)/(v_g* - v_l*))",
            w.work_slope_predicted, w.work_slope_predicted_err, w.work_slope_predicted_range_sys
        );
        println!(
            "dN_g/dP' measured      {} particles/Pa  (z = {:+.2}; means of {} windows)",
            pm::pm(w.work_slope_measured, w.work_slope_err), w.work_slope_z, w.work_slope_block_windows
        );
        println!(
            "work ratio (IV / predicted) {} ± {:.2} (EOS)  (instrumental slope {} particles/Pa)",
            pm::pm(w.work_ratio, w.work_ratio_err), w.work_ratio_eos_err, pm::pm(w.work_slope_iv, w.work_slope_iv_err)
        );
        for b in &w.work_slope_blocks {
            println!("  over {:>3}-window means  {}  ({} points)", b.windows, pm::pm(b.slope, b.err), b.samples);
        }
    }
    if let Some(plot) = plot {
        render(&figures::work(&w), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
