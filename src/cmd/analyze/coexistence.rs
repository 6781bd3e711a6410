use super::*;

/// Binodals, P*, interface and liquid fraction of long-cell runs.
#[derive(Args, Debug)]
pub struct CoexistenceArgs {
    #[arg(required = true, value_name = "LONG.mcap")]
    pub runs: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "profile.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Density and kinetic temperature against the distance from the
    /// interface, with the bulk regions the plateaus are read from.
    #[arg(long, value_name = "interface.png", value_parser = crate::cli::parse::plot)]
    pub plot_interface: Option<PathBuf>,
    #[command(flatten)]
    pub long: LongArgs,
    #[command(flatten)]
    pub classify: ClassifyArgs,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &CoexistenceArgs) -> anyhow::Result<()> {
    let CoexistenceArgs { runs, json, plot, plot_interface, long, classify, force } = a;
    check_outputs(&[plot.as_ref(), plot_interface.as_ref()], *force)?;
    check_distinct(runs)?;
    let lr = read_longs(runs, &long.pooling_options())?;
    let cs = classify.classified(&lr, long.wall_margin);
    if *json {
        print_json(&CoexistenceReport::new(&cs))?;
    } else {
        for c in &cs {
            println!("{}  (mean phi {:.4}, start {}, {} windows)", c.path, c.phi_mean, c.placement, c.windows);
            println!("  phi_liquid  plateau {}   tanh {}", pm(&c.phi_liquid_plateau), pm(&c.phi_liquid_tanh));
            println!("  phi_gas     plateau {}   tanh {}", pm(&c.phi_gas_plateau), pm(&c.phi_gas_tanh));
            println!("  bulk        {}", bulk_line(c));
            println!("  p_star_pa   {} Pa  (liquid {}, gas {})", pm(&c.p_star), pm(&c.p_liquid), pm(&c.p_gas));
            println!(
                "  interface   {} m (mean ± std over windows), width {} m",
                pm::pm(c.interface_mean_m, c.interface_std_m),
                pm::sig(c.interface_width_m, 3)
            );
            println!("  f_liquid    {}", pm(&c.f_liquid));
            println!("  Pxx flatness: max rel. deviation {:.4} (bin rel. error {:.4})", c.pxx_max_rel_dev, c.pxx_bin_rel_err);
            println!("  layout      {} ({} interfaces; windows by count {:?}; span from {:.3} s)", c.geometry, c.n_interfaces, c.n_interfaces_windows, c.span_start_s);
            for x in &c.interface_changes {
                println!("  change      {} -> {} interfaces at {:.3} s", x.from, x.to, x.t_s);
            }
            for x in &c.domains {
                let d = c.diameter_m;
                let rule = match x.bulk {
                    granlog::analysis::long::BulkRule::Plateau => "thermal plateau",
                    granlog::analysis::long::BulkRule::Middle => "middle, no plateau",
                    granlog::analysis::long::BulkRule::Margin => "margin",
                };
                let used = if x.used { "" } else { ", not used" };
                println!("  domain      {:?} {:.0}-{:.0} d: plateau {} ({rule}{used})", x.phase, x.from_m / d, x.to_m / d, pm(&x.phi_plateau));
            }
            println!("  {}", c.classification_reason);
        }
        let n_sep = cs.iter().filter(|c| c.separated).count();
        println!("pooled values use the {n_sep} separated of {} runs", cs.len());
    }
    if let Some(p) = plot_interface {
        render(&figures::interface_frame_figure(&cs), p, *force)?;
        eprintln!("granlog: wrote {}", p.display());
    }
    if let Some(plot) = plot {
        render(&figures::profile_figure(&lr), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}

/// How the bulk phases were bounded, for reading.
fn bulk_line(c: &Coexistence) -> String {
    let d = c.diameter_m;
    let side = |s: &Option<granlog::analysis::long::ThermalSide>, name: &str, sys: f64| match s {
        Some(t) if t.reached => format!(
            "{name} {:.0}-{:.0} d from the interface (|dlnT_x/dx| <= {:.1e}/d + 2 sigma, region systematic {:.1e})",
            t.from_interface_m / d,
            (t.from_interface_m + t.length_m) / d,
            c.bulk.tolerance,
            sys
        ),
        Some(_) => format!("{name} has no flat temperature (too short): fixed margin"),
        None => format!("{name}: fixed margin"),
    };
    let gas_middle = c.domains.iter().any(|x| x.used && x.bulk == granlog::analysis::long::BulkRule::Middle);
    if c.bulk.rule == "thermal" && gas_middle && !c.gas_thermal_plateau {
        let gas = format!("gas has no flat temperature: the central half between its interfaces (region systematic {:.1e})", c.phi_gas_plateau_sys);
        format!("{}; {gas}", side(&c.bulk.liquid, "liquid", c.phi_liquid_plateau_sys))
    } else if c.bulk.rule == "thermal" {
        format!("{}; {}", side(&c.bulk.liquid, "liquid", c.phi_liquid_plateau_sys), side(&c.bulk.gas, "gas", c.phi_gas_plateau_sys))
    } else {
        "fixed margin (--margin)".into()
    }
}
