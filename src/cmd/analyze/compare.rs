use super::*;

/// P_EA against P*, and the binodals predicted against measured.
#[derive(Args, Debug)]
pub struct CompareArgs {
    #[arg(value_name = "EOS.csv")]
    pub eos: PathBuf,
    /// Use only the EOS rows with φ = 1/v ≤ PHI (default: all), as `maxwell --phi-max`.
    #[arg(long, value_name = "PHI", value_parser = crate::cli::parse::fraction)]
    pub phi_max: Option<f64>,
    #[arg(required = true, value_name = "LONG.mcap")]
    pub runs: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "N", default_value_t = 200, allow_negative_numbers = true, value_parser = crate::cli::parse::count)]
    pub bootstrap: usize,
    #[command(flatten)]
    pub long: LongArgs,
    #[command(flatten)]
    pub classify: ClassifyArgs,
}

pub fn run(a: &CompareArgs) -> anyhow::Result<()> {
    let CompareArgs { eos, phi_max, runs, json, bootstrap, long, classify } = a;
    check_distinct(runs)?;
    let t = read_eos(eos, *phi_max, "compare")?;
    let mx = maxwell(&t.v, &t.p, t.p_err.as_deref(), *bootstrap, 1).with_context(|| format!("{}", eos.display()))?;
    let lr = read_longs(runs, &long.pooling_options())?;
    let cs = classify.classified(&lr, long.wall_margin);
    if !cs.iter().any(|c| c.separated) {
        let why: Vec<String> = cs.iter().map(|c| format!("{}: {}", c.path, c.classification_reason)).collect();
        anyhow::bail!(granlog::error::Error::Analysis(format!(
            "none of the {} long-cell runs is separated, so there is no P* or binodal to compare ({})",
            cs.len(),
            why.join("; ")
        )));
    }
    let out = an::compare::compare(&mx, &cs);
    if *json {
        print_json(&out)?;
    } else {
        // As the JSON has them: a non-finite number is null there, NaN here.
        let f = |x: f64| if x.is_finite() { x } else { f64::NAN };
        let (ea, ea_err) = (f(out.p_ea), f(out.p_ea_err));
        println!("p_ea_pa (equal areas)  {}", pm::pm_unit(ea, ea_err, "Pa"));
        println!("p_star_pa (long cell)  {}", pm::pm_unit(out.p_star, out.p_star_err, "Pa"));
        println!("p_rel_dev              {}  ((P* - P_EA)/P_EA)", pm::pm(out.p_rel_dev, out.p_rel_dev_err));
        println!("long runs pooled    {} (separated)", out.long_runs);
        for x in &out.excluded_runs {
            println!("  excluded {}: {}", x.path, x.reason);
        }
        let liquid = [
            ("phi_liquid_plateau", Some((out.phi_liquid_plateau, out.phi_liquid_plateau_rel_dev))),
            ("phi_liquid_tanh", Some((out.phi_liquid_tanh, out.phi_liquid_tanh_rel_dev))),
            ("phi_liquid_lever", out.phi_liquid_lever.zip(out.phi_liquid_lever_rel_dev)),
        ];
        let gas = [
            ("phi_gas_plateau", Some((out.phi_gas_plateau, out.phi_gas_plateau_rel_dev))),
            ("phi_gas_tanh", Some((out.phi_gas_tanh, out.phi_gas_tanh_rel_dev))),
            ("phi_gas_lever", out.phi_gas_lever.zip(out.phi_gas_lever_rel_dev)),
        ];
        for (name, ea, ea_err, rows) in
            [("phi_liquid", out.phi_liquid_ea, out.phi_liquid_ea_err, liquid), ("phi_gas", out.phi_gas_ea, out.phi_gas_ea_err, gas)]
        {
            let (ea, ea_err) = (f(ea), f(ea_err));
            println!("{name:<11} equal areas {}", pm::pm(ea, ea_err));
            for (k, (m, rd)) in rows.into_iter().filter_map(|(k, r)| Some((k, r?))) {
                println!("  {:<20} {}   rel. dev. {}", k, pm::pm(m.value, m.err), pm::pm(rd.value, rd.err));
            }
        }
    }
    Ok(())
}
