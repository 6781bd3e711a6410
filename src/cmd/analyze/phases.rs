use super::*;
use granlog::analysis::json::Finite;
use granlog::analysis::phases::{Deviation, PhasesReport};
use std::collections::BTreeMap;

/// Per-phase time series v_l, P_l, v_g, P_g (the paper's Fig. 4).
#[derive(Args, Debug)]
pub struct PhasesArgs {
    #[arg(value_name = "LONG.mcap")]
    pub run: PathBuf,
    /// CSV of the blocks (docs/glossary.md). Optional with --json.
    #[arg(long, short, value_name = "phases.csv", required_unless_present = "json")]
    pub output: Option<PathBuf>,
    /// Small-cell EOS: adds each point's distance from the curve.
    #[arg(long, value_name = "eos.csv")]
    pub eos: Option<PathBuf>,
    /// Use only the EOS rows with φ = 1/v ≤ PHI (default: all), as `maxwell --phi-max`.
    #[arg(long, value_name = "PHI", value_parser = crate::cli::parse::fraction)]
    pub phi_max: Option<f64>,
    #[arg(long, value_name = "phases.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Block lengths, drive periods, of the P_l − P_g test (comma-separated).
    #[arg(long, value_name = "N,N,...", value_delimiter = ',', default_values_t = an::breathing::BALANCE_BLOCK_PERIODS)]
    pub balance_periods: Vec<usize>,
    /// Drive periods (windows) per averaged point.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = crate::cli::parse::count)]
    pub periods: usize,
    /// Posterior curves of the EOS fit the sound speed is repeated on, for
    /// the predicted period's EOS error (breathing_period_predicted_err_s;
    /// 0: not computed). With --eos only.
    #[arg(long, value_name = "N", default_value_t = 200, allow_negative_numbers = true, value_parser = crate::cli::parse::count_or_zero)]
    pub bootstrap: usize,
    #[command(flatten)]
    pub long: LongArgs,
    /// The blocks and their summary as JSON on stdout (block keys as the CSV columns).
    #[arg(long)]
    pub json: bool,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &PhasesArgs) -> anyhow::Result<()> {
    let PhasesArgs { run, output, eos, phi_max, plot, balance_periods, periods, bootstrap, long, json, force } = a;
    check_outputs(&[output.as_ref(), plot.as_ref()], *force)?;
    let r = read_long(run, &long.options(*periods))?;
    let fit = eos.as_ref().map(|p| eos_fit(p, *phi_max, "phases")).transpose()?;
    let t = an::phases::table(&r, fit.as_ref().map(|f| &f.1));
    if let Some(output) = output {
        t.write(output, *force)?;
        eprintln!("granlog: wrote {} ({} blocks of {} periods)", output.display(), t.rows.len(), periods);
    }
    let deviation = fit.is_some().then(|| {
        [("liquid", "dev_l"), ("gas", "dev_g")]
            .into_iter()
            .map(|(name, col)| {
                let (m, rms, n) = an::phases::summary(&t.column(col).unwrap_or_default());
                (name.to_string(), Deviation { mean: Finite(m), rms: Finite(rms), blocks: n })
            })
            .collect::<BTreeMap<_, _>>()
    });
    let mean_of = |names: &[&str]| names.iter().find_map(|c| t.column(c)).map_or(f64::NAN, |c| an::phases::summary(&c).0);
    let (ml, mg) = (mean_of(&["p_l_pa"]), mean_of(&["p_g_pa"]));
    let mut fig4 = an::breathing::fig4(&r, fit.as_ref().map(|f| &f.1), balance_periods);
    if let Some((t, _)) = &fit
        && *bootstrap > 0
        && fig4.breathing.sound_speed_m_per_s.is_finite()
    {
        let e = an::breathing::sound_speed_error(&r, &t.v, &t.p, t.p_err.as_deref(), *bootstrap, 1)?;
        if !e.range.is_finite() {
            eprintln!("granlog: the EOS fit without its densest row has no sound speed at the liquid's density: the predicted period's EOS error is undetermined");
        }
        fig4.breathing = fig4.breathing.with_sound_speed_error(&e);
    }
    if *json {
        let blocks = t.rows.iter().map(|row| t.columns.iter().cloned().zip(row.iter().map(|&x| Finite(x))).collect()).collect();
        let output = output.as_ref().map(|p| p.display().to_string());
        let report = PhasesReport { blocks, deviation, mean_p_g_pa: Finite(mg), mean_p_l_pa: Finite(ml), output, periods: *periods, fig4: fig4.clone() };
        // Through a map, so that the flattened keys are sorted with the rest.
        println!("{}", granlog::analysis::json::to_string_pretty_sorted(&report)?);
    } else if let Some(dev) = &deviation {
        for (name, d) in dev {
            println!("{name:<7} (P - P_eos(v))/P_eos: mean {:+.4}, rms {:.4} over {} blocks", d.mean.0, d.rms.0, d.blocks);
        }
    } else {
        println!("mean p_l_pa {} Pa, mean p_g_pa {} Pa over {} blocks", pm::sig(ml, 5), pm::sig(mg, 5), t.rows.len());
    }
    if !*json {
        print_fig4(&fig4);
    }
    if let Some(plot) = plot {
        render(&figures::phases(&r, fit.as_ref(), *periods), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}

/// The breathing mode and the pressure balance, for a reader.
fn print_fig4(f: &an::breathing::Fig4) {
    let b = &f.breathing;
    println!(
        "breathing: period {} s (predicted {} s from c = {} m/s, {}), amplitude {} m of liquid length, {} Pa of P_l",
        pm::pm(b.breathing_period_s, b.breathing_period_err_s),
        pm::pm(b.breathing_period_predicted_s, b.breathing_period_predicted_err_s),
        pm::pm(b.sound_speed_m_per_s, b.sound_speed_err_m_per_s),
        b.sound_speed_source,
        pm::sig(b.breathing_amplitude_m, 3),
        pm::sig(b.breathing_amplitude_pa, 3)
    );
    println!("P_l - P_g: {} Pa (blocks beyond the breathing period)", pm::pm(f.p_liquid_minus_gas_pa, f.p_liquid_minus_gas_err_pa));
    for k in &f.p_liquid_minus_gas_blocks {
        println!(
            "  {:>3}-period blocks ({:>4}): mean {} Pa, rms {} Pa, corr(P_l, P_g) {}",
            k.periods,
            k.blocks,
            pm::pm(k.p_liquid_minus_gas_pa, k.p_liquid_minus_gas_err_pa),
            pm::sig(k.rms_pa, 3),
            pm::sig(k.corr_liquid_gas, 2)
        );
    }
    println!("P* = {} Pa (blocks of {} windows)", pm::pm(f.p_star_pa, f.p_star_err_breathing_pa), f.p_star_err_block_windows);
}
