use super::*;
use granlog::analysis::json::Finite;
use std::collections::BTreeMap;

/// Per-phase time series v_l, P_l, v_g, P_g (the paper's Fig. 4).
#[derive(Args, Debug)]
pub struct PhasesArgs {
    #[arg(value_name = "LONG.mcap")]
    pub run: PathBuf,
    /// CSV of the blocks (docs/glossary.md). Optional with --json.
    #[arg(long, short, value_name = "phases.csv", required_unless_present = "json")]
    pub output: Option<PathBuf>,
    /// Small-cell EOS: adds each point's distance from the curve.
    #[arg(long, value_name = "eos.csv")]
    pub eos: Option<PathBuf>,
    #[arg(long, value_name = "phases.png", value_parser = crate::cli::parse::plot)]
    pub plot: Option<PathBuf>,
    /// Drive periods (windows) per averaged point.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = crate::cli::parse::count)]
    pub periods: usize,
    #[command(flatten)]
    pub long: LongArgs,
    /// The blocks and their summary as JSON on stdout (block keys as the CSV columns).
    #[arg(long)]
    pub json: bool,
    #[arg(long)]
    pub force: bool,
}

/// Mean and RMS of one phase's relative distance from the EOS.
#[derive(serde::Serialize)]
struct Deviation {
    mean: Finite,
    rms: Finite,
    blocks: usize,
}

/// What `analyze phases --json` prints.
#[derive(serde::Serialize)]
struct PhasesReport {
    /// Each block as {column: value}; missing values are null.
    blocks: Vec<BTreeMap<String, Finite>>,
    /// (P - P_eos(v))/P_eos per phase, with --eos.
    deviation: Option<BTreeMap<&'static str, Deviation>>,
    mean_p_g_pa: Finite,
    mean_p_l_pa: Finite,
    output: Option<String>,
    periods: usize,
}

pub fn run(a: &PhasesArgs) -> anyhow::Result<()> {
    let PhasesArgs { run, output, eos, plot, periods, long, json, force } = a;
    check_outputs(&[output.as_ref(), plot.as_ref()], *force)?;
    let r = read_long(run, &long.options(*periods))?;
    let fit = eos.as_ref().map(|p| eos_fit(p)).transpose()?;
    let t = an::phases::table(&r, fit.as_ref().map(|f| &f.1));
    if let Some(output) = output {
        t.write(output, *force)?;
        eprintln!("granlog: wrote {} ({} blocks of {} periods)", output.display(), t.rows.len(), periods);
    }
    let deviation = fit.is_some().then(|| {
        [("liquid", "dev_l"), ("gas", "dev_g")]
            .into_iter()
            .map(|(name, col)| {
                let (m, rms, n) = an::phases::summary(&t.column(col).unwrap_or_default());
                (name, Deviation { mean: Finite(m), rms: Finite(rms), blocks: n })
            })
            .collect::<BTreeMap<_, _>>()
    });
    let mean_of = |names: &[&str]| names.iter().find_map(|c| t.column(c)).map_or(f64::NAN, |c| an::phases::summary(&c).0);
    let (ml, mg) = (mean_of(&["p_l_pa"]), mean_of(&["p_g_pa"]));
    if *json {
        let blocks = t.rows.iter().map(|row| t.columns.iter().cloned().zip(row.iter().map(|&x| Finite(x))).collect()).collect();
        let output = output.as_ref().map(|p| p.display().to_string());
        print_json(&PhasesReport { blocks, deviation, mean_p_g_pa: Finite(mg), mean_p_l_pa: Finite(ml), output, periods: *periods })?;
    } else if let Some(dev) = &deviation {
        for (name, d) in dev {
            println!("{name:<7} (P - P_eos(v))/P_eos: mean {:+.4}, rms {:.4} over {} blocks", d.mean.0, d.rms.0, d.blocks);
        }
    } else {
        println!("mean p_l_pa {} Pa, mean p_g_pa {} Pa over {} blocks", pm::sig(ml, 5), pm::sig(mg, 5), t.rows.len());
    }
    if let Some(plot) = plot {
        render(&figures::phases(&r, fit.as_ref(), *periods), plot, *force)?;
        eprintln!("granlog: wrote {}", plot.display());
    }
    Ok(())
}
