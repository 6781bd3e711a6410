use super::*;

/// Equation of state P(v) from small-cell runs (pooled over seeds).
#[derive(Args, Debug)]
pub struct EosArgs {
    #[arg(required = true, value_name = "RUN.mcap")]
    pub runs: Vec<PathBuf>,
    /// CSV with columns v, phi, P, P_err, T, n_runs, periods, P_err_seeds, P_err_blocks, tau_windows.
    #[arg(long, short, value_name = "eos.csv")]
    pub output: PathBuf,
    #[arg(long, value_name = "eos.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub skip: SkipArg,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &EosArgs) -> anyhow::Result<()> {
    let EosArgs { runs, output, plot, skip, force } = a;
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
        render(&figures::eos(&t, rs[0].meta.length_d()), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
