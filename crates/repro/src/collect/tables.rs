//! The CSV tables of `sweep collect` (runs.csv, points.csv), written with
//! the `csv` crate (which quotes the fields that need it: parameters as
//! JSON, reasons with commas).

use super::{Point, RunRow};
use granlog_sweep::manifest::ParamValue;

/// Rows of text fields as CSV.
fn to_csv(rows: impl IntoIterator<Item = Vec<String>>) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        // Writing into memory cannot fail.
        let _ = w.write_record(&r);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

/// A parameter as a CSV field: a string as it is, anything else as JSON.
fn json_text(v: &ParamValue) -> String {
    match v {
        ParamValue::Text(s) => s.clone(),
        other => other.to_string(),
    }
}

pub fn runs_csv(rows: &[RunRow], param_keys: &[String]) -> String {
    let mut head = vec!["index", "group", "state", "seed"].into_iter().map(String::from).collect::<Vec<_>>();
    head.extend(param_keys.iter().cloned());
    head.extend(
        [
            "n_particles", "volume_fraction", "v", "amplitude_m", "contact_time_s", "box_m", "placement", "duration_s", "sim_time_s", "windows_total",
            "windows_used", "skip_s", "p_pa", "p_err_pa", "temperature_j", "output", "reason",
        ]
        .map(String::from),
    );
    let mut table = vec![head];
    for r in rows {
        let m = |k: &str| r.metadata.get(k).cloned().unwrap_or_default();
        let me = r.measured.clone().unwrap_or_default();
        let phi = r.meta_f64("volume_fraction");
        let mut f = vec![r.index.to_string(), r.group.clone(), r.state.as_str().into(), r.seed.to_string()];
        f.extend(param_keys.iter().map(|k| r.parameters.get(k).map(json_text).unwrap_or_default()));
        f.extend([
            m("n_particles"),
            m("volume_fraction"),
            opt(phi.map(|p| 1.0 / p)),
            m("amplitude_m"),
            m("contact_time_s"),
            m("box_m"),
            m("placement"),
            m("duration_s"),
            opt(me.sim_time_s),
            if r.measured.is_some() { me.windows_total.to_string() } else { String::new() },
            if r.measured.is_some() { me.windows_used.to_string() } else { String::new() },
            if r.measured.is_some() { format!("{}", me.skip_s) } else { String::new() },
            opt(me.p_mean_pa),
            opt(me.p_err_pa),
            opt(me.temperature_mean_j),
            r.output.clone(),
            r.reason.clone().unwrap_or_default(),
        ]);
        table.push(f);
    }
    to_csv(table)
}

pub fn points_csv(points: &[Point]) -> String {
    let head = ["curve", "volume_fraction", "v", "n_runs", "p_pa", "p_err_pa", "temperature_j", "box_m", "parameters"];
    let mut table = vec![head.map(String::from).to_vec()];
    for p in points {
        let params = serde_json::to_string(&p.parameters).unwrap_or_default();
        let f = [
            p.curve.clone(),
            format!("{}", p.volume_fraction),
            format!("{}", p.v),
            p.n_runs.to_string(),
            opt(p.p_mean_pa),
            opt(p.p_err_pa),
            opt(p.temperature_mean_j),
            p.box_m.clone(),
            params,
        ];
        table.push(f.to_vec());
    }
    to_csv(table)
}
