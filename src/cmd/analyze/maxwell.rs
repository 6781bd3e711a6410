use super::*;

/// Equal-areas construction on an EOS table (columns v, P, optional P_err).
#[derive(Args, Debug)]
pub struct MaxwellArgs {
    #[arg(value_name = "EOS.csv")]
    pub eos: PathBuf,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_name = "maxwell.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Posterior curves (gp) or bootstrap replicates (chebyshev) for the errors.
    #[arg(long, value_name = "N", default_value_t = 200, allow_negative_numbers = true, value_parser = crate::cli::parse::count)]
    pub bootstrap: usize,
    /// Smoothing of P(v): gp (Gaussian process, the default) or chebyshev (the older series fit).
    #[arg(long, value_enum, default_value = "gp")]
    pub method: MethodArg,
    /// Print the N densities whose new runs would most reduce σ(P_EA) (JSON: suggest_phi).
    #[arg(long, value_name = "N", default_value_t = 0, allow_negative_numbers = true, value_parser = crate::cli::parse::count_or_zero)]
    pub suggest: usize,
    /// Use only the rows with φ = 1/v ≤ PHI (default: all); the rows left out are counted on stderr.
    #[arg(long, value_name = "PHI", value_parser = crate::cli::parse::fraction)]
    pub phi_max: Option<f64>,
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &MaxwellArgs) -> anyhow::Result<()> {
    let MaxwellArgs { eos, json, plot, bootstrap, method, suggest, phi_max, force } = a;
    check_outputs(&[plot.as_ref()], *force)?;
    let t = read_eos(eos, *phi_max, "maxwell")?;
    let opts = MaxwellOptions { method: method.into(), samples: *bootstrap, seed: 1, suggest: *suggest };
    let r = maxwell_with(&t.v, &t.p, t.p_err.as_deref(), opts).with_context(|| format!("{}", eos.display()))?;
    if *json {
        print_json(&r)?;
    } else {
        print_maxwell(&r);
    }
    if let Some(plot) = plot {
        render(&figures::maxwell(&t, &r), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
