use super::*;

/// Lever rule: linear fit of the liquid fraction against mean density.
#[derive(Args, Debug)]
pub struct LeverArgs {
    #[arg(required = true, value_name = "LONG.mcap")]
    pub runs: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "lever.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub long: LongArgs,
    #[command(flatten)]
    pub classify: ClassifyArgs,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &LeverArgs) -> anyhow::Result<()> {
    let LeverArgs { runs, json, plot, long, classify, force } = a;
    check_outputs(&[plot.as_ref()], *force)?;
    check_distinct(runs)?;
    let lr = read_longs(runs, &long.pooling_options())?;
    let l = lever_runs(&classify.classified(&lr, long.wall_margin))?;
    if *json {
        print_json(&l)?;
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
        println!("phi_gas    (f_l = 0) {}  (dividing surface {:.5})", pm::pm(l.phi_gas, l.phi_gas_err), l.phi_gas_dividing_sys);
        println!("phi_liquid (f_l = 1) {}  (dividing surface {:.5})", pm::pm(l.phi_liquid, l.phi_liquid_err), l.phi_liquid_dividing_sys);
        for p in &l.points {
            println!(
                "  phi {:.5}  f_l {} (equimolar {:.5}, own lever {:.5}, liquid share of the shortfall {:.2})  residual {:+.5}",
                p.phi_mean, pm::pm(p.f_liquid, p.f_liquid_err), p.f_liquid_equimolar, p.f_liquid_lever, p.f_shortfall_liquid_share, p.residual
            );
        }
        for x in &l.excluded {
            println!("  excluded {} (phi {:.5}): {}", x.path, x.phi_mean, x.reason);
        }
    }
    if let Some(plot) = plot {
        render(&figures::lever(&l), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
