use super::*;

/// Cross-correlation of pressure fluctuations and interface displacement.
#[derive(Args, Debug)]
pub struct CorrelateArgs {
    #[arg(value_name = "LONG.mcap")]
    pub run: PathBuf,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "corr.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Largest lag, s (default a quarter of the series).
    #[arg(long, value_name = "S")]
    pub max_lag: Option<f64>,
    /// Phase-randomised surrogates for the p-value of the peak (0: skip).
    #[arg(long, value_name = "N", default_value_t = an::correlate::DEFAULT_SURROGATES)]
    pub surrogates: usize,
    #[command(flatten)]
    pub long: LongArgs,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &CorrelateArgs) -> anyhow::Result<()> {
    let CorrelateArgs { run, json, plot, max_lag, surrogates, long, force } = a;
    check_outputs(&[plot.as_ref()], *force)?;
    let r = read_long(run, &long.options(5))?;
    let c = an::correlate::correlate_with(&r, *max_lag, *surrogates)?;
    if *json {
        print_json(&c)?;
    } else {
        println!("samples {}  (dt {:.4e} s)", c.samples, c.dt_s);
        println!("C(0)            {:+.4}", c.c_zero);
        println!("peak C          {:+.4} at lag {:+.4e} s (positive: displacement follows pressure)", c.peak, c.peak_lag_s);
        println!("tau pressure    {:.4e} s", c.tau_pressure_s);
        println!("tau interface   {:.4e} s", c.tau_interface_s);
        println!("p-value of |peak| {:.4} against {} phase-randomised surrogates of the interface series", c.p_value, c.surrogates);
    }
    if let Some(plot) = plot {
        render(&figures::correlate(&c), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
