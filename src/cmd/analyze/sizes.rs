use super::*;

/// P against cell size L at fixed mean density.
#[derive(Args, Debug)]
pub struct SizesArgs {
    #[arg(required = true, value_name = "RUN.mcap")]
    pub runs: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
    /// CSV with columns L_d, v, phi, P, P_err, n_runs, periods, rel_to_largest, rel_to_largest_err.
    #[arg(long, short, value_name = "sizes.csv")]
    pub output: Option<PathBuf>,
    #[arg(long, value_name = "sizes.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub skip: SkipArg,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &SizesArgs) -> anyhow::Result<()> {
    let SizesArgs { runs, json, output, plot, skip, force } = a;
    check_outputs(&[output.as_ref(), plot.as_ref()], *force)?;
    check_distinct(runs)?;
    let rs: Vec<RunPressure> = par_map(runs, |p| read_run(p, skip.skip))?;
    check_consistent(&rs, true)?;
    let contrasts: Vec<f64> = par_map(runs, |p| an::sizes::x_contrast(p, skip.skip))?;
    let pts = an::sizes::sizes_classified(&rs, &contrasts);
    if let Some(o) = output {
        an::sizes::to_table(&pts).write(o, *force)?;
    }
    if *json {
        println!("{}", granlog::analysis::json::to_string_pretty_sorted(&pts)?);
    } else {
        println!("{:>8} {:>9} {:>20} {:>6} {:>8} {:>20} {:>10} {:>9}", "l_d", "phi", "p_pa ± p_err_pa", "runs", "periods", "rel_to_largest", "x_contrast", "separated");
        for s in &pts {
            println!(
                "{:>8.1} {:>9.5} {:>20} {:>6} {:>8.0} {:>20} {:>10.2} {:>9}",
                s.l_d,
                s.point.phi,
                pm::pm(s.point.p, s.point.p_err),
                s.point.n_runs,
                s.point.periods,
                pm::pm(s.rel_to_largest, s.rel_to_largest_err),
                s.x_contrast,
                s.n_separated
            );
        }
    }
    if let Some(plot) = plot {
        render(&figures::sizes(&pts), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
