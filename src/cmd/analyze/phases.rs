use super::*;

/// Per-phase time series v_l, P_l, v_g, P_g (the paper's Fig. 4).
#[derive(Args, Debug)]
pub struct PhasesArgs {
    #[arg(value_name = "LONG.mcap")]
    pub run: PathBuf,
    #[arg(long, short, value_name = "phases.csv")]
    pub output: PathBuf,
    /// Small-cell EOS: adds each point's distance from the curve.
    #[arg(long, value_name = "eos.csv")]
    pub eos: Option<PathBuf>,
    #[arg(long, value_name = "phases.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Drive periods (windows) per averaged point.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = crate::cli::parse::count)]
    pub periods: usize,
    #[command(flatten)]
    pub long: LongArgs,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &PhasesArgs) -> anyhow::Result<()> {
    let PhasesArgs { run, output, eos, plot, periods, long, force } = a;
    check_outputs(&[Some(output), plot.as_ref()], *force)?;
    let r = read_long(run, &long.options(*periods))?;
    let fit = eos.as_ref().map(|p| eos_fit(p)).transpose()?;
    let t = an::phases::table(&r, fit.as_ref().map(|f| &f.1));
    t.write(output, *force)?;
    eprintln!("granlog: wrote {} ({} blocks of {} periods)", output.display(), t.rows.len(), periods);
    if fit.is_some() {
        for (name, col) in [("liquid", "dev_l"), ("gas", "dev_g")] {
            let (m, rms, n) = an::phases::summary(&t.column(col).unwrap_or_default());
            println!("{name:<7} (P - P_eos(v))/P_eos: mean {m:+.4}, rms {rms:.4} over {n} blocks");
        }
    } else {
        let (ml, _, _) = an::phases::summary(&t.column("P_l").unwrap_or_default());
        let (mg, _, _) = an::phases::summary(&t.column("P_g").unwrap_or_default());
        println!("mean P_l {ml:.6e} Pa, mean P_g {mg:.6e} Pa over {} blocks", t.rows.len());
    }
    if let Some(plot) = plot {
        render(&figures::phases(&r, fit.as_ref(), *periods), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
