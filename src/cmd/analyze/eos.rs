use super::*;
use granlog::analysis::eos::EosReport;

/// Equation of state P(v) from small-cell runs (pooled over seeds).
#[derive(Args, Debug)]
pub struct EosArgs {
    #[arg(required = true, value_name = "RUN.mcap")]
    pub runs: Vec<PathBuf>,
    /// CSV with columns v, phi, p_pa, p_err_pa, temperature_j, n_runs, periods,
    /// p_err_seeds_pa, p_err_blocks_pa, tau_windows (docs/glossary.md).
    /// Optional with --json.
    #[arg(long, short, value_name = "eos.csv", required_unless_present = "json")]
    pub output: Option<PathBuf>,
    #[arg(long, value_name = "eos.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub skip: SkipArg,
    /// The points as JSON on stdout (keys as the CSV columns) instead of the table.
    #[arg(long)]
    pub json: bool,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &EosArgs) -> anyhow::Result<()> {
    let EosArgs { runs, output, plot, skip, json, force } = a;
    check_outputs(&[output.as_ref(), plot.as_ref()], *force)?;
    check_distinct(runs)?;
    let rs: Vec<RunPressure> = par_map(runs, |p| read_run(p, skip.skip))?;
    check_consistent(&rs, false)?;
    let pts = pool(&rs, 1e-6);
    let table = to_table(&pts);
    if let Some(output) = output {
        table.write(output, *force)?;
        eprintln!("granlog: wrote {} ({} points from {} runs)", output.display(), pts.len(), rs.len());
    }
    if *json {
        let skip_s = rs.first().map_or(f64::NAN, |r| r.skip_s);
        print_json(&EosReport { output: output.as_ref().map(|p| p.display().to_string()), points: pts.clone(), runs: rs.len(), skip_s })?;
    } else {
        print_table(&pts);
    }
    if let Some(plot) = plot {
        let t = EosTable::from_table(output.as_deref().unwrap_or(Path::new("eos")), &table)?;
        render(&figures::eos(&t, rs[0].meta.length_d()), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}

/// The points as an aligned table, with the CSV's column names.
fn print_table(pts: &[granlog::analysis::eos::EosPoint]) {
    println!(
        "{:>8} {:>8} {:>20} {:>13} {:>6} {:>8} {:>14} {:>15} {:>11}",
        "v", "phi", "p_pa ± p_err_pa", "temperature_j", "runs", "periods", "p_err_seeds_pa", "p_err_blocks_pa", "tau_windows"
    );
    for p in pts {
        println!(
            "{:>8.4} {:>8.5} {:>20} {:>13.4e} {:>6} {:>8.0} {:>14} {:>15} {:>11}",
            p.v,
            p.phi,
            granlog::report::pm::pm(p.p, p.p_err),
            p.t,
            p.n_runs,
            p.periods,
            granlog::report::pm::sig(p.p_err_seeds, 2),
            granlog::report::pm::sig(p.p_err_blocks, 2),
            granlog::report::pm::fixed(p.tau_windows, 2)
        );
    }
}
