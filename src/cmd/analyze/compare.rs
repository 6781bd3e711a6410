use super::*;

/// P_EA against P*, and the binodals predicted against measured.
#[derive(Args, Debug)]
pub struct CompareArgs {
    #[arg(value_name = "EOS.csv")]
    pub eos: PathBuf,
    #[arg(required = true, value_name = "LONG.mcap")]
    pub runs: Vec<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, default_value_t = 200)]
    pub bootstrap: usize,
    #[command(flatten)]
    pub long: LongArgs,
    #[command(flatten)]
    pub classify: ClassifyArgs,
}

pub fn run(a: &CompareArgs) -> anyhow::Result<()> {
    let CompareArgs { eos, runs, json, bootstrap, long, classify } = a;
    check_distinct(runs)?;
    let t = EosTable::read(eos)?;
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
        let g = |k: &str| out[k].as_f64().unwrap_or(f64::NAN);
        let ge = |k: &str, f: &str| out[k][f].as_f64().unwrap_or(f64::NAN);
        println!("P_EA (equal areas)  {:.6e} ± {:.2e} Pa", g("p_ea"), g("p_ea_err"));
        println!("P* (long cell)      {:.6e} ± {:.2e} Pa", g("p_star"), g("p_star_err"));
        println!("(P* - P_EA)/P_EA    {:+.4} ± {:.4}", g("p_rel_dev"), g("p_rel_dev_err"));
        println!("long runs pooled    {} (separated)", out["long_runs"]);
        for x in out["excluded_runs"].as_array().into_iter().flatten() {
            println!("  excluded {}: {}", x["path"].as_str().unwrap_or("?"), x["reason"].as_str().unwrap_or("?"));
        }
        for (name, ea, ea_err, keys) in [
            ("phi_liquid", g("phi_liquid_ea"), g("phi_liquid_ea_err"), ["phi_liquid_plateau", "phi_liquid_tanh", "phi_liquid_lever"]),
            ("phi_gas", g("phi_gas_ea"), g("phi_gas_ea_err"), ["phi_gas_plateau", "phi_gas_tanh", "phi_gas_lever"]),
        ] {
            println!("{name:<11} equal areas {ea:.5} ± {ea_err:.5}");
            for k in keys {
                if out.get(k).is_some() {
                    let rd = format!("{k}_rel_dev");
                    println!(
                        "  {:<20} {:.5} ± {:.5}   rel. dev. {:+.4} ± {:.4}",
                        k,
                        ge(k, "value"),
                        ge(k, "err"),
                        ge(&rd, "value"),
                        ge(&rd, "err")
                    );
                }
            }
        }
    }
    Ok(())
}
