use super::*;

/// Binodals, P*, interface and liquid fraction of long-cell runs.
#[derive(Args, Debug)]
pub struct CoexistenceArgs {
    #[arg(required = true, value_name = "LONG.mcap")]
    pub runs: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "profile.png")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub long: LongArgs,
    #[command(flatten)]
    pub classify: ClassifyArgs,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &CoexistenceArgs) -> anyhow::Result<()> {
    let CoexistenceArgs { runs, json, plot, long, classify, force } = a;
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
        render(&figures::profile_figure(&lr), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
